"""Why a plan is infeasible, and what change a quick check shows would make it feasible.

:func:`diagnose` names the binding constraint of an infeasible plan: its worst violation, each
measured against its own limit (a separation shortfall against the separation, a curvature
excess against ``curvature_max``, a depth into an obstacle or wall against the vehicle's
radius), or the verifier's first failed check when the plan has no violation of its own. Then it
re-plans the scenario quickly with one constraint relaxed at a time:

* without ``curvature_max`` (when any vehicle has one: a turning radius makes every other
  constraint harder to meet);
* with ``min_separation`` lowered to the closest approach the plan achieved, rounded down
  (when a pair is too close);
* without the workspace (when a vehicle leaves it, or a pair is too close: the walls may pen
  them in).

Each relaxation that plans feasibly becomes a suggestion in words ("feasible without
curvature_max", "feasible with min_separation 0.9"). Planning is the caller's (the planner sits
above the search): ``replan(scenario, seconds)`` returns a :class:`~fleetplan.model.result.Plan`
found within about ``seconds``, e.g. ``lambda sc, t: fleetplan.plan(sc, time_limit=t)``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from fleetplan.model.result import Plan, Violation
from fleetplan.model.scenario import Scenario

__all__ = ["DIAGNOSE_SECONDS", "Diagnosis", "Replan", "diagnose", "relaxations"]

#: Time limit (s) of each quick re-plan.
DIAGNOSE_SECONDS = 5.0
#: An obstacle or wall violation is measured against the vehicle's radius, at least this (m).
DEPTH_SCALE_M = 0.1

Replan = Callable[[Scenario, float], Plan]


@dataclass(frozen=True)
class Diagnosis:
    """What binds an infeasible plan and what would free it.

    ``binding``: the kind of the worst violation ("separation", "curvature", "obstacle",
    "workspace"), a verifier check name, "incomplete" (no complete plan), or None for a
    feasible plan; ``detail``: its message; ``suggestions``: the changes a quick re-plan found
    feasible, in words; ``tried``: every change re-planned; ``stopped_early``: the plan's
    search ran out of time (or was interrupted), so more time may be all it needs.
    """

    binding: str | None
    detail: str
    suggestions: tuple[str, ...]
    tried: tuple[str, ...] = ()
    stopped_early: bool = False

    def summary(self) -> str:
        """One line for a plan's summary (empty for a feasible plan)."""
        if self.binding is None:
            return ""
        text = f"binding constraint: {self.binding}"
        if self.detail:
            text += f" ({self.detail})"
        if self.suggestions:
            text += f"; {'; '.join(self.suggestions)}"
        elif self.tried:
            text += f"; no quick fix found (tried {', '.join(self.tried)})"
        if self.stopped_early:
            text += "; the search stopped early: a longer time limit may find a feasible plan"
        return text


def diagnose(
    scenario: Scenario,
    plan: Plan,
    replan: Replan,
    *,
    seconds: float = DIAGNOSE_SECONDS,
    failed_checks: Sequence[tuple[str, str]] = (),
) -> Diagnosis:
    """The :class:`Diagnosis` of ``plan`` (of ``scenario``; see the module docstring).

    ``failed_checks``: the verifier's failed checks as (name, message), e.g.
    ``[(c.name, c.message) for c in report.violations]``: the binding constraint when the plan
    lists no violation of its own (a plan read from a file), and relaxed like the violations;
    ``replan(scenario, seconds)`` plans a relaxed scenario.
    """
    if plan.feasible and not failed_checks:
        return Diagnosis(None, "", ())
    binding, detail = binding_constraint(scenario, plan, failed_checks)
    tried: list[str] = []
    found: list[str] = []
    for change, relaxed in relaxations(scenario, plan, [name for name, _ in failed_checks]):
        tried.append(change)
        if replan(relaxed, seconds).feasible:
            found.append(f"feasible {change}")
    stopped = bool(plan.planner.get("stopped_early", False))
    return Diagnosis(binding, detail, tuple(found), tuple(tried), stopped)


def binding_constraint(
    scenario: Scenario, plan: Plan, failed_checks: Sequence[tuple[str, str]] = ()
) -> tuple[str, str]:
    """The kind and message of ``plan``'s worst violation relative to its limit; else the
    first failed check's; else "incomplete" when the plan has no finite makespan."""
    if plan.violations:
        worst = max(plan.violations, key=lambda v: _relative(scenario, v))
        return worst.kind, worst.message
    if failed_checks:
        return failed_checks[0]
    if not math.isfinite(plan.makespan):
        return "incomplete", "no complete path was found for every vehicle"
    return "unknown", ""


def _relative(scenario: Scenario, v: Violation) -> float:
    """``v``'s amount as a fraction of the limit it breaks (NaN and unknown kinds: as is)."""
    amount = v.amount if math.isfinite(v.amount) else math.inf
    index = {vid: i for i, vid in enumerate(scenario.ids)}
    ids = [index[i] for i in v.vehicles if i in index]
    if v.kind == "separation" and len(ids) == 2:
        return amount / max(scenario.separation(ids[0], ids[1]), 1e-9)
    if v.kind == "curvature" and ids:
        kappa = scenario.vehicle_limits(ids[0]).curvature_max
        return amount / kappa if kappa else amount
    if v.kind in ("obstacle", "workspace") and ids:
        return amount / max(scenario.vehicles[ids[0]].radius, DEPTH_SCALE_M)
    return amount


def relaxations(
    scenario: Scenario, plan: Plan, failed_checks: Sequence[str] = ()
) -> list[tuple[str, Scenario]]:
    """The relaxed scenarios worth a quick re-plan for ``plan``'s violations and the verifier's
    ``failed_checks`` (names: "separation", "workspace", ... as the violations' kinds), each
    with the change in words ("without curvature_max", "with min_separation 0.9", "without the
    workspace")."""
    kinds = {v.kind for v in plan.violations} | set(failed_checks)
    out: list[tuple[str, Scenario]] = []
    limits = [scenario.vehicle_limits(i) for i in range(len(scenario.vehicles))]
    if any(lim.curvature_max is not None for lim in limits):
        out.append(("without curvature_max", without_curvature_max(scenario)))
    if "separation" in kinds:
        lowered = round_down(plan.closest_approach)
        required = float(scenario.separation_matrix().max(initial=0.0))
        relaxed = scenario.model_copy(update={"min_separation": lowered})
        # Two discs keep their radii (plus min_clearance) apart whatever min_separation says.
        if 0.0 < lowered < required and relaxed.separation_matrix().max(initial=0.0) < required:
            out.append((f"with min_separation {lowered:g}", relaxed))
    if scenario.workspace is not None and kinds & {"workspace", "separation"}:
        out.append(("without the workspace", scenario.model_copy(update={"workspace": None})))
    return out


def without_curvature_max(scenario: Scenario) -> Scenario:
    """``scenario`` with no curvature bound: none in the defaults, and every vehicle's own
    bound removed (an override's ``curvature_max: null``)."""
    vehicles = []
    for v in scenario.vehicles:
        own = v.limits
        if own is not None and own.curvature_max is not None:
            v = v.model_copy(update={"limits": own.model_copy(update={"curvature_max": None})})
        vehicles.append(v)
    limits = scenario.limits.model_copy(update={"curvature_max": None})
    return scenario.model_copy(update={"limits": limits, "vehicles": tuple(vehicles)})


def round_down(distance: float) -> float:
    """``distance`` (m) rounded down to 0.1 m, or to 0.01 m below 0.1 m; 0 when not finite."""
    if not math.isfinite(distance) or distance <= 0.0:
        return 0.0
    step = 0.1 if distance >= 0.1 else 0.01
    # The small allowance keeps 0.5 (stored as 0.49999...) at 0.5.
    return round(math.floor(distance / step + 1e-9) * step, 2)
