"""The problem and the answer: the scenario schema (pydantic models, validated once at the
boundary) and the frozen plan results. No file formats live here; the loaders call
:mod:`fleetplan.io`.
"""
