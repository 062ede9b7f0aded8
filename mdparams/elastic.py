"""Young's modulus, Poisson's ratio and bulk modulus from a tensile run (paper section 2.3).

Linear window criterion (default)
---------------------------------
The window starts at the first row and ends at ``eps_hi``, the largest candidate end strain
(candidates from a few rows up to the peak of the smoothed stress) on which

1. a quadratic fit ``sigma = c0 + c1 eps + c2 eps^2`` changes its tangent modulus across the
   window by at most ``max_curvature`` (default 25 %): ``|2 c2 eps_hi| <= max_curvature c1``;
2. the slope of the straight-line fit is significant: ``E >= 3 se(E)``, where se is the
   ordinary least-squares standard error inflated for lag-1 autocorrelation of the
   residuals, ``sqrt((1 + rho) / (1 - rho))`` (thermo rows of MD are correlated in time).

No window passing both is "a strain range with no linear part": an error, not a guess. The user
can instead give the window ``(eps_lo, eps_hi)``.

Uncertainty of E: ``sqrt(se^2 + s^2)`` where ``s`` (window sensitivity) is the largest change of
E when the window end moves to 0.75 and 1.25 times ``eps_hi``.

Poisson's ratio: a straight-line fit ``R_eff = R0 (1 - nu eps)`` to the dump frames inside the
same window. ``K = E / (3 (1 - 2 nu))`` needs ``nu < 0.5``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import MDParamsError

__all__ = ["LinearFit", "linear_fit", "moving_average", "ElasticFit", "youngs_modulus", "PoissonFit", "poisson_ratio", "bulk_modulus"]


@dataclass(frozen=True)
class LinearFit:
    """``y = intercept + slope x`` by least squares.

    Attributes
    ----------
    slope, intercept : float
    slope_se, intercept_se : float
        Standard errors (autocorrelation-corrected when asked).
    cov : float
        Covariance of slope and intercept (same correction).
    n : int
    rho : float
        Lag-1 autocorrelation of the residuals.
    """

    slope: float
    intercept: float
    slope_se: float
    intercept_se: float
    cov: float
    n: int
    rho: float


def linear_fit(x: np.ndarray, y: np.ndarray, correct_autocorrelation: bool = True) -> LinearFit:
    """Least-squares straight line with standard errors.

    With ``correct_autocorrelation``, the variances are multiplied by ``(1 + rho) / (1 - rho)``
    (rho = lag-1 autocorrelation of the residuals, clipped to [0, 0.99]), the usual AR(1)
    effective-sample-size correction.
    """
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    n = len(x)
    if n < 3:
        raise MDParamsError(f"a straight-line fit needs at least 3 points, got {n}")
    xm, ym = x.mean(), y.mean()
    sxx = ((x - xm) ** 2).sum()
    if sxx == 0:
        raise MDParamsError("a straight-line fit needs at least two distinct x values")
    slope = ((x - xm) * (y - ym)).sum() / sxx
    intercept = ym - slope * xm
    res = y - intercept - slope * x
    s2 = (res**2).sum() / (n - 2)
    rho = 0.0
    if correct_autocorrelation and n > 3 and (res**2).sum() > 0:
        rho = float(np.clip((res[1:] * res[:-1]).sum() / (res**2).sum(), 0.0, 0.99))
    inflate = (1 + rho) / (1 - rho)
    var_slope = s2 / sxx * inflate
    var_intercept = s2 * (1.0 / n + xm**2 / sxx) * inflate
    cov = -xm * s2 / sxx * inflate
    return LinearFit(float(slope), float(intercept), float(np.sqrt(var_slope)), float(np.sqrt(var_intercept)), float(cov), n, rho)


def moving_average(x: np.ndarray, y: np.ndarray, width: float) -> np.ndarray:
    """Centred moving average of ``y`` over a window of ``width`` in ``x`` (x increasing);
    NaNs in y are ignored."""
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    ok = np.isfinite(y)
    cy = np.concatenate([[0.0], np.cumsum(np.where(ok, y, 0.0))])
    cn = np.concatenate([[0], np.cumsum(ok)])
    lo = np.searchsorted(x, x - width / 2, side="left")
    hi = np.searchsorted(x, x + width / 2, side="right")
    count = cn[hi] - cn[lo]
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(count > 0, (cy[hi] - cy[lo]) / np.maximum(count, 1), np.nan)


@dataclass(frozen=True)
class ElasticFit:
    """Result of :func:`youngs_modulus` (stress in the caller's unit).

    Attributes
    ----------
    E, E_uncertainty : float
    se : float
        Standard error of the slope (autocorrelation-corrected).
    sensitivity : float
        Largest change of E when the window end moves to 0.75x / 1.25x.
    window : (float, float)
        Strain window used.
    criterion : str
        ``"curvature<=0.25 and E>=3se"`` or ``"given"``.
    intercept : float
        Stress at zero strain of the fit.
    n : int
        Rows in the window.
    """

    E: float
    E_uncertainty: float
    se: float
    sensitivity: float
    window: tuple[float, float]
    criterion: str
    intercept: float
    n: int


def _curvature(eps: np.ndarray, sig: np.ndarray) -> tuple[float, float]:
    """(c1, c2) of a quadratic least-squares fit."""
    c2, c1, _ = np.polyfit(eps, sig, 2)
    return float(c1), float(c2)


def youngs_modulus(
    strain: np.ndarray,
    stress: np.ndarray,
    window: tuple[float, float] | None = None,
    *,
    max_curvature: float = 0.25,
    min_points: int = 10,
    smooth: float = 0.02,
    path: str | None = None,
) -> ElasticFit:
    """Young's modulus: slope of the linear part of a stress-strain series.

    Parameters
    ----------
    strain : numpy.ndarray
        Engineering strain, increasing, shape [n].
    stress : numpy.ndarray
        Stress, shape [n] (NaN rows are ignored).
    window : (float, float), optional
        Fit window in strain; default: the criterion in the module docstring.
    max_curvature : float
        Largest accepted relative change of the tangent modulus across the window.
    min_points : int
        Fewest rows a window may have.
    smooth : float
        Width in strain of the moving average used only to locate the stress peak, which
        bounds the candidate windows.
    path : str, optional
        Named in error messages.

    Raises
    ------
    MDParamsError
        If no window is linear (see the module docstring), or the given window holds fewer
        than ``min_points`` rows.
    """
    eps = np.asarray(strain, dtype=float)
    sig = np.asarray(stress, dtype=float)
    ok = np.isfinite(eps) & np.isfinite(sig)
    eps, sig = eps[ok], sig[ok]
    if len(eps) < min_points:
        raise MDParamsError(f"only {len(eps)} rows with a stress value; the modulus fit needs {min_points}", path)

    def fit(lo: float, hi: float) -> LinearFit | None:
        m = (eps >= lo) & (eps <= hi)
        if m.sum() < min_points:
            return None
        return linear_fit(eps[m], sig[m])

    def sensitivity(lo: float, hi: float, e: float) -> float:
        alt = []
        for f in (0.75, 1.25):
            h = lo + f * (hi - lo)
            if h <= eps.max() + 1e-12:
                r = fit(lo, h)
                if r is not None:
                    alt.append(abs(r.slope - e))
        return max(alt, default=0.0)

    if window is not None:
        lo, hi = float(window[0]), float(window[1])
        if not hi > lo:
            raise MDParamsError(f"the strain window must have eps_hi > eps_lo, got {window}", path)
        r = fit(lo, hi)
        if r is None:
            raise MDParamsError(f"the strain window {window} holds fewer than {min_points} rows", path)
        s = sensitivity(lo, hi, r.slope)
        return ElasticFit(r.slope, float(np.hypot(r.slope_se, s)), r.slope_se, s, (lo, hi), "given", r.intercept, r.n)

    lo = float(eps[0])
    smoothed = moving_average(eps, sig, smooth)
    top = float(eps[int(np.nanargmax(smoothed))]) if np.isfinite(smoothed).any() else float(eps[-1])
    first = float(eps[min(min_points, len(eps)) - 1])
    if top <= first:
        top = float(eps[-1])
    candidates = np.unique(np.geomspace(max(first - lo, 1e-12), top - lo, 60) + lo)
    best = None
    for hi in candidates:
        m = (eps >= lo) & (eps <= hi)
        if m.sum() < max(min_points, 4):
            continue
        r = linear_fit(eps[m], sig[m])
        c1, c2 = _curvature(eps[m], sig[m])
        if c1 <= 0 or abs(2 * c2 * (hi - lo)) > max_curvature * c1:
            continue
        if r.slope <= 0 or r.slope < 3 * r.slope_se:
            continue
        best = (hi, r)
    if best is None:
        raise MDParamsError(
            f"no linear part in the strain range [{eps[0]:.4g}, {eps[-1]:.4g}]: no window from the first row "
            f"up to the stress peak (strain {top:.4g}) has a significant slope (E >= 3 se) and a tangent "
            f"modulus changing by at most {max_curvature:.0%}; give the window explicitly if you know it",
            path,
        )
    hi, r = best
    s = sensitivity(lo, hi, r.slope)
    return ElasticFit(
        r.slope, float(np.hypot(r.slope_se, s)), r.slope_se, s, (lo, float(hi)),
        f"curvature<={max_curvature:g} and E>=3se", r.intercept, r.n,
    )


@dataclass(frozen=True)
class PoissonFit:
    """``R_eff = R0 (1 - nu eps)`` fitted to dump frames (radius in the caller's unit)."""

    nu: float
    nu_uncertainty: float
    R0: float
    R0_uncertainty: float
    n: int


def poisson_ratio(strain: np.ndarray, r_eff: np.ndarray, window: tuple[float, float], path: str | None = None) -> PoissonFit:
    """Poisson's ratio from the effective radius in the strain window.

    Raises
    ------
    MDParamsError
        If fewer than 3 frames fall inside the window.
    """
    eps = np.asarray(strain, dtype=float)
    r = np.asarray(r_eff, dtype=float)
    m = (eps >= window[0] - 1e-12) & (eps <= window[1] + 1e-12) & np.isfinite(r)
    if m.sum() < 3:
        raise MDParamsError(
            f"only {int(m.sum())} dump frames in the linear window {window[0]:.4g}..{window[1]:.4g}; "
            "Poisson's ratio needs at least 3 (dump more often in the elastic part)",
            path,
        )
    f = linear_fit(eps[m], r[m])
    a, b = f.intercept, f.slope
    nu = -b / a
    # first-order propagation: nu = -b/a
    var = (f.slope_se / a) ** 2 + (b * f.intercept_se / a**2) ** 2 - 2 * b / a**3 * f.cov
    return PoissonFit(float(nu), float(np.sqrt(max(var, 0.0))), float(a), f.intercept_se, f.n)


def bulk_modulus(E: float, nu: float, E_unc: float = 0.0, nu_unc: float = 0.0) -> tuple[float, float]:
    """``K = E / (3 (1 - 2 nu))`` and its propagated uncertainty.

    Raises
    ------
    MDParamsError
        For ``nu >= 0.5`` (K would be infinite or negative).
    """
    if not nu < 0.5:
        raise MDParamsError(f"Poisson's ratio {nu:.4g} >= 0.5: K = E/(3(1-2nu)) is not defined (incompressible or worse)")
    k = E / (3.0 * (1.0 - 2.0 * nu))
    dk_de = 1.0 / (3.0 * (1.0 - 2.0 * nu))
    dk_dnu = 2.0 * E / (3.0 * (1.0 - 2.0 * nu) ** 2)
    return float(k), float(np.hypot(dk_de * E_unc, dk_dnu * nu_unc))
