"""Clearance checks: distances of segments and points to the known obstacles.

The hard obstacles and the danger areas form one :class:`Field` of ``n`` shapes, each
with the distance the SGC's path must keep from it (``need``: the clearance asked for
plus the swarm's half-width). Segment distances come from the Rust core
(:class:`swarmsmc._core.SegmentField`: parry, a broad phase, the GIL released); they are
lower bounds of the exact distances (exact for circles, within 1e-7 relative for
polygons and ellipses), so a segment that passes a check here keeps the clearance.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from .._core import SegmentField

#: Relative slack of a check against a requirement that a route itself achieved
#: (covers the 1e-7 relative error of the GJK distances of polygons and ellipses).
REL_TOL = 2e-7


class Field:
    """The shapes a route must keep clear of, hard ones first, and their requirements."""

    def __init__(
        self,
        hard: Sequence[Any],
        soft: Sequence[Any],
        names: Sequence[str],
        soft_names: Sequence[str],
        need_hard: float,
        need_soft: float,
        scale: float,
    ) -> None:
        self.shapes = list(hard) + list(soft)
        self.names = list(names) + list(soft_names)
        self.n_hard = len(hard)
        self.hard = np.arange(len(self.shapes)) < self.n_hard
        #: Absolute slack of the checks, ft (round-off at the scale of the coordinates).
        self.abs_tol = 1e-9 * scale
        # A clearance of 0 (with no half-width) still means "stay out": never below what
        # tells a clear pass from a touch. At 0 the distances, capped at the need, read 0
        # for every segment: every one blocked, or inside every danger area and kept.
        need = np.where(self.hard, need_hard, need_soft).astype(float)
        self.need = np.maximum(need, 4.0 * self.abs_tol + 1e-12)
        self._seg = SegmentField(self.shapes) if self.shapes else None

    def __len__(self) -> int:
        return len(self.shapes)

    def segments(
        self, a: np.ndarray, b: np.ndarray, cutoff: np.ndarray | None = None
    ) -> np.ndarray:
        """(M, n) distances of segments ``a[m]-b[m]`` to each shape, capped at ``cutoff``
        (default: :attr:`need`)."""
        a = np.ascontiguousarray(a, dtype=float).reshape(-1, 2)
        b = np.ascontiguousarray(b, dtype=float).reshape(-1, 2)
        if self._seg is None:
            return np.empty((len(a), 0))
        cut = self.need if cutoff is None else np.asarray(cutoff, dtype=float)
        cut = np.ascontiguousarray(np.minimum(cut, 1e300))  # "no cap"
        return np.asarray(self._seg.distances(a, b, cut), dtype=float)

    def points(self, p: np.ndarray) -> np.ndarray:
        """(M, n) distances of the points ``p`` to each shape."""
        p = np.ascontiguousarray(p, dtype=float).reshape(-1, 2)
        if not self.shapes:
            return np.empty((len(p), 0))
        return np.column_stack([np.asarray(s.distance(p), dtype=float) for s in self.shapes])

    def keeps(self, d: np.ndarray, req: np.ndarray) -> np.ndarray:
        """Whether distances ``d`` keep requirements ``req`` (both (..., n)), per row."""
        return np.all(d >= req * (1.0 - REL_TOL) - self.abs_tol, axis=-1)

    def penalty_class(
        self, d: np.ndarray, need: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Per row of ``d``: closer than required (``need``, default :attr:`need`) to a
        hard obstacle, closer than required to a danger area, inside a danger area."""
        need = self.need if need is None else need
        short = d < need * (1.0 - REL_TOL) - self.abs_tol
        near_hard = np.any(short & self.hard, axis=-1)
        near_soft = np.any(short & ~self.hard, axis=-1)
        in_soft = np.any((d <= 0.0) & ~self.hard, axis=-1)
        return near_hard, near_soft, in_soft

    def blocked(self, d: np.ndarray) -> np.ndarray:
        """Rows that touch a hard obstacle (distance 0 or within round-off of it)."""
        return np.any((d <= self.abs_tol) & self.hard, axis=-1)
