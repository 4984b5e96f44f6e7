"""Planar vector helpers shared by the checks; vectors are ``(..., 2)`` arrays."""

from __future__ import annotations

import numpy as np

__all__ = ["angle_between", "cross", "norm", "wrap"]


def norm(a: np.ndarray) -> np.ndarray:
    """Euclidean norm over the last axis of length 2: ``(..., 2) -> (...)``."""
    return np.hypot(a[..., 0], a[..., 1])


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """z of the planar cross product: ``(..., 2), (..., 2) -> (...)``."""
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def angle_between(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Unsigned angle in [0, pi] between vectors ``(..., 2)``; well conditioned near 0 and pi."""
    return np.arctan2(np.abs(cross(a, b)), np.einsum("...j,...j->...", a, b))


def wrap(angle: np.ndarray | float) -> np.ndarray | float:
    """Angle difference mapped to [-pi, pi)."""
    return (np.asarray(angle) + np.pi) % (2.0 * np.pi) - np.pi
