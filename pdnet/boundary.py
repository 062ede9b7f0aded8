"""Boundary conditions: prescribed velocities (and fixed groups) and body forces, and their set-up.

The step loop (``pdnet.kernels.ADVANCE``) sees them as flat arrays: ``fixed`` (N, 3) uint8
(1 where a component is prescribed), ``vfix`` (N, 3) the prescribed velocity, ``bforce`` (N, 3)
the body force density, and the driven groups as a CSR ``gptr``/``gidx`` over their points
(the internal force on each is summed every step: its reaction is recorded).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import _convert as cv

__all__ = ["Velocity", "Fixed", "BodyForce", "BoundaryArrays", "boundary_arrays"]


@dataclass(frozen=True)
class Velocity:
    """Prescribed velocity on a group: ``velocity`` (vx, vy, vz) [m/s]; ``None`` leaves a component free.

    The group's reaction force (the force the driver applies to hold it on its
    path, ``-sum V_i f_i`` of the internal force) is recorded every output.
    """

    group: str
    velocity: tuple

    def __post_init__(self):
        vel = tuple(None if v is None else float(v) for v in self.velocity)
        if len(vel) != 3:
            raise ValueError(f"Velocity({self.group!r}): velocity needs 3 components, got {self.velocity!r}")
        if any(v is not None and not math.isfinite(v) for v in vel):
            raise ValueError(f"Velocity({self.group!r}): velocity must be finite, got {self.velocity!r}")
        object.__setattr__(self, "velocity", vel)


def Fixed(group: str) -> Velocity:
    """A group held fixed (zero prescribed velocity in all components)."""
    return Velocity(group, (0.0, 0.0, 0.0))


@dataclass(frozen=True)
class BodyForce:
    """A body force density ``b`` (bx, by, bz) [N/m^3] on a group (``None``: every point)."""

    b: tuple
    group: str | None = None

    def __post_init__(self):
        b = tuple(float(v) for v in self.b)
        if len(b) != 3 or not all(math.isfinite(v) for v in b):
            raise ValueError(f"BodyForce: b must be 3 finite numbers [N/m^3], got {self.b!r}")
        object.__setattr__(self, "b", b)


@dataclass
class BoundaryArrays:
    """The boundary conditions of a body as the step loop's arrays (kernel units).

    fixed : (N, 3) uint8, 1 where a velocity component is prescribed
    vfix : (N, 3) float64 [um/us], the prescribed velocity (0 elsewhere)
    bforce : (N, 3) float64 [pg/(um^2 us^2)], the body force density
    driven : names of the driven groups, in the order of ``boundary``
    gptr : (G+1,) int64 and gidx : (sum of group sizes,) int64, each driven group's points (CSR)
    """

    fixed: np.ndarray
    vfix: np.ndarray
    bforce: np.ndarray
    driven: list
    gptr: np.ndarray
    gidx: np.ndarray


def boundary_arrays(body, boundary) -> BoundaryArrays:
    """Set up ``boundary`` (Velocity / BodyForce, in any order) on ``body``; checks groups and overlaps."""
    n = body.n
    fixed = np.zeros((n, 3), dtype=np.uint8)
    vfix = np.zeros((n, 3))
    bforce = np.zeros((n, 3))
    driven = []
    gidx = []
    for bc in boundary:
        if isinstance(bc, Velocity):
            idx = body.group(bc.group)
            if idx.size == 0:
                raise ValueError(f"Velocity: group {bc.group!r} is empty")
            for d, vd in enumerate(bc.velocity):
                if vd is None:
                    continue
                if np.any(fixed[idx, d]):
                    raise ValueError(f"Velocity: group {bc.group!r} overlaps another prescribed group")
                fixed[idx, d] = 1
                vfix[idx, d] = cv.velocity(vd)
            driven.append(bc.group)
            gidx.append(idx)
        elif isinstance(bc, BodyForce):
            idx = np.arange(n) if bc.group is None else body.group(bc.group)
            bforce[idx] += cv.force_density(np.asarray(bc.b))
        else:
            raise TypeError(f"unknown boundary condition {bc!r}")
    gptr = np.zeros(len(gidx) + 1, dtype=np.int64)
    if gidx:
        np.cumsum([g.size for g in gidx], out=gptr[1:])
    gidx = np.concatenate(gidx).astype(np.int64) if gidx else np.zeros(0, np.int64)
    return BoundaryArrays(fixed, vfix, bforce, driven, gptr, gidx)
