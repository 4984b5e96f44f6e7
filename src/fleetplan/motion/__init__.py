"""Motion along a path: the minimum-time velocity profile under a vehicle's limits, and its
samples in time (:mod:`.profile`).
"""
