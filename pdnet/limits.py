"""What the machine can hold: memory estimates checked before large arrays are built.

A scene is estimated from its tables before anything is built (:func:`scene_memory`): its points
and bonds (the lattice offsets within the horizon, cut by the body's extent; for a fibre network
the points along its fibres and the neighbours a uniform density gives), at :data:`POINT_BYTES`
per point and :data:`PAIR_BYTES` per bond. The builders check again as they go (the block's
points, the neighbour list from a sample of the real neighbour counts).
"""
from __future__ import annotations

import math
import os
import warnings

import numpy as np

from .errors import UserError

__all__ = ["available_memory", "check_memory", "format_bytes", "lattice_neighbours", "POINT_BYTES", "PAIR_BYTES"]

#: peak bytes per point of a run (lattice, state, per-point arrays of the solver) and per bond
#: (the neighbour list while it is built, the bond table). Measured as the peak resident memory of
#: ``pdnet.scene`` fibre runs (1 to 4 x 10^5 points, horizons of 3 and 12 spacings, no output):
#: 126 B per point and 77 B per bond; these keep a margin over that.
POINT_BYTES = 150.0
PAIR_BYTES = 90.0


def available_memory() -> int:
    """Bytes of memory available to a new allocation (``MemAvailable``; total memory elsewhere)."""
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):
        return 1 << 62


def format_bytes(n: float) -> str:
    for unit, size in (("TB", 1e12), ("GB", 1e9), ("MB", 1e6), ("kB", 1e3)):
        if n >= size:
            return f"{n / size:.3g} {unit}"
    return f"{n:.0f} B"


def check_memory(nbytes: float, what: str) -> None:
    """Raise :class:`UserError` when ``what`` needs more than the available memory; warn (with the
    estimate) above half of it. Called before the arrays are built."""
    avail = available_memory()
    if nbytes > avail:
        raise UserError(f"{what} needs about {format_bytes(nbytes)}, more than the {format_bytes(avail)} "
                        "of memory available on this machine")
    if nbytes > 0.5 * avail:
        warnings.warn(f"{what} needs about {format_bytes(nbytes)} of the {format_bytes(avail)} of memory "
                      "available", RuntimeWarning, stacklevel=3)


def lattice_neighbours(counts, m: float) -> float:
    """Neighbours of a point of a simple-cubic lattice of ``counts`` = (nx, ny, nz) points within
    ``m`` spacings, at most: the integer offsets with ``i^2 + j^2 + k^2 <= m^2`` and ``|i| < nx``...
    (exact for an inner point of a body larger than the horizon; an upper bound for a body smaller
    than it). Counted for ``m`` up to 40, the ball's volume cut by the extent above."""
    counts = [max(1, int(c)) for c in counts]
    if not (math.isfinite(m) and m > 0):
        return 0.0
    if m <= 40:
        r = int(math.floor(m + 1e-9))
        axes = [np.arange(-min(r, c - 1), min(r, c - 1) + 1) ** 2 for c in counts]
        d2 = axes[0][:, None, None] + axes[1][None, :, None] + axes[2][None, None, :]
        return float(np.count_nonzero(d2 <= m * m + 1e-9) - 1)
    spans = [min(2 * m, c - 1) for c in counts]
    full = sum(s == 2 * m for s in spans)                 # axes on which the ball fits
    part = math.prod(s for s in spans if s < 2 * m) or 1.0
    ball = {0: 1.0, 1: 2 * m, 2: math.pi * m * m, 3: 4 / 3 * math.pi * m**3}[full]
    return float(min(math.prod(c for c in counts) - 1, ball * part))
