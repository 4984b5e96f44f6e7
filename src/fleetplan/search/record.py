"""What a planning run reports about its stages, and what a strategy hands back.

Each stage returns its findings in a :class:`StageRecord` (the fields it sets, the others
None); the planner merges them in order, a later stage's value replacing an earlier one, and
reports the fields set (``Plan.planner``).
"""

from __future__ import annotations

from dataclasses import dataclass, fields, replace

from fleetplan.search.candidate import Candidate


@dataclass(frozen=True)
class StageRecord:
    """Findings of the planner's stages (None: not found by any stage run)."""

    route_shapes: dict[str, str] | None = None
    build_reserve_s: float | None = None
    boxed_in: dict[str, dict[str, float]] | None = None
    joint_cost: float | None = None
    roundabout_offset_m: float | None = None
    prioritized_orders_tried: int | None = None
    prioritized_failures: int | None = None
    refine_rounds_improved: int | None = None
    replan_rounds_improved: int | None = None
    final_timing: str | None = None
    build_paced: dict[str, float] | None = None
    margin_retries: int | None = None
    search_margin_m: float | None = None

    def merged(self, later: StageRecord) -> StageRecord:
        """This record with every field that ``later`` sets replaced by ``later``'s value."""
        found = {f.name: getattr(later, f.name) for f in fields(later)}
        return replace(self, **{k: v for k, v in found.items() if v is not None})

    def info(self) -> dict[str, object]:
        """The fields set, by name."""
        return {
            f.name: getattr(self, f.name) for f in fields(self) if getattr(self, f.name) is not None
        }


@dataclass(frozen=True, eq=False)
class Outcome:
    """A strategy's result: its best ``candidate`` and its ``record``."""

    candidate: Candidate
    record: StageRecord
