"""The working plan of a prioritised search: route shapes, seeds and the vehicles planned."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from typing import TypeVar

import numpy as np
from numpy.typing import NDArray

from fleetplan.geometry.encoding import VehicleEncoding
from fleetplan.search.candidate import Candidate
from fleetplan.search.context import SearchContext

FloatArray = NDArray[np.float64]
T = TypeVar("T")


@dataclass(frozen=True, eq=False)
class Draft:
    """``encodings`` one route shape per vehicle; ``seeds`` each vehicle's path alone leaving
    at once (where its swarms start); ``planned`` vehicle -> decision vector of the vehicles
    planned so far, in planning order. Every change is a new draft."""

    encodings: tuple[VehicleEncoding, ...]
    seeds: tuple[FloatArray, ...]
    planned: Mapping[int, FloatArray]

    @classmethod
    def of(cls, cand: Candidate, planned: Mapping[int, FloatArray] | None = None) -> Draft:
        return cls(cand.encodings, cand.xs, dict(planned or {}))

    def restarted(self) -> Draft:
        """The same route shapes and seeds, nobody planned."""
        return replace(self, planned={})

    def with_plan(self, i: int, x: FloatArray) -> Draft:
        """Vehicle i planned as ``x`` (a vehicle planned before keeps its place in the order)."""
        return replace(self, planned={**self.planned, i: x})

    def with_encoding(self, i: int, encoding: VehicleEncoding) -> Draft:
        return replace(self, encodings=with_item(self.encodings, i, encoding))

    def with_seed(self, i: int, seed: FloatArray) -> Draft:
        return replace(self, seeds=with_item(self.seeds, i, seed))

    def others(self, i: int) -> dict[int, FloatArray]:
        """The planned vehicles but i, in planning order."""
        return {j: x for j, x in self.planned.items() if j != i}

    def makespan(self, ctx: SearchContext) -> float:
        """Latest search-grid finish time (s) of the planned vehicles."""
        return max(ctx.finish(j, self.encodings[j], x) for j, x in self.planned.items())

    def candidate(self, n: int) -> Candidate:
        """The candidate plan of vehicles 0 .. n-1 (all planned)."""
        return Candidate(self.encodings, tuple(self.planned[i] for i in range(n)))


def with_item(items: Sequence[T], i: int, value: T) -> tuple[T, ...]:
    """``items`` as a tuple with item i replaced by ``value``."""
    out = list(items)
    out[i] = value
    return tuple(out)
