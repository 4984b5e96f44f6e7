"""The independent judge of a plan: one module per family of checks, all re-derived from the
sampled positions; :func:`fleetplan.verification.judge.verify` runs them."""
