"""The prototype micro-elastic brittle (PMB) material: constants derived in one place."""
from __future__ import annotations

import math
from dataclasses import dataclass, field

__all__ = ["PMB", "BondFamily", "Families"]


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

    Three dimensions of the model (the constructors derive ``c`` and ``s00``):

    * 3D (:meth:`from_bulk`): ``c = 18 K/(pi delta^4)``, Poisson ratio 1/4;
    * 2D plane stress (:meth:`plane_stress`, a single layer of points of
      thickness t): ``c = 9 E/(pi t delta^3)``, Poisson ratio 1/3 (Ha & Bobaru);
    * 1D bar (:meth:`bar`, a line of points of cross-section A):
      ``c = 2 E/(A delta^2)`` (Bobaru et al. 2009).

    The kernels are the same for the three: a force density ``c s nu V_j e``
    summed over the bonds; only the constants differ. Point volumes must be
    ``t dx^2`` (2D) and ``A dx`` (1D) for the constants to mean E.

    Parameters (all SI)
    ----------
    c : float
        Micromodulus [N/m^6] (3D; the 2D and 1D constants have the same unit,
        the thickness or area is folded in).
    horizon : float
        Horizon delta [m].
    s00 : float
        Critical stretch at zero compression [-].
    alpha : float, default 0.25
        Coefficient of the variable critical stretch [-] (0 gives a constant s0).
    density : float
        Mass density [kg/m^3] (keyword only).
    dimension : 3, 2 or 1 (keyword only, default 3)
        Which model the constants belong to (used for E, nu, G0 and the wave speed).
    thickness : float [m] (2D only) ; area : float [m^2] (1D only)
    """

    c: float
    horizon: float
    s00: float
    alpha: float = 0.25
    density: float = field(default=None, kw_only=True)
    dimension: int = field(default=3, kw_only=True)
    thickness: float | None = field(default=None, kw_only=True)
    area: float | None = field(default=None, kw_only=True)

    def __post_init__(self):
        if self.density is None:
            raise ValueError("PMB: density [kg/m^3] is required")
        for name in ("c", "horizon", "s00", "density"):
            object.__setattr__(self, name, _check(name, getattr(self, name)))
        object.__setattr__(self, "alpha", _check("alpha", self.alpha, positive=False))
        if self.dimension not in (1, 2, 3):
            raise ValueError(f"PMB: dimension must be 1, 2 or 3, got {self.dimension!r}")
        if self.dimension == 2:
            if self.thickness is None:
                raise ValueError("PMB: a 2D (plane stress) model needs thickness [m]")
            object.__setattr__(self, "thickness", _check("thickness", self.thickness))
        elif self.thickness is not None:
            raise ValueError("PMB: thickness is for the 2D model only (dimension=2)")
        if self.dimension == 1:
            if self.area is None:
                raise ValueError("PMB: a 1D (bar) model needs area [m^2]")
            object.__setattr__(self, "area", _check("area", self.area))
        elif self.area is not None:
            raise ValueError("PMB: area is for the 1D model only (dimension=1)")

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
        if not math.isfinite(18.0 * K / (math.pi * max(delta**4, 1e-300))) or delta**4 == 0.0:
            raise ValueError(f"PMB.from_bulk: horizon = {delta!r} m gives c = 18 K / (pi delta^4) beyond "
                             "floating point; give the horizon in metres")
        return cls(c=18.0 * K / (math.pi * delta**4),
                   horizon=delta,
                   s00=math.sqrt(5.0 * G0 / (9.0 * K * delta)),
                   alpha=alpha, density=density)

    @classmethod
    def plane_stress(cls, *, E: float, G0: float, thickness: float, horizon: float, density: float,
                     alpha: float = 0.25) -> "PMB":
        """The 2D plane-stress PMB of a single layer of points (Ha & Bobaru 2010).

        ``c = 9 E/(pi t delta^3)`` and ``s00 = sqrt(4 pi G0/(9 E delta))``; the
        Poisson ratio is fixed at 1/3. Point volumes must be ``t dx^2``.

        Parameters
        ----------
        E : Young's modulus [Pa]; G0 : critical energy release rate [J/m^2];
        thickness : t [m]; horizon : [m]; density : [kg/m^3]; alpha : [-].
        """
        E = _check("E", E)
        G0 = _check("G0", G0)
        t = _check("thickness", thickness)
        delta = _check("horizon", horizon)
        if t * delta**3 == 0.0 or not math.isfinite(9.0 * E / (math.pi * t * delta**3)):
            raise ValueError(f"PMB.plane_stress: thickness {t!r} m and horizon {delta!r} m give c beyond "
                             "floating point; give them in metres")
        return cls(c=9.0 * E / (math.pi * t * delta**3), horizon=delta,
                   s00=math.sqrt(4.0 * math.pi * G0 / (9.0 * E * delta)),
                   alpha=alpha, density=density, dimension=2, thickness=t)

    @classmethod
    def bar(cls, *, E: float, G0: float, area: float, horizon: float, density: float,
            alpha: float = 0.25) -> "PMB":
        """The 1D PMB bar of a line of points of cross-section A (Bobaru et al. 2009).

        ``c = 2 E/(A delta^2)`` (the force across a section under a uniform
        strain eps is ``E A eps``) and ``s00 = sqrt(3 G0/(E delta))`` (breaking
        every bond across a section takes ``G0 A``). Point volumes must be ``A dx``.

        Parameters
        ----------
        E : Young's modulus [Pa]; G0 : critical energy release rate [J/m^2];
        area : A [m^2]; horizon : [m]; density : [kg/m^3]; alpha : [-].
        """
        E = _check("E", E)
        G0 = _check("G0", G0)
        A = _check("area", area)
        delta = _check("horizon", horizon)
        return cls(c=2.0 * E / (A * delta**2), horizon=delta,
                   s00=math.sqrt(3.0 * G0 / (E * delta)),
                   alpha=alpha, density=density, dimension=1, area=A)

    @property
    def bulk_modulus(self) -> float:
        """K [Pa]: 3D ``pi c delta^4 / 18`` (the inverse of :meth:`from_bulk`); 2D/1D: ``E/(3(1 - 2 nu))``."""
        if self.dimension == 3:
            return math.pi * self.c * self.horizon**4 / 18.0
        if self.dimension == 2:
            return self.young_modulus          # nu = 1/3: E/(3 (1 - 2/3)) = E
        raise ValueError("PMB: a 1D bar has no bulk modulus (only E)")

    @property
    def poisson_ratio(self) -> float:
        """Fixed by the bond-based model: 1/4 (3D), 1/3 (2D plane stress); a 1D bar has none (0)."""
        return {3: 0.25, 2: 1.0 / 3.0, 1: 0.0}[self.dimension]

    @property
    def young_modulus(self) -> float:
        """E [Pa]: 3D ``3/2 K``; 2D ``pi c t delta^3/9``; 1D ``c A delta^2/2``."""
        if self.dimension == 3:
            return 1.5 * self.bulk_modulus
        if self.dimension == 2:
            return math.pi * self.c * self.thickness * self.horizon**3 / 9.0
        return 0.5 * self.c * self.area * self.horizon**2

    @property
    def fracture_energy(self) -> float:
        """G0 [J/m^2]: 3D ``9 K delta s00^2/5``; 2D ``9 E delta s00^2/(4 pi)``; 1D ``E delta s00^2/3``."""
        if self.dimension == 3:
            return 9.0 * self.bulk_modulus * self.horizon * self.s00**2 / 5.0
        if self.dimension == 2:
            return 9.0 * self.young_modulus * self.horizon * self.s00**2 / (4.0 * math.pi)
        return self.young_modulus * self.horizon * self.s00**2 / 3.0

    @property
    def wave_speed(self) -> float:
        """The long-wave longitudinal speed of the continuum model [m/s].

        3D: ``sqrt((lambda + 2 mu)/rho) = sqrt(6/5 E/rho)`` (nu = 1/4); 2D plane
        stress: ``sqrt(E/((1 - nu^2) rho)) = sqrt(9/8 E/rho)``; 1D: ``sqrt(E/rho)``.
        """
        factor = {3: 1.2, 2: 9.0 / 8.0, 1: 1.0}[self.dimension]
        return math.sqrt(factor * self.young_modulus / self.density)

    def to_dict(self) -> dict:
        """The constants as a plain dict (SI); 2D/1D add dimension and thickness or area."""
        d = {"c": self.c, "horizon": self.horizon, "s00": self.s00,
             "alpha": self.alpha, "density": self.density}
        if self.dimension != 3:
            d["dimension"] = self.dimension
            d["thickness" if self.dimension == 2 else "area"] = \
                self.thickness if self.dimension == 2 else self.area
        return d


@dataclass(frozen=True)
class BondFamily:
    """One family of bonds: its own micromodulus and critical stretch.

    Parameters (SI)
    ----------
    name : str
        What the family is (e.g. "fibre", "tie", "junction").
    c : float
        Micromodulus [N/m^6]: the pairwise force density is ``c s V_j e``.
    s0 : float, default inf
        Critical stretch [-]: a bond of the family breaks when ``s > s0``
        (``inf``: it never breaks, e.g. the bonds held by a grip).
    law : pdnet.law.BondLaw, optional
        The shape of the bond's force (:mod:`pdnet.law`): the PMB law ``Brittle(s0)`` when not
        given; a law's break stretch is the family's ``s0``.
    """

    name: str
    c: float
    s0: float = math.inf
    law: object = None

    def __post_init__(self):
        object.__setattr__(self, "c", _check(f"family {self.name!r}: c", self.c, positive=False))
        s0 = float(self.s0)
        if not (s0 > 0.0):          # inf allowed, nan refused
            raise ValueError(f"BondFamily {self.name!r}: s0 must be > 0 (inf: unbreakable), got {self.s0!r}")
        from .law import BondLaw, Brittle
        if self.law is None:
            object.__setattr__(self, "law", Brittle(s0))
        elif not isinstance(self.law, BondLaw):
            raise TypeError(f"BondFamily {self.name!r}: law must be a pdnet.law.BondLaw, got {type(self.law).__name__}")
        elif math.isinf(s0):
            s0 = self.law.break_stretch     # the law's break is the family's critical stretch
        elif s0 != self.law.break_stretch:
            raise ValueError(f"BondFamily {self.name!r}: s0 {s0!r} differs from its law's break stretch "
                             f"{self.law.break_stretch!r} (give one of them)")
        object.__setattr__(self, "s0", s0)

    @property
    def brittle(self) -> bool:
        """True when the family follows the PMB law (linear to its break)."""
        from .law import Brittle
        return isinstance(self.law, Brittle)


@dataclass(frozen=True)
class Families:
    """The material of a body whose bonds carry their own constants: a table of bond families.

    Each directed bond stores its family's row (one byte, see
    :mod:`pdnet.kernels`); a bond of family k acts with ``families[k].c`` and
    breaks at ``families[k].s0`` (a constant critical stretch: the variable
    critical stretch ``alpha`` of :class:`PMB` is a point-cloud device and is
    not used here). At most 255 families.

    Parameters (SI)
    ----------
    families : sequence of BondFamily
    density : float
        Mass density of the points [kg/m^3].
    wave_speed : float
        The fastest longitudinal wave speed of the body [m/s] (used to scale
        the blow-up check; e.g. ``sqrt(E_f/rho)`` for fibres).
    """

    families: tuple
    density: float
    wave_speed: float

    def __post_init__(self):
        fams = tuple(self.families)
        if not fams or len(fams) > 255:
            raise ValueError(f"Families: 1 to 255 families, got {len(fams)}")
        if not all(isinstance(f, BondFamily) for f in fams):
            raise TypeError("Families: every entry must be a BondFamily")
        names = [f.name for f in fams]
        if len(set(names)) != len(names):
            raise ValueError(f"Families: family names must be unique, got {names}")
        object.__setattr__(self, "families", fams)
        object.__setattr__(self, "density", _check("density", self.density))
        object.__setattr__(self, "wave_speed", _check("wave_speed", self.wave_speed))

    def index(self, name: str) -> int:
        """The 0-based index of the family called ``name``."""
        for k, f in enumerate(self.families):
            if f.name == name:
                return k
        raise KeyError(f"no bond family {name!r}; families: {[f.name for f in self.families]}")

    def tables(self) -> tuple:
        """(c [N/m^6], s0 [-]) as lists indexed by bond code: row 0 the broken bond, row k+1 family k."""
        return [0.0] + [f.c for f in self.families], [math.inf] + [f.s0 for f in self.families]

    def laws(self) -> list:
        """The bond law of each bond code (:mod:`pdnet.law`): row 0 (the broken bond) None, row k+1 family k's."""
        return [None] + [f.law for f in self.families]

    def to_dict(self) -> dict:
        """The table as plain values (SI): names, c and s0 per family, density, wave speed."""
        return {"families": ",".join(f.name for f in self.families),
                "family_c": [f.c for f in self.families],
                "family_s0": [f.s0 for f in self.families],
                "density": self.density, "wave_speed": self.wave_speed}
