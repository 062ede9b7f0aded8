"""Simple-cubic lattice builders: block / plate and single fibre (SI)."""
from __future__ import annotations

import numpy as np

from ..body import Body
from ..limits import check_memory

__all__ = ["block", "plate", "fibre", "add_strips", "linear_profile"]


def _count(name: str, length: float, spacing: float) -> int:
    if not (np.isfinite(length) and length > 0):
        raise ValueError(f"{name} must be > 0, got {length!r}")
    ratio = length / spacing
    if not np.isfinite(ratio):
        raise ValueError(f"{name} = {length!r} m is not a finite number of spacings ({spacing!r} m)")
    n = int(round(ratio))
    if n < 1 or abs(n * spacing - length) > 1e-6 * spacing:
        raise ValueError(f"{name} = {length!r} m is not a whole number of spacings ({spacing!r} m)")
    return n


def block(size, spacing: float, *, origin=(0.0, 0.0, 0.0)) -> Body:
    """A box of points on a simple-cubic lattice at cell centres.

    Like LAMMPS' ``lattice sc dx origin 0.5 0.5 0.5`` + ``create_atoms`` in a
    region ``[0, Lx] x [0, Ly] x [0, Lz]``: points at ``origin + (i + 1/2) dx``,
    each of volume ``dx^3``. Point order: x fastest, then y, then z.

    Parameters
    ----------
    size : (Lx, Ly, Lz) [m], each a whole number of spacings.
    spacing : dx [m].
    origin : (3,) [m] corner of the box.
    """
    if not (np.isfinite(spacing) and spacing > 0):
        raise ValueError(f"spacing must be > 0, got {spacing!r}")
    counts = [_count(f"size[{k}]", float(s), spacing) for k, s in enumerate(size)]
    # about 200 bytes per point for the lattice and a simulation's per-point arrays
    check_memory(200.0 * float(np.prod(np.array(counts, dtype=float))),
                 f"a block of {' x '.join(map(str, counts))} points")
    # positions are built in kernel units (um) where the lattice values are exact
    # binary fractions, then converted: this keeps bond lengths at exactly the
    # horizon distance on the right side of the cut-off after unit conversion
    axes = [(np.arange(n) + 0.5) * spacing + o for n, o in zip(counts, origin)]
    z, y, x = np.meshgrid(axes[2], axes[1], axes[0], indexing="ij")
    pos = np.column_stack([x.ravel(), y.ravel(), z.ravel()])
    return Body(pos, np.full(pos.shape[0], spacing**3), lattice_constant=spacing)


def plate(width: float, height: float, thickness: float, spacing: float) -> Body:
    """A plate W (x) by H (y) by T (z): a :func:`block` (load direction y by convention)."""
    return block((width, height, thickness), spacing)


def fibre(length: float, spacing: float, n: int = 1) -> Body:
    """A straight fibre along x: a line (n = 1) or a thin rod of n x n points.

    Matches ``../shared/lammps/fibre.in`` (points at cell centres, volume dx^3).
    """
    if int(n) != n or n < 1:
        raise ValueError(f"fibre: n (points across) must be a positive integer, got {n!r}")
    return block((length, n * spacing, n * spacing), spacing)


def add_strips(body: Body, axis: int, width: float, names=("bottom", "top")) -> tuple[np.ndarray, np.ndarray]:
    """Add the two load strips: points within ``width`` of each end along ``axis``.

    Like the decks' regions ``INF..lo+width`` and ``hi-width..INF`` (inclusive),
    measured from the body's extent along ``axis`` as the lattice cells see it
    (points at cell centres: the extent is min - dx/2 .. max + dx/2).
    """
    x = body.positions[:, axis]
    half = 0.5 * (body.lattice_constant or 0.0)
    lo, hi = x.min() - half, x.max() + half
    if not (0 < width < 0.5 * (hi - lo)):
        raise ValueError(f"strip width {width!r} m must be > 0 and less than half the body ({hi - lo:.6g} m)")
    a = body.add_group(names[0], x <= lo + width)
    b = body.add_group(names[1], x >= hi - width)
    return a, b


def linear_profile(body: Body, axis: int, speed: float, strip: float, groups=("bottom", "top")) -> np.ndarray:
    """The paper's initial velocity: strips at -/+speed, linear in between.

    ``v_axis(x) = speed (x - xc) / (L/2 - strip)`` for the interior, continuous
    with the strips (a uniform strain rate from the first step). Returns (N, 3) [m/s].
    """
    x = body.positions[:, axis]
    half = 0.5 * (body.lattice_constant or 0.0)
    lo, hi = x.min() - half, x.max() + half
    xc = 0.5 * (lo + hi)
    v = np.zeros_like(body.positions)
    v[:, axis] = speed * (x - xc) / (0.5 * (hi - lo) - strip)
    v[body.group(groups[0]), axis] = -speed
    v[body.group(groups[1]), axis] = speed
    return v
