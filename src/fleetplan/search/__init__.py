"""The search: what a fleet plan is looked for in, and the strategies that look.

:mod:`.problem` (compiled once from a scenario), :mod:`.context` (budget, clock, generator,
counters, track cache), :mod:`.candidate` (route shapes and decision vectors), :mod:`.cost`
and :mod:`.swarm` (what is minimised, and how), :mod:`.solo` (every vehicle alone),
:mod:`.joint` and :mod:`.prioritized` (the fleet strategies), :mod:`.build` (the final plan)
and :mod:`.record` (what the stages report).
"""
