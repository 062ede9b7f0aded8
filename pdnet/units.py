"""Units: SI inside, explicit conversions at the edges.

Every public quantity in pdnet is SI (m, kg, s, N, Pa, J). The peridynamics
literature (and the paper we implement) quotes PD constants in LAMMPS ``micro``
units (pg, um, us), e.g. the micromodulus ``c`` in pg/(us^2 um^5); this module
converts between the two.

The Numba kernels themselves run in LAMMPS ``micro`` units (see
:data:`KERNEL_UNITS`): the numbers of a micro-scale scene are then O(1) and a
scene imported from a LAMMPS ``units micro`` deck is evaluated with exactly the
same floating-point values as in LAMMPS, which is what lets pdnet's LAMMPS
compatibility mode reproduce LAMMPS to round-off.
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass

__all__ = [
    "UnitSystem", "LAMMPS_STYLES", "KERNEL_UNITS", "parse_quantity", "to_si", "from_si",
]


@dataclass(frozen=True)
class UnitSystem:
    """A mechanical unit system given by its base units in SI.

    Attributes
    ----------
    name : str
    length, mass, time : float
        One unit of length [m], mass [kg] and time [s] of this system.
    """

    name: str
    length: float
    mass: float
    time: float

    @property
    def force(self) -> float:
        """One unit of force in N."""
        return self.mass * self.length / self.time**2

    @property
    def energy(self) -> float:
        """One unit of energy in J."""
        return self.force * self.length

    @property
    def pressure(self) -> float:
        """One unit of pressure (stress) in Pa."""
        return self.force / self.length**2

    @property
    def velocity(self) -> float:
        """One unit of velocity in m/s."""
        return self.length / self.time

    @property
    def density(self) -> float:
        """One unit of mass density in kg/m^3."""
        return self.mass / self.length**3

    @property
    def volume(self) -> float:
        """One unit of volume in m^3."""
        return self.length**3

    @property
    def micromodulus(self) -> float:
        """One unit of the 3D PMB micromodulus c (force / length^6) in N/m^6."""
        return self.force / self.length**6

    @property
    def force_density(self) -> float:
        """One unit of force per volume (what LAMMPS PERI calls a per-atom force) in N/m^3."""
        return self.force / self.length**3


#: LAMMPS unit styles with fixed base units (``lj`` has none: its scales are the user's).
LAMMPS_STYLES: dict[str, UnitSystem] = {
    "si": UnitSystem("si", 1.0, 1.0, 1.0),
    "cgs": UnitSystem("cgs", 1e-2, 1e-3, 1.0),
    "micro": UnitSystem("micro", 1e-6, 1e-15, 1e-6),
    "nano": UnitSystem("nano", 1e-9, 1e-21, 1e-9),
    "metal": UnitSystem("metal", 1e-10, 1e-3 / 6.02214076e23, 1e-12),
    "real": UnitSystem("real", 1e-10, 1e-3 / 6.02214076e23, 1e-15),
}

#: The unit system the kernels compute in (see the module docstring).
KERNEL_UNITS = LAMMPS_STYLES["micro"]

# Named units accepted in scene files, "500 um", "1 um/us", "0.6819 pg/(us^2 um^5)".
_UNITS: dict[str, float] = {
    # length
    "m": 1.0, "mm": 1e-3, "um": 1e-6, "nm": 1e-9,
    # time
    "s": 1.0, "ms": 1e-3, "us": 1e-6, "ns": 1e-9,
    # mass
    "kg": 1.0, "g": 1e-3, "pg": 1e-15,
    # velocity
    "m/s": 1.0, "um/us": 1.0, "mm/s": 1e-3, "um/s": 1e-6,
    # density
    "kg/m^3": 1.0, "g/cm^3": 1e3, "pg/um^3": 1e3,
    # stress / modulus
    "Pa": 1.0, "kPa": 1e3, "MPa": 1e6, "GPa": 1e9,
    # energy release rate
    "J/m^2": 1.0, "mJ/m^2": 1e-3, "N/m": 1.0,
    # force
    "N": 1.0, "nN": 1e-9, "uN": 1e-6,
    # volume
    "m^3": 1.0, "um^3": 1e-18,
    # PMB micromodulus (3D)
    "N/m^6": 1.0, "pg/(us^2 um^5)": LAMMPS_STYLES["micro"].micromodulus,
    "nN/um^6": LAMMPS_STYLES["micro"].micromodulus,
    # force density (body force)
    "N/m^3": 1.0, "nN/um^3": 1e-9 / 1e-18,
    # dimensionless
    "": 1.0, "1": 1.0,
}

_QUANTITY = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*(.*?)\s*$")


def parse_quantity(value, name: str = "value") -> float:
    """Return ``value`` in SI.

    ``value`` is a number (taken as SI) or a string ``"<number> <unit>"`` with a
    unit from the table in this module, e.g. ``"500 um"`` or ``"1 um/us"``.
    Raises ``ValueError`` naming ``name`` for anything else.
    """
    if isinstance(value, bool):
        raise ValueError(f"{name}: expected a number or '<number> <unit>', got {value!r}")
    if isinstance(value, (int, float)):
        return float(value)
    if isinstance(value, str):
        m = _QUANTITY.match(value)
        if m is not None:
            number, unit = m.groups()
            unit = unit.replace(" ", "") if unit.startswith("pg/(") else unit
            if unit == "pg/(us^2um^5)":
                unit = "pg/(us^2 um^5)"
            if unit in _UNITS:
                return float(number) * _UNITS[unit]
            raise ValueError(f"{name}: unknown unit {unit!r} in {value!r}; known units: "
                             + ", ".join(sorted(u for u in _UNITS if u)))
    raise ValueError(f"{name}: expected a number (SI) or '<number> <unit>', got {value!r}")


def to_si(value: float, unit: str) -> float:
    """Convert ``value`` given in ``unit`` (a name from the unit table) to SI."""
    try:
        return value * _UNITS[unit]
    except KeyError:
        raise ValueError(f"unknown unit {unit!r}") from None


def from_si(value: float, unit: str) -> float:
    """Convert an SI ``value`` to ``unit`` (a name from the unit table)."""
    try:
        return value / _UNITS[unit]
    except KeyError:
        raise ValueError(f"unknown unit {unit!r}") from None


def is_finite_positive(x) -> bool:
    """True for a finite real number > 0."""
    try:
        return math.isfinite(x) and x > 0
    except TypeError:
        return False
