"""Which straight segments keep clear of grown circles (routing's visibility graph and the car
search's chord test).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from fleetplan.kernels.scalar import FloatArray, segment_distance


def segments_clear(
    a: FloatArray, b: FloatArray, centers: FloatArray, allowed: FloatArray, free: NDArray[np.bool_]
) -> None:
    """Which segments a-b ``(E, 2)`` keep at least ``allowed`` ``(C,)`` from every centre
    ``(C, 2)``: fills ``free`` ``(E,)`` (the circles part of routing.via.Router.segments_free
    and of routing.car.collision's chord test)."""
    for e in range(a.shape[0]):
        ok = True
        for c in range(centers.shape[0]):
            d = segment_distance(a[e, 0], a[e, 1], b[e, 0], b[e, 1], centers[c, 0], centers[c, 1])
            if not d >= allowed[c]:
                ok = False
                break
        free[e] = ok
