"""Stress-strain curves of a strip-loaded tensile test, Young's modulus and tensile strength (SI)."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["StressStrain", "stress_strain", "young_modulus", "ModulusFit", "tensile_strength",
           "DEFAULT_WINDOW"]

#: The "peak-fraction" window: rising branch with stress in [10 %, 50 %] of the peak stress.
DEFAULT_WINDOW = (0.10, 0.50)


@dataclass(frozen=True)
class StressStrain:
    """A stress-strain curve.

    Attributes
    ----------
    time : (n,) [s]
    strain : (n,) engineering strain of the gauge, ``(u_top - u_bottom) / gauge_length`` [-]
    stress : (n,) nominal stress, mean strip force / ``area`` [Pa]
    broken_bonds : (n,) or None, physical bonds broken at each output
    area : [m^2]; gauge_length : [m]
    """

    time: np.ndarray
    strain: np.ndarray
    stress: np.ndarray
    broken_bonds: np.ndarray | None
    area: float
    gauge_length: float


def stress_strain(series: dict, *, area: float, gauge_length: float, speed: float,
                  groups=(0, 1), axis: int = 1) -> StressStrain:
    """The stress-strain curve of a run whose two strips are driven apart at ``speed`` each.

    Stress = the mean of the two strips' reaction forces along the load axis (their drivers'
    forces, both positive in tension) divided by ``area`` (the network cross-section 2W x t);
    strain = ``2 * speed * time / gauge_length``: the strips move rigidly, so the deformable
    gauge is the part between them, ``gauge_length = 2L - 2 * strip`` (the length over which
    the initial velocity profile is linear).

    Parameters
    ----------
    series : ``RunResult.series`` (``time`` [s], ``reaction`` (n, n_groups, 3) [N], ``broken_bonds``)
    area : [m^2]; gauge_length : [m]; speed : each strip's speed [m/s]
    groups : (bottom, top) column indices of ``reaction`` (in the order of the boundary list)
    axis : load axis (1 = y)
    """
    for name, v in (("area", area), ("gauge_length", gauge_length), ("speed", speed)):
        if not (np.isfinite(v) and v > 0):
            raise ValueError(f"stress_strain: {name} must be > 0, got {v!r}")
    t = np.asarray(series["time"], dtype=float)
    r = np.asarray(series["reaction"], dtype=float)
    if r.ndim != 3 or r.shape[0] != t.shape[0]:
        raise ValueError(f"stress_strain: reaction must have shape ({t.shape[0]}, n_groups, 3), got {r.shape}")
    bot, top = groups
    force = 0.5 * (r[:, top, axis] - r[:, bot, axis])
    bb = series.get("broken_bonds")
    return StressStrain(time=t, strain=2.0 * speed * t / gauge_length, stress=force / area,
                        broken_bonds=None if bb is None else np.asarray(bb), area=float(area),
                        gauge_length=float(gauge_length))


def tensile_strength(curve: StressStrain) -> tuple[float, float]:
    """(peak stress [Pa], strain at the peak [-])."""
    k = int(np.argmax(curve.stress))
    return float(curve.stress[k]), float(curve.strain[k])


@dataclass(frozen=True)
class ModulusFit:
    """A straight-line fit ``stress = E * strain + b`` over a window of a curve.

    Attributes: ``E`` [Pa], ``intercept`` [Pa], ``strain_range`` (lo, hi) [-], ``n_points``,
    ``r2`` (coefficient of determination), ``criterion`` (how the window was chosen).
    """

    E: float
    intercept: float
    strain_range: tuple
    n_points: int
    r2: float
    criterion: str


def young_modulus(curve: StressStrain, *, method: str = "tangent", tolerance: float = 0.05,
                  window=None, strain_window=None, min_points: int = 5) -> ModulusFit:
    """Young's modulus: the least-squares slope of the linear part of the curve.

    Automatic window, ``method="tangent"`` (the default): the linear part of a strip-loaded PMB
    test lies between a concave-up start (the dynamic start-up: the strips start at full speed)
    and the concave-down softening of bond breaking, i.e. around the maximum of the tangent
    modulus. The window is the contiguous run of outputs on the rising branch, around the
    maximum of the (3-point smoothed) tangent modulus ``ds/de``, where the tangent stays within
    ``tolerance`` (5 %) of that maximum; if it holds fewer than ``min_points`` outputs, the
    tolerance is doubled until it does (up to 40 %), and ``criterion`` says which was used. It
    finds the same strain window for two materials whose curves differ only by a factor (a
    fixed stress-fraction window does not: it moves with the peak).

    ``method="peak-fraction"``: the rising branch with stress in ``window = (10 %, 50 %)`` of
    the peak stress.

    Parameters
    ----------
    curve : StressStrain
    method : "tangent" or "peak-fraction"
    tolerance : relative band of the tangent modulus that counts as linear
    window : (lo, hi) fractions of the peak stress for "peak-fraction"
    strain_window : (lo, hi) strain bounds [-]; overrides the automatic window
    min_points : the fewest outputs a fit accepts
    """
    e, s = curve.strain, curve.stress
    if e.size < 2:
        raise ValueError("young_modulus: the curve has fewer than 2 points")
    kpk = int(np.argmax(s))
    idx = np.arange(e.size)
    if strain_window is not None:
        lo, hi = (float(v) for v in strain_window)
        if not lo < hi:
            raise ValueError(f"young_modulus: strain_window must be (lo, hi) with lo < hi, got {strain_window!r}")
        sel = (e >= lo) & (e <= hi)
        crit = f"given strain window [{lo:.4g}, {hi:.4g}]"
    elif method == "tangent":
        if not 0 < tolerance < 1:
            raise ValueError(f"young_modulus: tolerance must be in (0, 1), got {tolerance!r}")
        k = np.arange(kpk + 1)
        if kpk < 2:
            raise ValueError(f"young_modulus: the peak is at output {kpk}; the rising branch is too short")
        tan = np.gradient(s[:kpk + 1], e[:kpk + 1])
        tan = np.convolve(np.pad(tan, 1, mode="edge"), np.ones(3) / 3, mode="valid")
        kmax = int(np.argmax(tan))
        tol = tolerance
        while True:
            ok = tan >= (1.0 - tol) * tan[kmax]
            lo = kmax
            while lo > 0 and ok[lo - 1]:
                lo -= 1
            hi = kmax
            while hi < kpk and ok[hi + 1]:
                hi += 1
            if hi - lo + 1 >= min_points or tol >= 0.4:
                break
            tol *= 2
        sel = np.zeros(e.size, dtype=bool)
        sel[lo:hi + 1] = True
        crit = f"tangent modulus within {tol:.0%} of its maximum on the rising branch"
    elif method == "peak-fraction":
        flo, fhi = DEFAULT_WINDOW if window is None else (float(v) for v in window)
        if not 0 <= flo < fhi <= 1:
            raise ValueError(f"young_modulus: window must be fractions (lo, hi) of the peak, 0 <= lo < hi <= 1, got {window!r}")
        rising = idx <= kpk
        cut = ""
        sel = rising & (s >= flo * s[kpk]) & (s <= fhi * s[kpk])
        crit = f"rising branch, stress in [{flo:.0%}, {fhi:.0%}] of the peak{cut}"
        if sel.sum() < min_points:
            sel = rising & (s > 0)
            crit = f"rising branch{cut} (the {flo:.0%}-{fhi:.0%} window held < {min_points} outputs)"
    else:
        raise ValueError(f"young_modulus: method must be 'tangent' or 'peak-fraction', got {method!r}")
    if sel.sum() < min_points:
        raise ValueError(f"young_modulus: only {int(sel.sum())} outputs in the window ({crit}); "
                         f"output more often (a smaller `every`) or give strain_window")
    x, y = e[sel], s[sel]
    A = np.column_stack([x, np.ones_like(x)])
    (E, b), *_ = np.linalg.lstsq(A, y, rcond=None)
    res = y - (E * x + b)
    ss = float(np.sum((y - y.mean()) ** 2))
    r2 = 1.0 - float(np.sum(res**2)) / ss if ss > 0 else 1.0
    return ModulusFit(E=float(E), intercept=float(b), strain_range=(float(x.min()), float(x.max())),
                      n_points=int(sel.sum()), r2=r2, criterion=crit)
