"""SI <-> kernel-unit conversion (kernel units: LAMMPS micro, see pdnet.units)."""
from __future__ import annotations

import numpy as np

from .units import KERNEL_UNITS as KU


def snap(values, digits: int = 15):
    """Round to ``digits`` significant decimal digits (the nearest double of that decimal).

    A SI value such as 2.5e-6 m divided by 1e-6 m is 2.4999999999999996 um;
    rounding to 15 digits recovers 2.5 exactly, so lattice symmetry (and the
    bit-for-bit agreement with a LAMMPS ``units micro`` deck) survives the
    unit conversion. The change is below 5e-16 relative.
    """
    x = np.asarray(values, dtype=np.float64)
    scalar = x.ndim == 0
    x = np.atleast_1d(x).copy()
    nz = (x != 0) & np.isfinite(x)
    if nz.any():
        e = np.floor(np.log10(np.abs(x[nz]))).astype(int)
        k = digits - 1 - e
        out = np.empty(k.shape)
        pos = k >= 0
        kp = np.minimum(k[pos], 22)
        sp = 10.0 ** kp
        out[pos] = np.round(x[nz][pos] * sp) / sp
        kn = np.minimum(-k[~pos], 22)
        sn = 10.0 ** kn
        out[~pos] = np.round(x[nz][~pos] / sn) * sn
        x[nz] = out
    return float(x[0]) if scalar else x


def length(v):
    return snap(np.asarray(v, dtype=float) / KU.length)


def time(v):
    return snap(np.asarray(v, dtype=float) / KU.time)


def velocity(v):
    return snap(np.asarray(v, dtype=float) / KU.velocity)


def density(v):
    return snap(np.asarray(v, dtype=float) / KU.density)


def volume(v):
    return snap(np.asarray(v, dtype=float) / KU.volume)


def micromodulus(v):
    return snap(np.asarray(v, dtype=float) / KU.micromodulus)


def force_density(v):
    return snap(np.asarray(v, dtype=float) / KU.force_density)
