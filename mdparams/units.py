"""LAMMPS unit styles and their conversion to SI, in one place.

Every LAMMPS unit style (https://docs.lammps.org/units.html) is described by the SI value of
its base quantities. Derived quantities (force, pressure, energy per area) follow from them,
so a pressure times an area is a force in the same system. Results of mdparams are given in
SI-based reporting units (GPa, nm, mJ/m^2) whenever the style's scales are known; for
``units lj`` that needs the user's sigma [m], epsilon [J] and mass [kg]. Without them, LJ
results stay in reduced units and say so in their unit strings.

Examples
--------
>>> u = unit_system("real")
>>> round(u.pressure, 3)        # 1 atm in Pa
101325.0
>>> u = unit_system("lj", LJScales(sigma=3.4e-10, epsilon=1.65e-21, mass=6.63e-26))
>>> u.length
3.4e-10
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from pdnet.units import AVOGADRO, EV, KCAL, LAMMPS_STYLES, lj_system  # the one table of LAMMPS styles

from .errors import MDParamsError

__all__ = ["LJScales", "UnitSystem", "unit_system", "UNIT_STYLES", "AVOGADRO", "KCAL", "EV"]


@dataclass(frozen=True)
class LJScales:
    """The SI values of the LJ reduced units chosen by the user.

    Parameters
    ----------
    sigma : float
        Length unit [m].
    epsilon : float
        Energy unit [J].
    mass : float
        Mass unit [kg].
    """

    sigma: float
    epsilon: float
    mass: float

    def __post_init__(self):
        for name in ("sigma", "epsilon", "mass"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise MDParamsError(f"LJ scale {name} must be a positive finite number, got {value!r}")


@dataclass(frozen=True)
class UnitSystem:
    """SI values of one LAMMPS unit style's base units, plus what to call them.

    Attributes
    ----------
    style : str
        The LAMMPS unit style (``lj``, ``real``, ``metal``, ``si``, ``cgs``, ``electron``,
        ``micro``, ``nano``).
    length, energy, mass, time, pressure : float
        The SI value [m, J, kg, s, Pa] of one unit of that quantity in this style. Pressure is
        listed separately because LAMMPS' pressure unit is not always energy/length^3 (``real``
        and ``metal`` use atm and bar).
    reduced : bool
        True for ``lj`` without user scales: every factor is 1 and results are in LJ units.
    """

    style: str
    length: float
    energy: float
    mass: float
    time: float
    pressure: float
    reduced: bool = False

    @property
    def force(self) -> float:
        """SI value [N] of the style's force unit, energy/length."""
        return self.energy / self.length

    # Reporting units: (factor from SI, name). In reduced LJ units the names are LJ names.
    def report(self, quantity: str) -> tuple[float, str]:
        """Factor that turns an SI value into the reporting unit, and the unit's name.

        Parameters
        ----------
        quantity : {"stress", "length", "force", "energy", "energy_per_area", "dimensionless"}

        Returns
        -------
        (factor, unit) : tuple of float and str
            ``value_in_report_unit = value_in_SI * factor``.
        """
        if self.reduced:
            names = {
                "stress": "epsilon/sigma^3",
                "length": "sigma",
                "force": "epsilon/sigma",
                "energy": "epsilon",
                "energy_per_area": "epsilon/sigma^2",
                "dimensionless": "1",
            }
            if quantity not in names:
                raise MDParamsError(f"unknown quantity {quantity!r}")
            return 1.0, names[quantity]
        table = {
            "stress": (1e-9, "GPa"),
            "length": (1e9, "nm"),
            "force": (1e9, "nN"),
            "energy": (1.0, "J"),
            "energy_per_area": (1e3, "mJ/m^2"),
            "dimensionless": (1.0, "1"),
        }
        if quantity not in table:
            raise MDParamsError(f"unknown quantity {quantity!r}")
        return table[quantity]


# style -> (length [m], energy [J], mass [kg], time [s], pressure [Pa]), from pdnet.units' table
UNIT_STYLES: dict[str, tuple[float, float, float, float, float]] = {
    name: (u.length, u.energy, u.mass, u.time, u.pressure) for name, u in LAMMPS_STYLES.items()
}


def unit_system(style: str, lj_scales: LJScales | None = None) -> UnitSystem:
    """The :class:`UnitSystem` of a LAMMPS unit style.

    Parameters
    ----------
    style : str
        LAMMPS ``units`` argument.
    lj_scales : LJScales, optional
        SI values of sigma, epsilon and mass; only meaningful (and required for SI output)
        with ``style="lj"``.

    Returns
    -------
    UnitSystem

    Raises
    ------
    MDParamsError
        For an unknown style, or scales given for a style other than ``lj``.
    """
    if style == "lj":
        if lj_scales is None:
            return UnitSystem("lj", 1.0, 1.0, 1.0, 1.0, 1.0, reduced=True)
        u = lj_system(lj_scales.sigma, lj_scales.epsilon, lj_scales.mass)
        return UnitSystem("lj", u.length, u.energy, u.mass, u.time, u.pressure)
    if lj_scales is not None:
        raise MDParamsError(f"LJ scales were given but the unit style is {style!r}, not 'lj'")
    if style not in UNIT_STYLES:
        known = ", ".join(["lj", *UNIT_STYLES])
        raise MDParamsError(f"unknown LAMMPS unit style {style!r} (known: {known})")
    return UnitSystem(style, *UNIT_STYLES[style])
