"""Linear elastic fracture mechanics of a centre crack in a finite plate (SI).

Geometry (paper Fig. 12): a plate of width 2W (x) loaded in y by a remote stress sigma, with a
centre crack of length 2a at the angle beta from the load direction (beta = 90 deg: mode I).

References
----------
- Tada's secant formula (paper Eq. 24; Tada, Paris & Irwin, *The Stress Analysis of Cracks
  Handbook*): ``K_I = sigma sqrt(pi a) sqrt(sec(pi a / 2W)) [1 - 0.025 (a/W)^2 + 0.06 (a/W)^4]``.
- Infinite plate, inclined crack: ``K_I = sigma sqrt(pi a) sin^2 beta``,
  ``K_II = sigma sqrt(pi a) sin beta cos beta``.
- Elliptical mixed-mode criterion (paper Eq. 25): ``(K_I/K_IC)^2 + (K_II/K_IIC)^2 = 1``.
- Maximum tangential stress (Erdogan & Sih 1963): the crack extends at ``theta_0`` with
  ``K_I sin theta_0 + K_II (3 cos theta_0 - 1) = 0``.
"""
from __future__ import annotations

import math

__all__ = ["tada_factor", "k_i_centre_crack", "mixed_mode_factors", "PAPER_FACTORS",
           "k_iic_elliptical", "mts_angle", "mts_angle_for_crack", "lefm_toughness"]

#: The paper's F_I, F_II at a/W = 0.4, beta = 60 deg (its section 4.1, from its ref. [134]).
PAPER_FACTORS = {"a_over_W": 0.4, "beta_deg": 60.0, "F_I": 0.8456, "F_II": 0.4497}


def _ratio(a_over_W) -> float:
    r = float(a_over_W)
    if not (math.isfinite(r) and 0.0 <= r < 1.0):
        raise ValueError(f"a_over_W must be in [0, 1) (a: half crack length, W: half plate width), got {a_over_W!r}")
    return r


def tada_factor(a_over_W: float) -> float:
    """The finite-width factor of paper Eq. 24: ``sqrt(sec(pi a/2W)) (1 - 0.025 r^2 + 0.06 r^4)``, r = a/W.

    1 at a/W = 0; 1.1091 at a/W = 0.4 (the paper's geometry); about 1 % accurate for any a/W.
    """
    r = _ratio(a_over_W)
    return math.sqrt(1.0 / math.cos(0.5 * math.pi * r)) * (1.0 - 0.025 * r**2 + 0.06 * r**4)


def k_i_centre_crack(sigma: float, a: float, W: float) -> float:
    """K_I [Pa sqrt(m)] of a centre crack 2a in a plate of width 2W under the remote stress sigma [Pa] (Eq. 24).

    ``a`` and ``W`` are half lengths [m] (the paper's defaults 100 um and 250 um give a/W = 0.4).
    """
    if not (math.isfinite(a) and a > 0):
        raise ValueError(f"a (half crack length) must be > 0 m, got {a!r}")
    if not (math.isfinite(W) and W > 0):
        raise ValueError(f"W (half plate width) must be > 0 m, got {W!r}")
    return float(sigma) * math.sqrt(math.pi * a) * tada_factor(a / W)


def mixed_mode_factors(beta_deg: float, a_over_W: float = 0.0, *, correction: str = "tada",
                       F_I: float | None = None, F_II: float | None = None) -> tuple[float, float]:
    """(F_I, F_II) with ``K_I = F_I sigma sqrt(pi a)``, ``K_II = F_II sigma sqrt(pi a)``.

    The infinite-plate closed forms ``sin^2 beta`` and ``sin beta cos beta`` (beta from the load
    direction) times a finite-width correction:

    - ``"tada"``: both times :func:`tada_factor` of a/W (at a/W = 0.4, beta = 60: 0.8318 and
      0.4802 against the paper's 0.8456 and 0.4497, -1.6 % and +6.8 %);
    - ``"projected"``: both times :func:`tada_factor` of the crack's projection on the width,
      ``a sin(beta) / W`` (0.8092 and 0.4672 there, -4.3 % and +3.9 %);
    - ``"none"``: the infinite plate (0.75 and 0.4330).

    ``F_I`` / ``F_II`` override the computed values (e.g. ``**PAPER_FACTORS`` minus the geometry keys,
    or the values of a handbook for your geometry).
    """
    b = float(beta_deg)
    if not (math.isfinite(b) and 0.0 < b <= 90.0):
        raise ValueError(f"beta_deg (crack angle from the load direction) must be in (0, 90], got {beta_deg!r}")
    r = _ratio(a_over_W)
    s, c = math.sin(math.radians(b)), math.cos(math.radians(b))
    if correction == "tada":
        f = tada_factor(r)
    elif correction == "projected":
        f = tada_factor(r * s)
    elif correction == "none":
        f = 1.0
    else:
        raise ValueError(f"correction must be 'tada', 'projected' or 'none', got {correction!r}")
    fi = s * s * f if F_I is None else float(F_I)
    fii = s * c * f if F_II is None else float(F_II)
    return fi, fii


def k_iic_elliptical(sigma_c: float, a: float, K_IC: float, F_I: float, F_II: float) -> float:
    """K_IIC [Pa sqrt(m)] from the elliptical criterion (Eq. 25) at the mixed-mode failure stress sigma_c [Pa].

    ``K_I = F_I sigma_c sqrt(pi a)``, ``K_II = F_II sigma_c sqrt(pi a)``,
    ``K_IIC = K_II / sqrt(1 - (K_I / K_IC)^2)``; needs ``K_I < K_IC`` (else the inclined crack
    failed above the mode-I toughness, and no K_IIC satisfies Eq. 25).
    """
    if not (math.isfinite(K_IC) and K_IC > 0):
        raise ValueError(f"K_IC must be > 0 Pa sqrt(m), got {K_IC!r}")
    if not (math.isfinite(a) and a > 0):
        raise ValueError(f"a (half crack length) must be > 0 m, got {a!r}")
    root = math.sqrt(math.pi * a)
    ki, kii = F_I * sigma_c * root, F_II * sigma_c * root
    q = ki / K_IC
    if not q < 1.0:
        raise ValueError(f"K_I = {ki:.4g} Pa sqrt(m) at the mixed-mode failure stress is not below K_IC = "
                         f"{K_IC:.4g}: Eq. 25 has no solution (K_I / K_IC = {q:.4f})")
    return kii / math.sqrt(1.0 - q * q)


def mts_angle(K_I: float, K_II: float) -> float:
    """The maximum-tangential-stress crack extension angle theta_0 [degrees] (Erdogan & Sih).

    ``theta_0 = 2 atan[(K_I - sqrt(K_I^2 + 8 K_II^2)) / (4 K_II)]``, measured from the crack
    plane; negative for K_II > 0 (the crack turns towards the perpendicular of the load); 0 in
    pure mode I and -70.53 deg in pure mode II.
    """
    if K_II == 0.0:
        return 0.0
    return math.degrees(2.0 * math.atan((K_I - math.sqrt(K_I * K_I + 8.0 * K_II * K_II)) / (4.0 * K_II)))


def mts_angle_for_crack(beta_deg: float) -> float:
    """theta_0 [degrees] of an inclined centre crack in an infinite homogeneous isotropic plate.

    Uses the infinite-plate K_I, K_II (the ratio K_II/K_I = cot beta); -43.2 deg at beta = 60.
    """
    fi, fii = mixed_mode_factors(beta_deg, 0.0, correction="none")
    return mts_angle(fi, fii)


def lefm_toughness(E: float, G: float, nu: float | None = None, plane: str = "stress") -> float:
    """``K = sqrt(E' G)`` [Pa sqrt(m)]: E' = E in plane stress, E / (1 - nu^2) in plane strain."""
    if not (E > 0 and G > 0):
        raise ValueError(f"E and G must be > 0, got E={E!r}, G={G!r}")
    if plane == "stress":
        return math.sqrt(E * G)
    if plane == "strain":
        if nu is None:
            raise ValueError("lefm_toughness: plane strain needs nu")
        return math.sqrt(E / (1.0 - nu * nu) * G)
    raise ValueError(f"plane must be 'stress' or 'strain', got {plane!r}")
