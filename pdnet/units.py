"""Units: SI inside, explicit conversions at the edges, every unit checked against its dimension.

Every public quantity in pdnet is SI (m, kg, s, N, Pa, J). The peridynamics
literature (and the paper we implement) quotes PD constants in LAMMPS ``micro``
units (pg, um, us), e.g. the micromodulus ``c`` in pg/(us^2 um^5); this module
converts between the two.

A unit string is accepted for a quantity only when its dimension is the quantity's:
``parse_quantity("15 kg", "horizon", "length")`` is an error that names the key, the unit
and the expected dimension.

The LAMMPS unit styles (:data:`LAMMPS_STYLES`) are the one table for pdnet and mdparams,
as https://docs.lammps.org/units.html defines them. ``real`` and ``metal`` are not
mass-length-time systems: their energy (kcal/mol, eV), pressure (atm, bar) and density
(g/cm^3) are units of their own, not derived from g/mol, Angstrom and fs/ps.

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
    "UnitSystem", "LAMMPS_STYLES", "KERNEL_UNITS", "DIMENSIONS", "parse_quantity", "to_si", "from_si",
    "lj_system", "parse_lj_scales", "LJ_SCALES", "protect_negative_values", "AVOGADRO", "KCAL", "EV", "ATM", "AMU", "HARTREE", "BOHR",
]

AVOGADRO = 6.02214076e23  # 1/mol, exact (SI 2019)
KCAL = 4184.0  # J per kcal (thermochemical), as LAMMPS uses
EV = 1.602176634e-19  # J, exact (SI 2019)
ATM = 101325.0  # Pa, exact
AMU = 1.0e-3 / AVOGADRO  # kg per g/mol
HARTREE = 4.3597447222071e-18  # J (CODATA 2018)
BOHR = 5.29177210903e-11  # m (CODATA 2018)


@dataclass(frozen=True)
class UnitSystem:
    """A LAMMPS unit style given by the SI value of its units.

    Attributes
    ----------
    name : str
    length, mass, time : float
        One unit of length [m], mass [kg] and time [s] of this system.
    energy_unit, pressure_unit, density_unit : float or None
        One unit of energy [J], pressure [Pa] and mass density [kg/m^3] where the style
        defines its own (``real``: kcal/mol, atm, g/cm^3; ``metal``: eV, bar, g/cm^3);
        None: derived from mass, length and time.
    """

    name: str
    length: float
    mass: float
    time: float
    energy_unit: float | None = None
    pressure_unit: float | None = None
    density_unit: float | None = None

    @property
    def force(self) -> float:
        """One unit of force in N (energy / length)."""
        if self.energy_unit is not None:
            return self.energy_unit / self.length
        return self.mass * self.length / self.time**2

    @property
    def energy(self) -> float:
        """One unit of energy in J."""
        if self.energy_unit is not None:
            return self.energy_unit
        return self.force * self.length

    @property
    def pressure(self) -> float:
        """One unit of pressure (stress) in Pa."""
        if self.pressure_unit is not None:
            return self.pressure_unit
        return self.force / self.length**2

    @property
    def velocity(self) -> float:
        """One unit of velocity in m/s."""
        return self.length / self.time

    @property
    def density(self) -> float:
        """One unit of mass density in kg/m^3."""
        if self.density_unit is not None:
            return self.density_unit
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


#: LAMMPS unit styles with fixed units (``lj`` has none: see :func:`lj_system`). Where the
#: manual's value of a derived unit is a round number, it is given exactly (the micro density
#: stays derived: the kernels convert with it, bit for bit as LAMMPS does).
LAMMPS_STYLES: dict[str, UnitSystem] = {
    "si": UnitSystem("si", 1.0, 1.0, 1.0),
    "cgs": UnitSystem("cgs", 1e-2, 1e-3, 1.0, 1e-7, 0.1, 1e3),    # erg, dyne/cm^2, g/cm^3
    "micro": UnitSystem("micro", 1e-6, 1e-15, 1e-6, None, 1e3),   # pg um^2/us^2, pg/(um us^2), pg/um^3
    "nano": UnitSystem("nano", 1e-9, 1e-21, 1e-9, None, 1e6, 1e6),  # ag nm^2/ns^2, ag/(nm ns^2), ag/nm^3
    "metal": UnitSystem("metal", 1e-10, AMU, 1e-12, EV, 1e5, 1e3),
    "real": UnitSystem("real", 1e-10, AMU, 1e-15, KCAL / AVOGADRO, ATM, 1e3),
    # electron: amu, Bohr, fs, Hartree; pressure in Pa (LAMMPS manual)
    "electron": UnitSystem("electron", BOHR, AMU, 1e-15, HARTREE, 1.0),
}


def lj_system(sigma: float, epsilon: float, mass: float) -> UnitSystem:
    """The ``lj`` style with the user's scales: sigma [m], epsilon [J], mass [kg].

    Time tau = sigma sqrt(m / epsilon), pressure epsilon / sigma^3, density m / sigma^3.
    """
    for name, v in (("sigma", sigma), ("epsilon", epsilon), ("mass", mass)):
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
            raise ValueError(f"LJ scale {name} must be a positive finite number, got {v!r}")
    return UnitSystem("lj", sigma, mass, sigma * math.sqrt(mass / epsilon), epsilon, epsilon / sigma**3,
                      mass / sigma**3)


#: The unit system the kernels compute in (see the module docstring).
KERNEL_UNITS = LAMMPS_STYLES["micro"]

#: The dimensions a quantity can have, as (mass, length, time) exponents.
DIMENSIONS: dict[str, tuple[int, int, int]] = {
    "dimensionless": (0, 0, 0),
    "length": (0, 1, 0),
    "area": (0, 2, 0),
    "volume": (0, 3, 0),
    "time": (0, 0, 1),
    "mass": (1, 0, 0),
    "speed": (0, 1, -1),
    "density": (1, -3, 0),
    "pressure": (1, -1, -2),
    "energy per area": (1, 0, -2),
    "force": (1, 1, -2),
    "energy": (1, 2, -2),
    "micromodulus": (1, -5, -2),
    "force density": (1, -2, -2),
}

# Named units accepted in scene files, "500 um", "1 um/us", "0.6819 pg/(us^2 um^5)":
# name -> (SI factor, dimension)
_UNITS: dict[str, tuple[float, str]] = {
    "m": (1.0, "length"), "mm": (1e-3, "length"), "um": (1e-6, "length"), "nm": (1e-9, "length"),
    "s": (1.0, "time"), "ms": (1e-3, "time"), "us": (1e-6, "time"), "ns": (1e-9, "time"),
    "kg": (1.0, "mass"), "g": (1e-3, "mass"), "pg": (1e-15, "mass"),
    "m/s": (1.0, "speed"), "um/us": (1.0, "speed"), "mm/s": (1e-3, "speed"), "um/s": (1e-6, "speed"),
    "kg/m^3": (1.0, "density"), "g/cm^3": (1e3, "density"), "pg/um^3": (1e3, "density"),
    "Pa": (1.0, "pressure"), "kPa": (1e3, "pressure"), "MPa": (1e6, "pressure"), "GPa": (1e9, "pressure"),
    "J/m^2": (1.0, "energy per area"), "mJ/m^2": (1e-3, "energy per area"), "N/m": (1.0, "energy per area"),
    "N": (1.0, "force"), "nN": (1e-9, "force"), "uN": (1e-6, "force"),
    "J": (1.0, "energy"), "eV": (EV, "energy"), "kcal/mol": (KCAL / AVOGADRO, "energy"),
    "A": (1e-10, "length"), "amu": (AMU, "mass"),
    "m^2": (1.0, "area"), "um^2": (1e-12, "area"), "nm^2": (1e-18, "area"),
    "m^3": (1.0, "volume"), "um^3": (1e-18, "volume"),
    "N/m^6": (1.0, "micromodulus"), "pg/(us^2 um^5)": (KERNEL_UNITS.micromodulus, "micromodulus"),
    "nN/um^6": (KERNEL_UNITS.micromodulus, "micromodulus"),
    "N/m^3": (1.0, "force density"), "nN/um^3": (1e-9 / 1e-18, "force density"),
    "": (1.0, "dimensionless"), "1": (1.0, "dimensionless"),
}

_QUANTITY = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*(.*?)\s*$")


def _a(word: str) -> str:
    """``word`` with its indefinite article: "a length", "an energy"."""
    return ("an " if word[0] in "aeiou" else "a ") + word


def _units_of(dimension: str | None) -> str:
    return ", ".join(sorted(u for u, (_, d) in _UNITS.items() if u and (dimension is None or d == dimension)))


def parse_quantity(value, name: str = "value", dimension: str | None = None) -> float:
    """Return ``value`` in SI.

    ``value`` is a finite number (taken as SI) or a string ``"<number> <unit>"`` with a
    unit from the table in this module, e.g. ``"500 um"`` or ``"1 um/us"``. With
    ``dimension`` (a key of :data:`DIMENSIONS`) the unit must have that dimension.
    Raises ``ValueError`` naming ``name`` for anything else (unknown unit, wrong
    dimension, NaN or infinity).
    """
    if dimension is not None and dimension not in DIMENSIONS:
        raise ValueError(f"unknown dimension {dimension!r}; known: {', '.join(DIMENSIONS)}")
    if isinstance(value, bool):
        raise ValueError(f"{name}: expected a number or '<number> <unit>', got {value!r}")
    if isinstance(value, (int, float)):
        out = float(value)
    elif isinstance(value, str) and (m := _QUANTITY.match(value)) is not None:
        number, unit = m.groups()
        unit = unit.replace(" ", "") if unit.startswith("pg/(") else unit
        if unit == "pg/(us^2um^5)":
            unit = "pg/(us^2 um^5)"
        if unit not in _UNITS:
            raise ValueError(f"{name}: unknown unit {unit!r} in {value!r}; known units"
                             + (f" of {dimension}" if dimension else "") + ": " + _units_of(dimension))
        factor, dim = _UNITS[unit]
        if dimension is not None and dim != dimension:
            raise ValueError(f"{name}: {value!r} is {_a(dim)}, expected {_a(dimension)} (units: {_units_of(dimension)})")
        out = float(number) * factor
    else:
        raise ValueError(f"{name}: expected a number (SI) or '<number> <unit>', got {value!r}")
    if not math.isfinite(out):
        raise ValueError(f"{name}: must be a finite number, got {value!r}")
    return out


#: the LJ scales a user gives (``--lj-scales SIGMA EPSILON MASS``) and the dimension of each
LJ_SCALES = (("sigma", "length"), ("epsilon", "energy"), ("mass", "mass"))


def parse_lj_scales(values, flag: str = "--lj-scales") -> tuple[float, float, float]:
    """(sigma [m], epsilon [J], mass [kg]) from three SI numbers or ``"<number> <unit>"`` strings.

    Each unit must have its scale's dimension (a length, an energy, a mass) and each value be
    finite and > 0; anything else raises ``ValueError`` naming ``flag``, the scale and the
    expected dimension, e.g. ``--lj-scales sigma: '0.5 kg' is a mass, expected a length``.
    """
    values = list(values)
    if len(values) != 3:
        raise ValueError(f"{flag}: expected 3 values (SIGMA EPSILON MASS), got {len(values)}")
    out = []
    for (name, dim), v in zip(LJ_SCALES, values):
        v = v.strip() if isinstance(v, str) else v
        try:
            x = float(v)                       # a bare number is SI
        except (TypeError, ValueError):
            x = parse_quantity(v, name=f"{flag} {name}", dimension=dim)
        if not math.isfinite(x):
            raise ValueError(f"{flag} {name} must be a finite {dim}, got {v!r}")
        if not x > 0:
            raise ValueError(f"{flag} {name} must be > 0 ({_a(dim)}), got {v!r}")
        out.append(x)
    return tuple(out)


def protect_negative_values(argv: list[str], flag: str, n: int) -> list[str]:
    """``argv`` with the ``n`` values after ``flag`` prefixed by a space when they start with '-'.

    argparse takes ``-0.5e-9`` (a negative number in exponent notation) for an option and then
    reports "expected 3 arguments"; with the space it reaches the value's own check, which says
    what is wrong with it. Values that parse as a number (an optional unit after it) only.
    """
    out = list(argv)
    for i, a in enumerate(out):
        if a == flag:
            for j in range(i + 1, min(i + 1 + n, len(out))):
                if out[j].startswith("-") and _QUANTITY.match(out[j]):
                    out[j] = " " + out[j]
    return out


def to_si(value: float, unit: str, dimension: str | None = None) -> float:
    """Convert ``value`` given in ``unit`` (a name from the unit table) to SI."""
    return value * _factor(unit, dimension)


def from_si(value: float, unit: str, dimension: str | None = None) -> float:
    """Convert an SI ``value`` to ``unit`` (a name from the unit table)."""
    return value / _factor(unit, dimension)


def _factor(unit: str, dimension: str | None) -> float:
    try:
        factor, dim = _UNITS[unit]
    except KeyError:
        raise ValueError(f"unknown unit {unit!r}") from None
    if dimension is not None and dim != dimension:
        raise ValueError(f"unit {unit!r} is a {dim}, expected a {dimension}")
    return factor


def is_finite_positive(x) -> bool:
    """True for a finite real number > 0."""
    try:
        return math.isfinite(x) and x > 0
    except TypeError:
        return False
