"""Each bond evaluated once: a half bond list and a slab-coloured, thread-count-independent reduction.

:func:`pdnet.kernels.bond_forces` evaluates every bond from both of its ends
(each point gathers its own row: no shared writes). This module stores each
bond once and adds its force to both points, with the same physics
(``kernels._pmb_bond``, ``kernels.break_limit``, the variable critical stretch
through ``kernels.order_key``).

The reduction. Points are coloured into slabs along the body's longest axis,
each at least as wide as the longest bond, so a bond joins two points of one
slab or of two neighbouring slabs. A bond is stored in the row of the end that
comes first in (slab, index) order, so the rows of slab ``s`` write only to
points of slabs ``s`` and ``s + 1``. The even slabs run in parallel, then the
odd slabs; within a slab one thread walks its rows in index order. No two
threads write one point at once, and the order in which each point's force is
summed is fixed by the slabs and rows alone: results are bitwise identical for
any number of threads (no atomics).

Arrays (kernel units, as :mod:`pdnet.kernels`):

* ``indptr``   (N+1,) int64 -- row of point i: its bonds to later points (slab, index order)
* ``indices``  (H,)   int32 -- the partner j of each bond (H = B/2 bonds)
* ``code``     (H,)   uint8 -- the bond's row in ``ctab`` / ``stab``; 0 once broken
* ``slab_ptr`` (S+1,) int64 and ``slab_points`` (N,) int32 -- the points of slab s, by index

That is 5 bytes per bond, 2.5 per directed bond, plus 12 bytes per point.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit, prange

from .bonds import Bonds
from .kernels import _KEY_NONE, _nu_line, _pmb_bond, break_limit, from_order_key, order_key

__all__ = ["HalfBonds", "half_bonds", "half_bond_forces"]


@dataclass
class HalfBonds:
    """Each bond once, in the row of its first end in (slab, index) order; the slabs of the reduction.

    Attributes
    ----------
    indptr : (N+1,) int64
    indices : (H,) int32
    code : (H,) uint8
        The bond's family row (``Bonds.alive``'s value), 0 once broken.
    slab_ptr : (S+1,) int64
        Slab s holds ``slab_points[slab_ptr[s]:slab_ptr[s+1]]``.
    slab_points : (N,) int32
        The points of each slab in increasing index order.
    full_slot : (H,) int64
        The slot of each bond's copy i->j in the full :class:`Bonds` it was built
        from (for writing breaks back, :meth:`write_codes`); not used by the kernel.
    """

    indptr: np.ndarray
    indices: np.ndarray
    code: np.ndarray
    slab_ptr: np.ndarray
    slab_points: np.ndarray
    full_slot: np.ndarray

    @property
    def n_bonds(self) -> int:
        return int(self.indices.shape[0])

    @property
    def n_slabs(self) -> int:
        return int(self.slab_ptr.shape[0] - 1)

    @property
    def nbytes(self) -> int:
        """Bytes the force kernel reads: the bond arrays and the slabs (not ``full_slot``)."""
        return (self.indptr.nbytes + self.indices.nbytes + self.code.nbytes + self.slab_ptr.nbytes
                + self.slab_points.nbytes)

    def write_codes(self, bonds: Bonds) -> None:
        """Copy the codes into both directed copies of each bond of the full list it was built from."""
        bonds.alive[self.full_slot] = self.code
        bonds.alive[bonds.mirror()[self.full_slot]] = self.code


def half_bonds(bonds: Bonds, x0: np.ndarray, width: float | None = None) -> HalfBonds:
    """The half list of ``bonds`` (every pair once) with its slabs along the longest axis of ``x0``.

    ``width`` (default: the longest reference bond) is the least slab width; it
    is raised so that the slabs tile the body's extent evenly. A width below
    the longest bond is refused (two threads could then write one point).
    """
    n = bonds.n_points
    if x0.shape != (n, 3):
        raise ValueError(f"x0 must be ({n}, 3), got {x0.shape}")
    rows = bonds.rows()
    cols = bonds.indices.astype(np.int64)
    longest = float(bonds.reference_lengths(x0).max(initial=0.0))
    if width is None:
        width = longest
    elif not (width >= longest):
        raise ValueError(f"width = {width!r} is below the longest bond ({longest!r}): slabs must be at least "
                         "as wide as any bond")
    axis = int(np.argmax(np.ptp(x0, axis=0))) if n else 0
    lo = float(x0[:, axis].min(initial=0.0))
    extent = float(np.ptp(x0[:, axis])) if n else 0.0
    nslab = max(1, int(extent // width)) if width > 0 else 1
    w = max(extent / nslab, width) if width > 0 else 1.0
    slab = np.minimum(((x0[:, axis] - lo) // w).astype(np.int64), nslab - 1) if n else np.zeros(0, np.int64)
    if bonds.n_directed and np.abs(slab[rows] - slab[cols]).max() > 1:
        raise AssertionError("a bond spans more than two slabs")      # cannot happen for w >= longest bond
    key = slab * n + np.arange(n, dtype=np.int64)
    own = key[rows] < key[cols]
    full_slot = np.flatnonzero(own)
    indptr = np.zeros(n + 1, dtype=np.int64)
    np.cumsum(np.bincount(rows[own], minlength=n), out=indptr[1:])
    slab_points = np.argsort(key, kind="stable").astype(np.int32)
    slab_ptr = np.zeros(nslab + 1, dtype=np.int64)
    np.cumsum(np.bincount(slab, minlength=nslab), out=slab_ptr[1:])
    return HalfBonds(indptr, bonds.indices[own].copy(), bonds.alive[own].copy(), slab_ptr, slab_points,
                     full_slot)


@njit(error_model="numpy", cache=True)
def _slab_rows(q0, q1, points, x, x0, vol, indptr, indices, code, ctab, stab, s0, f, kmin,
               horizon, half_lc, nu_slope, nu_offset):
    """The rows of one slab in order: add each intact bond's force to both ends, keep the min stretch, break.

    Each bond's stretch is that of :func:`pdnet.kernels.bond_forces` bitwise (same
    operations; its force terms agree to round-off: ``c V nu s / r`` is grouped
    so that the two ends share one division); it breaks if ``s > min(s0_i, s0_j, s0_b)`` with the s0
    of the previous call, after its force is added (as there). Returns the count broken.
    """
    nbroken = 0
    for q in range(q0, q1):
        i = points[q]
        xi = x[i, 0]
        yi = x[i, 1]
        zi = x[i, 2]
        x0i = x0[i, 0]
        y0i = x0[i, 1]
        z0i = x0[i, 2]
        vi = vol[i]
        s0i = s0[i]
        fx = 0.0
        fy = 0.0
        fz = 0.0
        ki = kmin[i]
        for k in range(indptr[i], indptr[i + 1]):
            b = code[k]
            if b == 0:
                continue
            j = indices[k]
            delx = xi - x[j, 0]
            dely = yi - x[j, 1]
            delz = zi - x[j, 2]
            c = ctab[b]
            r, stretch, nus = _pmb_bond(delx, dely, delz, x0i - x0[j, 0], y0i - x0[j, 1], z0i - x0[j, 2],
                                        1.0, horizon, half_lc, nu_slope, nu_offset)
            if r > 0.0:
                g = nus / r                    # nu s / r; the force density on i is -c V_j g del
                fbi = -((c * vol[j]) * g)
                fbj = -((c * vi) * g)
                fx += delx * fbi
                fy += dely * fbi
                fz += delz * fbi
                f[j, 0] -= delx * fbj
                f[j, 1] -= dely * fbj
                f[j, 2] -= delz * fbj
            key = order_key(stretch)
            ki = key if key < ki else ki
            if key < kmin[j]:
                kmin[j] = key
            if stretch > break_limit(s0i, s0[j], stab[b]):
                code[k] = 0
                nbroken += 1
        f[i, 0] += fx
        f[i, 1] += fy
        f[i, 2] += fz
        kmin[i] = ki
    return nbroken


@njit(parallel=True, cache=True)
def _phase(first, nslab, slab_ptr, points, x, x0, vol, indptr, indices, code, ctab, stab, s0, f, kmin,
           horizon, half_lc, nu_slope, nu_offset):
    """Slabs first, first + 2, ... in parallel (their writes never meet); returns the bonds broken."""
    m = (nslab - first + 1) // 2
    nbroken = 0
    for t in prange(m):
        s = first + 2 * t
        nbroken += _slab_rows(slab_ptr[s], slab_ptr[s + 1], points, x, x0, vol, indptr, indices, code, ctab,
                              stab, s0, f, kmin, horizon, half_lc, nu_slope, nu_offset)
    return nbroken


@njit(parallel=True, cache=True)
def _finish(f, kmin, s0_new, s00, alpha, bad):
    """s0_new from the min stretch keys (inf with no intact bond); flag non-finite forces."""
    for i in prange(f.shape[0]):
        key = kmin[i]
        s0_new[i] = np.inf if key == _KEY_NONE else s00 - alpha * from_order_key(key)
        if not (math.isfinite(f[i, 0]) and math.isfinite(f[i, 1]) and math.isfinite(f[i, 2])):
            bad[i] = 1


def half_bond_forces(x, x0, vol, half: HalfBonds, ctab, stab, s0, s0_new, f, horizon, half_lc, s00, alpha, bad,
                     kmin=None):
    """:func:`pdnet.kernels.bond_forces` on a half list: add the force densities to ``f``, break, update s0.

    Same arguments and physics (PMB with LAMMPS' volume factor, per-bond
    families through ``ctab`` / ``stab``, ``s0_new_i = s00 - alpha min_j s_ij``
    over the bonds intact at the start of the call, ``inf`` with none; a bond
    breaks if ``s > min(s0_i, s0_j, s0_b)`` with the s0 of the previous call).
    One loop serves the constant and the variable critical stretch (alpha = 0
    gives s0_new = s00). ``half.code`` is updated; returns the bonds broken.
    ``kmin`` (N,) int64 is scratch (allocated when not given).
    """
    n = x.shape[0]
    if kmin is None:
        kmin = np.empty(n, dtype=np.int64)
    kmin[:] = _KEY_NONE
    nu_slope, nu_offset = _nu_line(horizon, half_lc)
    args = (half.slab_ptr, half.slab_points, x, x0, vol, half.indptr, half.indices, half.code, ctab, stab, s0, f,
            kmin, horizon, half_lc, nu_slope, nu_offset)
    nbroken = _phase(0, half.n_slabs, *args) + _phase(1, half.n_slabs, *args)
    _finish(f, kmin, s0_new, s00, alpha, bad)
    return nbroken
