"""Paths and obstacles in the plane: chains of cubic Bezier pieces and their arc-length grid
(:mod:`.bezier`), one vehicle's decision variables as such a chain (:mod:`.encoding`), and the
clearance of sampled paths from static obstacles and the workspace edge (:mod:`.obstacles`).
"""
