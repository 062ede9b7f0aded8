"""From the MD fibre to PD constants: the PMB constants and the calibrated horizon (paper section 3.2).

* :func:`pmb_constants` turns (K or E + nu, G0) and a horizon into ``PMB(c, s00)``
  (``c = 18 K/(pi delta^4)``, ``s00 = sqrt(5 G0/(9 K delta))``), from numbers,
  ``"<number> <unit>"`` strings or mdparams' ``FibreParameters``.
* :func:`fibre_test` (defined in :mod:`pdnet.protocols.fibre`, which drives the run) pulls the
  paper's single PD fibre to failure and reports its peak force, strength and strain at the peak.
* :func:`calibrate_horizon` finds the horizon whose PD fibre strength matches the
  MD fibre's, c and s0 recomputed from K and G0 at every trial (Brent's method on
  a bracket), and reports every trial.
* :func:`strain_scale` is the explicit factor the paper applies to PD strains so
  that the failure strains of PD and MD agree.
"""
from __future__ import annotations

import math
import time
import warnings
from dataclasses import dataclass, field


from .material import PMB
from .protocols.fibre import fibre_test
from .units import parse_quantity, to_si

__all__ = ["pmb_constants", "pmb_from_md", "fibre_test", "calibrate_horizon", "Calibration",
           "BracketError", "strain_scale"]


#: the dimension of each quantity the bridge takes (a unit of another dimension is refused)
_DIMENSIONS = {"G0": "energy per area", "horizon": "length", "density": "density", "E": "pressure",
               "K": "pressure", "nu": "dimensionless", "target_strength": "pressure", "bracket": "length"}


def _si(value, name, unit_kind=None):
    """A number (SI), a '<number> <unit>' string, or an mdparams Quantity -> SI float; a unit must
    have the dimension of ``name`` (:data:`_DIMENSIONS`)."""
    dimension = unit_kind or _DIMENSIONS.get(name)
    if value is None:
        return None
    if hasattr(value, "value") and hasattr(value, "unit"):          # mdparams Quantity
        if value.value is None:
            raise ValueError(f"{name} is not defined in the MD result ({value})")
        unit = value.unit
        if unit in ("1", "", "-"):
            return float(value.value)
        try:
            to_si(1.0, unit)
        except ValueError:
            raise ValueError(f"{name} is in {unit!r}, which is not an SI-convertible unit: reduced LJ "
                             f"results need the LJ scales (sigma, epsilon, mass) in mdparams") from None
        try:
            return to_si(float(value.value), unit, dimension)
        except ValueError as e:
            raise ValueError(f"{name}: {e}") from None
    return parse_quantity(value, name=name, dimension=dimension)


def pmb_constants(*, G0, horizon, density, K=None, E=None, nu=None, alpha: float = 0.25,
                  warn: bool = True) -> PMB:
    """The 3D PMB material of the paper from bulk data.

    Give ``K``, or ``E`` and ``nu`` (then ``K = E / (3 (1 - 2 nu))``). Values are
    SI numbers, ``"<number> <unit>"`` strings or mdparams Quantities.

    A 3D bond-based model has a fixed Poisson ratio of 1/4: matching K (as the
    paper does) makes the PD Young's modulus 3K/2, not the MD E; a warning says
    by how much when ``nu`` is given and is not 1/4.
    """
    G0 = _si(G0, "G0")
    delta = _si(horizon, "horizon")
    rho = _si(density, "density")
    if K is None:
        if E is None or nu is None:
            raise ValueError("give K, or E and nu")
        E = _si(E, "E")
        nu = _si(nu, "nu")
        if not 0 <= nu < 0.5:
            raise ValueError(f"nu = {nu} gives no finite bulk modulus (need 0 <= nu < 0.5)")
        K = E / (3.0 * (1.0 - 2.0 * nu))
    else:
        K = _si(K, "K")
        E = _si(E, "E") if E is not None else None
        nu = _si(nu, "nu") if nu is not None else None
    if warn and nu is not None and abs(nu - 0.25) > 1e-3:
        e_pd = 1.5 * K
        msg = (f"a 3D bond-based PMB model has Poisson ratio 1/4, not the MD nu = {nu:.3g}: matching "
               f"K = {K / 1e9:.4g} GPa gives a PD Young's modulus 3K/2 = {e_pd / 1e9:.4g} GPa")
        if E is not None:
            msg += f" ({(e_pd / E - 1) * 100:+.1f} % from the MD E = {E / 1e9:.4g} GPa)"
        warnings.warn(msg + "; the bulk (dilatational) response is the one kept", UserWarning, stacklevel=2)
    return PMB.from_bulk(K=K, G0=G0, horizon=delta, density=rho, alpha=alpha)


def pmb_from_md(params, horizon, density, alpha: float = 0.25, warn: bool = True) -> PMB:
    """:func:`pmb_constants` from mdparams' ``FibreParameters`` (K, nu, E and G0 with their units)."""
    return pmb_constants(K=params.K, E=params.E, nu=params.nu, G0=params.G0, horizon=horizon,
                         density=density, alpha=alpha, warn=warn)


class BracketError(ValueError):
    """The PD fibre's strengths at the ends of the horizon bracket do not contain the target (SI)."""

    def __init__(self, lo, hi, strength_lo, strength_hi, target):
        self.lo, self.hi, self.strength_lo, self.strength_hi, self.target = lo, hi, strength_lo, strength_hi, target
        side = "above" if target > max(strength_lo, strength_hi) else "below"
        super().__init__(f"horizons {lo * 1e6:.4g}..{hi * 1e6:.4g} um give PD fibre strengths "
                         f"{strength_lo / 1e6:.4g}..{strength_hi / 1e6:.4g} MPa; the target {target / 1e6:.4g} MPa "
                         f"lies {side} them")


@dataclass
class Calibration:
    """The result of :func:`calibrate_horizon` (SI)."""

    horizon: float
    material: PMB
    target_strength: float
    strength: float
    rel_error: float
    trials: list = field(default_factory=list)
    wall_time: float = 0.0

    def table(self) -> str:
        lines = ["trial  horizon [um]  c [pg/(us^2 um^5)]  s00        strength [MPa]  vs target"]
        for k, t in enumerate(self.trials):
            lines.append(f"{k:5d}  {t['horizon'] * 1e6:12.4f}  {t['c'] / 1e27:18.6g}  {t['s00']:.6f}  "
                         f"{t['strength'] / 1e6:14.6g}  {t['strength'] / self.target_strength - 1:+.2e}")
        return "\n".join(lines)


def calibrate_horizon(*, K, G0, density, target_strength, fibre: dict, bracket=(20e-6, 120e-6),
                      rtol: float = 1e-3, alpha: float = 0.25, max_trials: int = 30) -> Calibration:
    """The horizon at which the PD fibre's strength equals ``target_strength`` (paper section 3.2).

    Each evaluation is a PD run of :func:`fibre_test` on ``fibre`` (its keyword arguments:
    length, spacing, strip, speed; the paper's is ``pdnet.paper.data.FIBRE``) with c and s00 recomputed
    from K and G0 at the trial horizon. The strength falls with the horizon
    (about as delta^-2.5 for a line: c ~ delta^-4 over ~delta^2 bonds, s0 ~ delta^-1/2),
    so ``bracket`` (in m) must contain the root; Brent's method on
    log(strength / target) stops when the strength is within ``rtol`` of the target.

    On a grid the strength is a staircase in delta, not a smooth function: the
    bond family changes whenever delta crosses a lattice distance (for a line,
    every multiple of dx), so the root found is one delta of the step where the
    strength crosses the target, and a target inside a jump cannot be met (an error).
    """
    from scipy.optimize import brentq
    K = _si(K, "K")
    G0 = _si(G0, "G0")
    rho = _si(density, "density")
    target = _si(target_strength, "target_strength")
    if not (target > 0 and math.isfinite(target)):
        raise ValueError(f"target_strength must be > 0, got {target}")
    lo, hi = (_si(b, "bracket") for b in bracket)
    if not 0 < lo < hi:
        raise ValueError(f"bracket must be 0 < lo < hi, got {bracket}")
    trials = []
    cache = {}
    t0 = time.perf_counter()

    def g(delta):
        if delta in cache:
            return cache[delta]
        if len(trials) >= max_trials:
            raise RuntimeError(f"no convergence in {max_trials} PD runs")
        mat = PMB.from_bulk(K=K, G0=G0, horizon=delta, density=rho, alpha=alpha)
        r = fibre_test(mat, **fibre)
        trials.append({k: r[k] for k in ("horizon", "c", "s00", "peak_force", "strength", "strain_at_peak",
                                         "steps", "wall_time")})
        cache[delta] = math.log(r["strength"] / target)
        return cache[delta]

    g_lo, g_hi = g(lo), g(hi)
    if g_lo * g_hi > 0:
        raise BracketError(lo, hi, trials[0]["strength"], trials[1]["strength"], target)
    delta = brentq(g, lo, hi, xtol=1e-6 * lo, rtol=rtol / 10)
    best = min(trials, key=lambda t: abs(t["strength"] / target - 1))
    if abs(best["horizon"] - delta) > 1e-6 * delta:
        g(delta)
        best = trials[-1]
    mat = PMB.from_bulk(K=K, G0=G0, horizon=best["horizon"], density=rho, alpha=alpha)
    err = best["strength"] / target - 1
    if abs(err) > rtol:
        raise RuntimeError(f"calibration reached {err:+.2e}, not the tolerance {rtol}")
    return Calibration(best["horizon"], mat, target, best["strength"], err, trials, time.perf_counter() - t0)


def strain_scale(md_strain_at_peak: float, pd_strain_at_peak: float) -> float:
    """The paper's PD strain scale: the factor that maps the PD strain at the peak force onto the MD one."""
    if not (md_strain_at_peak > 0 and pd_strain_at_peak > 0):
        raise ValueError("strains at the peak must be > 0")
    return md_strain_at_peak / pd_strain_at_peak
