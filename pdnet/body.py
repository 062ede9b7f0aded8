"""A peridynamic body: material points, their volumes, named groups and pre-cracks."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["Body", "SegmentCrack", "BandCrack"]


@dataclass(frozen=True)
class SegmentCrack:
    """A pre-crack: the segment p0-p1 in the x-y plane, extruded through all z.

    Every bond whose segment (projected on x-y) crosses the crack segment is never
    created (the geometric rule). For a single-layer plate this is the usual
    straight or inclined centre crack.

    Parameters
    ----------
    p0, p1 : (2,) array-like [m]
        End points of the crack segment in the x-y plane.
    """

    p0: tuple
    p1: tuple

    def __post_init__(self):
        p0 = tuple(float(v) for v in self.p0)
        p1 = tuple(float(v) for v in self.p1)
        if len(p0) != 2 or len(p1) != 2 or not np.all(np.isfinite(p0 + p1)):
            raise ValueError(f"SegmentCrack: p0 and p1 must be finite (x, y) pairs, got {self.p0}, {self.p1}")
        if p0 == p1:
            raise ValueError("SegmentCrack: p0 and p1 coincide (a crack of zero length)")
        object.__setattr__(self, "p0", p0)
        object.__setattr__(self, "p1", p1)

    def cuts(self, xi: np.ndarray, xj: np.ndarray) -> np.ndarray:
        """Boolean mask: the bond xi-xj (arrays (M, >=2)) crosses the crack segment."""
        a = np.asarray(self.p0)
        b = np.asarray(self.p1)
        p = xi[:, :2]
        q = xj[:, :2]

        def orient(u, v, w):
            return (v[..., 0] - u[..., 0]) * (w[..., 1] - u[..., 1]) - \
                   (v[..., 1] - u[..., 1]) * (w[..., 0] - u[..., 0])

        d1 = orient(a, b, p)
        d2 = orient(a, b, q)
        d3 = orient(p, q, a)
        d4 = orient(p, q, b)
        # proper crossing: the bond's ends on opposite sides of the crack line and
        # the crack's ends on opposite sides (or on) the bond line
        return (d1 * d2 < 0.0) & (d3 * d4 <= 0.0)


@dataclass(frozen=True)
class BandCrack:
    """The LAMMPS-compatible "band" pre-crack of ``../shared/lammps/plate.in``.

    LAMMPS cannot delete partner bonds, so its decks exclude, while the bond
    family is built, the pairs between the points just above and just below
    the crack line: bond i-j is absent iff ``|x_i - xc| <= a`` and
    ``|x_j - xc| <= a`` and ``(y_i - yc) (y_j - yc) < 0`` (``<=`` as LAMMPS'
    ``region block`` is inclusive). Near the tips it keeps a few bonds that
    cross the crack line, which the geometric :class:`SegmentCrack` removes.

    Parameters
    ----------
    center : (2,) [m] crack centre (xc, yc); half_length : a [m];
    axis : 0 (crack along x, the default) or 1 (along y).
    """

    center: tuple
    half_length: float
    axis: int = 0

    def __post_init__(self):
        c = tuple(float(v) for v in self.center)
        if len(c) != 2 or not np.all(np.isfinite(c)):
            raise ValueError(f"BandCrack: center must be a finite (x, y) pair, got {self.center}")
        if not (np.isfinite(self.half_length) and self.half_length > 0):
            raise ValueError(f"BandCrack: half_length must be > 0, got {self.half_length}")
        if self.axis not in (0, 1):
            raise ValueError(f"BandCrack: axis must be 0 or 1, got {self.axis}")
        object.__setattr__(self, "center", c)

    def cuts(self, xi: np.ndarray, xj: np.ndarray) -> np.ndarray:
        """Boolean mask: the band rule removes the bond xi-xj."""
        t, n = self.axis, 1 - self.axis
        a = self.half_length
        inside = (np.abs(xi[:, t] - self.center[t]) <= a) & (np.abs(xj[:, t] - self.center[t]) <= a)
        return inside & ((xi[:, n] - self.center[n]) * (xj[:, n] - self.center[n]) < 0.0)


@dataclass
class Body:
    """Material points of a peridynamic body (SI).

    Attributes
    ----------
    positions : (N, 3) float64 [m]
        Reference positions.
    volumes : (N,) float64 [m^3]
        Point volumes.
    groups : dict[str, (k,) int64]
        Named point groups (indices into ``positions``), e.g. load strips.
    cracks : list of SegmentCrack or BandCrack
        Pre-cracks: the bonds they cut are never created.
    lattice_constant : float or None [m]
        The grid spacing; the LAMMPS compatibility mode uses it for the horizon
        volume factor and the contact distance (LAMMPS' ``lattice`` constant).
    """

    positions: np.ndarray
    volumes: np.ndarray
    groups: dict = field(default_factory=dict)
    cracks: list = field(default_factory=list)
    lattice_constant: float | None = None

    def __post_init__(self):
        x = np.ascontiguousarray(self.positions, dtype=np.float64)
        if x.ndim != 2 or x.shape[1] != 3:
            raise ValueError(f"Body: positions must have shape (N, 3), got {x.shape}")
        if x.shape[0] == 0:
            raise ValueError("Body: no points")
        bad = np.flatnonzero(~np.isfinite(x).all(axis=1))
        if bad.size:
            raise ValueError(f"Body: positions of {bad.size} point(s) are not finite "
                             f"(first: point {bad[0]}, {x[bad[0]].tolist()})")
        v = np.asarray(self.volumes, dtype=np.float64)
        if v.ndim == 0:
            v = np.full(x.shape[0], float(v))
        if v.shape != (x.shape[0],):
            raise ValueError(f"Body: volumes must have shape ({x.shape[0]},), got {v.shape}")
        badv = np.flatnonzero(~(np.isfinite(v) & (v > 0)))
        if badv.size:
            raise ValueError(f"Body: volume of point {badv[0]} is {v[badv[0]]!r}; volumes must be finite and > 0")
        self.positions = x
        self.volumes = np.ascontiguousarray(v)
        groups = {}
        for name, idx in dict(self.groups).items():
            groups[name] = self._check_group(name, idx)
        self.groups = groups
        self.cracks = list(self.cracks)
        if self.lattice_constant is not None and not (np.isfinite(self.lattice_constant)
                                                      and self.lattice_constant > 0):
            raise ValueError(f"Body: lattice_constant must be > 0, got {self.lattice_constant}")
        self._check_coincident()

    def _check_group(self, name, idx) -> np.ndarray:
        idx = np.asarray(idx)
        if idx.dtype == bool:
            if idx.shape != (self.n,):
                raise ValueError(f"Body: group {name!r}: a boolean mask must have shape ({self.n},)")
            idx = np.flatnonzero(idx)
        idx = np.unique(idx.astype(np.int64))
        if idx.size and (idx[0] < 0 or idx[-1] >= self.n):
            raise ValueError(f"Body: group {name!r} has indices outside 0..{self.n - 1}")
        return idx

    def _check_coincident(self):
        if self.n < 2:
            return
        from scipy.spatial import cKDTree
        scale = np.cbrt(self.volumes.min())
        pairs = cKDTree(self.positions).query_pairs(1e-9 * scale, output_type="ndarray")
        if pairs.size:
            i, j = sorted(pairs[np.lexsort((pairs[:, 1], pairs[:, 0]))][0])
            d = float(np.linalg.norm(self.positions[i] - self.positions[j]))
            raise ValueError(f"Body: points {i} and {j} coincide at {self.positions[i].tolist()} "
                             f"(distance {d:.3g} m); remove or merge duplicate points")

    @property
    def n(self) -> int:
        """Number of points."""
        return self.positions.shape[0]

    def add_group(self, name: str, indices) -> np.ndarray:
        """Add (or replace) the group ``name`` given by indices or a boolean mask."""
        self.groups[name] = self._check_group(name, indices)
        return self.groups[name]

    def select_box(self, lo=(-np.inf,) * 3, hi=(np.inf,) * 3) -> np.ndarray:
        """Indices of the points with lo <= x <= hi component-wise (inclusive, like LAMMPS regions)."""
        lo = np.asarray(lo, dtype=float)
        hi = np.asarray(hi, dtype=float)
        return np.flatnonzero(np.all((self.positions >= lo) & (self.positions <= hi), axis=1))

    def group(self, name: str) -> np.ndarray:
        """The indices of group ``name`` (a clear KeyError if it does not exist)."""
        try:
            return self.groups[name]
        except KeyError:
            raise KeyError(f"Body has no group {name!r}; groups: {sorted(self.groups)}") from None
