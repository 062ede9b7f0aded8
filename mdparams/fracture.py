"""External work, strain energy, crack initiation, total separation and G0 (paper Figs. 4b, 6).

Definitions
-----------
* ``W_ext(l) = integral_0^l F dl'`` (cumulative trapezoid over the box length along the axis);
* ``U = PE - PE0`` with PE the *extensive* potential energy (LJ logs are per atom by default);
* ``D = W_ext - U``: work not stored as potential energy (dissipated or released).

Criteria (each overridable by a strain value)
---------------------------------------------
* Initiation, ``"peak"`` (default): the strain of the maximum of the force smoothed by a centred
  moving average of width ``smooth`` in strain (default 0.02).
* Initiation, ``"dissipation"``: the strain after which D stays, to the end of the run, above
  its noise band ``mean + k sd`` (k = 3) measured over the linear elastic window, where all work
  is stored (paper Fig. 4b).
* Separation, ``"force"`` (default): the first strain after which the smoothed force stays
  below ``fraction`` (default 5 %) of its peak to the end of the run.
* Separation, ``"gap"``: the first dump frame, staying so to the end, with an empty slab across
  the fibre wider than the pair cutoff (nothing can then carry load across it).

``G0 = [D(separation) - D(initiation)] / A_cr`` with ``A_cr = pi R_eff^2`` just before
initiation: one area, the cross-section the crack has to cut, as in the paper (section 2.3:
the crack area grows from 0 at initiation to A_cr at separation). D at a strain is its
moving average over ``smooth``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .elastic import moving_average
from .errors import MDParamsError

__all__ = [
    "external_work",
    "dissipation",
    "initiation_peak",
    "initiation_dissipation",
    "separation_force",
    "separation_gap",
    "energy_release_rate",
    "FractureResult",
    "work_to_separation",
]


def external_work(length: np.ndarray, force: np.ndarray) -> np.ndarray:
    """Cumulative ``integral F dl`` by the trapezoid rule, starting at 0; shape of ``length``.

    Over a closed path (the length returning to its start) under a force that depends only on
    the length, the total is zero.
    """
    length = np.asarray(length, dtype=float)
    force = np.asarray(force, dtype=float)
    if length.shape != force.shape:
        raise MDParamsError(f"length and force differ in shape: {length.shape} vs {force.shape}")
    steps = 0.5 * (force[1:] + force[:-1]) * np.diff(length)
    return np.concatenate([[0.0], np.cumsum(steps)])


def dissipation(length: np.ndarray, force: np.ndarray, potential: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(W_ext, U, D)`` with ``U = PE - PE[0]`` and ``D = W_ext - U``."""
    w = external_work(length, force)
    u = np.asarray(potential, dtype=float) - float(potential[0])
    return w, u, w - u


def initiation_peak(strain: np.ndarray, force: np.ndarray, smooth: float = 0.02) -> float | None:
    """Strain at the maximum of the smoothed force.

    Returns None when the maximum lies within ``smooth`` of the end of the run: the force is
    still rising, so no peak (no initiation) was reached.
    """
    eps = np.asarray(strain, dtype=float)
    f = moving_average(eps, force, smooth)
    if not np.isfinite(f).any():
        raise MDParamsError("no finite force values to locate the peak")
    at = float(eps[int(np.nanargmax(f))])
    if at >= eps[-1] - smooth:
        return None
    return at


def initiation_dissipation(strain: np.ndarray, d: np.ndarray, window: tuple[float, float], k: float = 3.0) -> float | None:
    """Strain after which D stays above its elastic-window band ``mean + k sd`` for good.

    Returns None if D ends inside its band (nothing was ever dissipated beyond noise).
    """
    eps = np.asarray(strain, dtype=float)
    d = np.asarray(d, dtype=float)
    m = (eps >= window[0]) & (eps <= window[1])
    if m.sum() < 3:
        raise MDParamsError("too few rows in the elastic window to measure the noise band of D")
    top = d[m].mean() + k * d[m].std()
    inside = np.nonzero(d <= top)[0]
    if len(inside) == 0:
        return float(eps[0])
    last = int(inside[-1])
    if last == len(d) - 1:
        return None
    return float(eps[last])


def separation_force(strain: np.ndarray, force: np.ndarray, fraction: float = 0.05, smooth: float = 0.02) -> float | None:
    """First strain after which the smoothed force stays below ``fraction`` of its peak.

    Returns None when the run ends above that level (it never separated).
    """
    eps = np.asarray(strain, dtype=float)
    f = moving_average(eps, force, smooth)
    peak = np.nanmax(f)
    if not peak > 0:
        raise MDParamsError("the smoothed force is never positive: not a tensile run")
    above = np.nonzero(~(f < fraction * peak))[0]
    if len(above) == 0:
        return float(eps[0])
    last = int(above[-1])
    if last == len(f) - 1:
        return None
    return float(eps[last + 1])


def separation_gap(frame_strain: np.ndarray, gap: np.ndarray, cutoff: float) -> float | None:
    """First frame strain from which an empty slab wider than ``cutoff`` persists; None if the
    last frame has none."""
    eps = np.asarray(frame_strain, dtype=float)
    g = np.asarray(gap, dtype=float)
    closed = np.nonzero(~(g > cutoff))[0]
    if len(closed) == 0:
        return float(eps[0])
    last = int(closed[-1])
    if last == len(g) - 1:
        return None
    return float(eps[last + 1])


@dataclass(frozen=True)
class FractureResult:
    """G0 and what it was computed from (energies and areas in the caller's units)."""

    G0: float
    G0_uncertainty: float
    strain_initiation: float
    strain_separation: float
    D_initiation: float
    D_separation: float
    area: float


def _value_at(strain: np.ndarray, y: np.ndarray, at: float, smooth: float) -> float:
    ys = moving_average(strain, y, smooth)
    return float(np.interp(at, strain, ys))


def energy_release_rate(
    strain: np.ndarray,
    d: np.ndarray,
    r_eff_rows: np.ndarray,
    initiation: float,
    separation: float | None,
    *,
    smooth: float = 0.02,
    alternatives: list[tuple[float, float]] | None = None,
    noise: float = 0.0,
    path: str | None = None,
) -> FractureResult:
    """``G0 = [D(sep) - D(init)] / (pi R_eff(init)^2)``.

    Parameters
    ----------
    strain, d : numpy.ndarray
        Thermo rows: strain and ``D = W_ext - U``.
    r_eff_rows : numpy.ndarray
        R_eff interpolated to the rows (NaN where no frame brackets the row).
    initiation, separation : float or None
        Strains of the two events; None means the event never happened (no peak, or the fibre
        never separated), and G0 is then not defined: an error, never a made-up number.
    alternatives : list of (float, float), optional
        Other (initiation, separation) pairs from the other criteria; the largest change of G0
        among them is added in quadrature to the uncertainty.
    noise : float
        Standard deviation of D in the elastic window; adds ``sqrt(2) noise / A_cr``.
    """
    eps = np.asarray(strain, dtype=float)
    if initiation is None:
        raise MDParamsError("no crack initiation in this run (the force never peaks): G0 is not defined", path)
    if separation is None:
        raise MDParamsError(
            "the fibre never separates in this run (the force does not fall to zero and stay there): "
            "G0 is not defined",
            path,
        )
    if not separation > initiation:
        raise MDParamsError(f"separation strain {separation:.4g} is not after initiation {initiation:.4g}", path)
    before = np.nonzero((eps <= initiation) & np.isfinite(r_eff_rows))[0]
    if len(before) == 0:
        raise MDParamsError("no dump frame at or before crack initiation: cannot measure A_cr", path)
    area = float(np.pi * r_eff_rows[before[-1]] ** 2)

    def g0(a: float, b: float) -> tuple[float, float, float]:
        da = _value_at(eps, d, a, smooth)
        db = _value_at(eps, d, b, smooth)
        return (db - da) / area, da, db

    value, d_i, d_s = g0(initiation, separation)
    if not value > 0:
        raise MDParamsError(
            f"D = W_ext - U falls from {d_i:.4g} at initiation (strain {initiation:.4g}) to {d_s:.4g} at separation "
            f"(strain {separation:.4g}): G0 = {value:.4g} would be negative, which no crack gives "
            "(check the criteria or the strains given)", path)
    spread = 0.0
    for a, b in alternatives or []:
        if a is not None and b is not None and b > a:
            spread = max(spread, abs(g0(a, b)[0] - value))
    unc = float(np.hypot(spread, np.sqrt(2.0) * noise / area))
    return FractureResult(value, unc, initiation, separation, d_i, d_s, area)


def work_to_separation(strain: np.ndarray, w: np.ndarray, u: np.ndarray, area0: float, initiation: float | None,
                       separation: float | None, *, smooth: float = 0.02,
                       alternatives: list[float] | None = None) -> tuple[float, float, dict] | None:
    """``W_ext(separation) / A0`` with its uncertainty and its parts; None if the fibre never separates.

    ``W_ext(sep) = W_ext(init) + [D(sep) - D(init)] + [U(sep) - U(init)]`` exactly (D = W_ext - U
    and the moving average is linear), so per unit of A0 the work to separation is the work up to
    initiation, plus ``G0 A_cr / A0``, plus the potential energy gained from initiation to
    separation (new surfaces, chains left stretched), which G0 does not count. The parts are
    returned in that order under ``"initiation"``, ``"G0_A_cr"``, ``"potential"``. The uncertainty
    is the largest change over the other separation strains in ``alternatives``.
    """
    eps = np.asarray(strain, dtype=float)
    if separation is None:
        return None
    ws = _value_at(eps, w, separation, smooth)
    value = ws / area0
    spread = max((abs(_value_at(eps, w, b, smooth) - ws) / area0 for b in alternatives or [] if b is not None),
                 default=0.0)
    parts = {}
    if initiation is not None:
        wi, ui, us = (_value_at(eps, y, a, smooth) for y, a in ((w, initiation), (u, initiation), (u, separation)))
        parts = {"initiation": wi / area0, "G0_A_cr": ((ws - us) - (wi - ui)) / area0, "potential": (us - ui) / area0}
    return float(value), float(spread), parts
