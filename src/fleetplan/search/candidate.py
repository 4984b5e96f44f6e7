"""A candidate plan: each vehicle's route shape (encoding) and its decision vector."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from fleetplan.geometry.encoding import VehicleEncoding

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class Candidate:
    """``encodings[i]`` maps vehicle i's decision vector ``xs[i]`` ``(dim_i,)`` to its path
    and timing (see :mod:`fleetplan.geometry.encoding`)."""

    encodings: tuple[VehicleEncoding, ...]
    xs: tuple[FloatArray, ...]

    @classmethod
    def of(cls, encodings: Sequence[VehicleEncoding], xs: Sequence[FloatArray]) -> Candidate:
        return cls(tuple(encodings), tuple(xs))

    def with_timing(self, delay_max: float) -> Candidate:
        """Departure delays up to ``delay_max`` (s) and speed scales searched too; every
        vehicle leaves at once at full speed."""
        return Candidate(
            tuple(e.with_timing(True, delay_max) for e in self.encodings),
            tuple(np.concatenate([x, [0.0, 1.0]]) for x in self.xs),
        )

    @property
    def route_shapes(self) -> tuple[str, ...]:
        """Per vehicle its pieces' directions: F forward, R reverse (e.g. "RF": backing out)."""
        return tuple(route_shape(e) for e in self.encodings)


def route_shape(encoding: VehicleEncoding) -> str:
    """The directions of ``encoding``'s pieces: F forward, R reverse."""
    return "".join("F" if d > 0 else "R" for d in encoding.directions)
