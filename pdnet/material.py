"""The prototype micro-elastic brittle (PMB) material: constants derived in one place."""
from __future__ import annotations

import math
from dataclasses import dataclass, field

__all__ = ["PMB"]


def _check(name: str, value, *, positive: bool = True) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"PMB: {name} must be a number, got {value!r}") from None
    if not math.isfinite(v):
        raise ValueError(f"PMB: {name} must be finite, got {value!r}")
    if positive and v <= 0.0:
        raise ValueError(f"PMB: {name} must be > 0, got {value!r}")
    if not positive and v < 0.0:
        raise ValueError(f"PMB: {name} must be >= 0, got {value!r}")
    return v


@dataclass(frozen=True)
class PMB:
    """Bond-based prototype micro-elastic brittle material (Silling & Askari 2005).

    Pairwise force density ``f = c s V_j e`` on each intact bond, ``s`` the bond
    stretch and ``e`` its unit vector; a bond breaks irreversibly when
    ``s > min(s0_i, s0_j)`` with the variable critical stretch
    ``s0_i = s00 - alpha * min_j s_ij`` (taken from the previous step).

    Parameters (all SI)
    ----------
    c : float
        Micromodulus [N/m^6] (3D).
    horizon : float
        Horizon delta [m].
    s00 : float
        Critical stretch at zero compression [-].
    alpha : float, default 0.25
        Coefficient of the variable critical stretch [-] (0 gives a constant s0).
    density : float
        Mass density [kg/m^3] (keyword only).
    """

    c: float
    horizon: float
    s00: float
    alpha: float = 0.25
    density: float = field(default=None, kw_only=True)

    def __post_init__(self):
        if self.density is None:
            raise ValueError("PMB: density [kg/m^3] is required")
        for name in ("c", "horizon", "s00", "density"):
            object.__setattr__(self, name, _check(name, getattr(self, name)))
        object.__setattr__(self, "alpha", _check("alpha", self.alpha, positive=False))

    @classmethod
    def from_bulk(cls, *, K: float, G0: float, horizon: float, density: float,
                  alpha: float = 0.25) -> "PMB":
        """The 3D PMB constants from a bulk modulus and a critical energy release rate.

        ``c = 18 K / (pi delta^4)`` and ``s00 = sqrt(5 G0 / (9 K delta))``
        (Silling & Askari 2005; the paper's Eqs. for its Table 2).

        Parameters
        ----------
        K : bulk modulus [Pa]; G0 : critical energy release rate [J/m^2];
        horizon : [m]; density : [kg/m^3]; alpha : [-].
        """
        K = _check("K", K)
        G0 = _check("G0", G0)
        delta = _check("horizon", horizon)
        return cls(c=18.0 * K / (math.pi * delta**4),
                   horizon=delta,
                   s00=math.sqrt(5.0 * G0 / (9.0 * K * delta)),
                   alpha=alpha, density=density)

    @property
    def bulk_modulus(self) -> float:
        """K = pi c delta^4 / 18 [Pa] (the inverse of :meth:`from_bulk`)."""
        return math.pi * self.c * self.horizon**4 / 18.0

    @property
    def poisson_ratio(self) -> float:
        """The Poisson ratio of a 3D bond-based model is fixed at 1/4."""
        return 0.25

    @property
    def young_modulus(self) -> float:
        """E = 3 K (1 - 2 nu) = 3/2 K [Pa] (3D, nu = 1/4)."""
        return 1.5 * self.bulk_modulus

    @property
    def fracture_energy(self) -> float:
        """G0 = 9 K delta s00^2 / 5 [J/m^2] (the inverse of :meth:`from_bulk`)."""
        return 9.0 * self.bulk_modulus * self.horizon * self.s00**2 / 5.0

    def to_dict(self) -> dict:
        """The constants as a plain dict (SI)."""
        return {"c": self.c, "horizon": self.horizon, "s00": self.s00,
                "alpha": self.alpha, "density": self.density}
