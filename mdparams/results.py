"""The result of an analysis: :class:`FibreParameters`, and its JSON form.

JSON contract (schema 1), consumed by the MD -> PD bridge::

    {
      "schema": "mdparams.FibreParameters/1",
      "units": "lj",                      # the LAMMPS unit style of the run
      "E":  {"value": 35.7, "unit": "epsilon/sigma^3", "uncertainty": 4.3},
      "nu": {...}, "K": {...}, "G0": {...}, "R0": {...},
      "strain_initiation": {...}, "strain_separation": {...},
      "peak_stress": {...}, "strain_at_peak": {...},   # optional (absent in files of older versions)
      "details": {...}                    # criteria, windows, alternatives, notes
    }

``value`` and ``uncertainty`` are numbers or ``null`` (``G0`` of a run that never separates).
Units are SI-based reporting units (GPa, nm, mJ/m^2) when the unit style's scales are known,
reduced LJ units (``epsilon/sigma^3``...) for ``lj`` without user scales.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

from .errors import MDParamsError

__all__ = ["Quantity", "FibreParameters", "SCHEMA", "QUANTITY_KEYS"]

SCHEMA = "mdparams.FibreParameters/1"
QUANTITY_KEYS = ("E", "nu", "K", "G0", "R0", "strain_initiation", "strain_separation", "peak_stress",
                 "strain_at_peak")
#: keys a FibreParameters JSON may lack (written before they existed): they read as not defined
OPTIONAL_KEYS = ("peak_stress", "strain_at_peak")


@dataclass(frozen=True)
class Quantity:
    """A number with its unit and (one standard) uncertainty; ``value`` None = not defined."""

    value: float | None
    unit: str
    uncertainty: float | None = None

    def to_dict(self) -> dict:
        return {"value": self.value, "unit": self.unit, "uncertainty": self.uncertainty}

    @classmethod
    def from_dict(cls, d: dict, key: str = "") -> "Quantity":
        if not isinstance(d, dict) or not {"value", "unit", "uncertainty"} <= set(d):
            raise MDParamsError(f"{key!r} must be an object with value, unit and uncertainty, got {d!r}")
        for name in ("value", "uncertainty"):
            if d[name] is not None and not isinstance(d[name], (int, float)):
                raise MDParamsError(f"{key}.{name} must be a number or null, got {d[name]!r}")
        return cls(None if d["value"] is None else float(d["value"]), str(d["unit"]),
                   None if d["uncertainty"] is None else float(d["uncertainty"]))

    def __str__(self) -> str:
        if self.value is None:
            return f"not defined [{self.unit}]"
        unc = "" if self.uncertainty is None else f" +- {_fmt(self.uncertainty)}"
        return f"{_fmt(self.value)}{unc} {self.unit}"


def _fmt(x: float) -> str:
    if x == 0 or not math.isfinite(x):
        return f"{x:g}"
    return f"{x:.4g}"


@dataclass(frozen=True)
class FibreParameters:
    """Elastic and fracture parameters of a nanofibre from one LAMMPS tensile run.

    Attributes
    ----------
    E : Quantity
        Young's modulus (slope of the linear part of stress vs engineering strain).
    nu : Quantity
        Poisson's ratio from ``R_eff = R0 (1 - nu eps)``.
    K : Quantity
        Bulk modulus ``E / (3 (1 - 2 nu))``.
    G0 : Quantity
        Critical energy release rate; ``value`` None when the fibre never separated.
    R0 : Quantity
        Effective radius at zero strain (intercept of the nu fit).
    strain_initiation, strain_separation : Quantity
        Strains of crack initiation and total separation (the latter None if none).
    peak_stress, strain_at_peak : Quantity
        The fibre's tensile strength sigma_f: the stress F / (pi R_eff^2) averaged over the strain
        window of the smoothing width centred on the peak of the equally averaged force (the
        thermal noise of one row is far larger), and the strain there.
    units : str
        LAMMPS unit style of the run.
    details : dict
        JSON-serialisable record of criteria, windows, alternative criteria and notes.
    """

    E: Quantity
    nu: Quantity
    K: Quantity
    G0: Quantity
    R0: Quantity
    strain_initiation: Quantity
    strain_separation: Quantity
    peak_stress: Quantity
    strain_at_peak: Quantity
    units: str
    details: dict = field(default_factory=dict, compare=False)

    def to_dict(self) -> dict:
        out: dict = {"schema": SCHEMA, "units": self.units}
        for key in QUANTITY_KEYS:
            out[key] = getattr(self, key).to_dict()
        out["details"] = self.details
        return out

    def to_json(self, path: str | Path | None = None, indent: int = 2) -> str:
        """The JSON text; also written to ``path`` if given."""
        text = json.dumps(self.to_dict(), indent=indent, allow_nan=False)
        if path is not None:
            Path(path).write_text(text + "\n")
        return text

    @classmethod
    def from_dict(cls, d: dict, source: str | None = None) -> "FibreParameters":
        missing = [k for k in (*QUANTITY_KEYS, "units") if k not in d and k not in OPTIONAL_KEYS]
        if missing:
            raise MDParamsError(f"FibreParameters JSON lacks {', '.join(missing)}", source)
        d = dict(d)
        for k in OPTIONAL_KEYS:
            d.setdefault(k, {"value": None, "unit": "1", "uncertainty": None})
        try:
            q = {k: Quantity.from_dict(d[k], k) for k in QUANTITY_KEYS}
        except MDParamsError as exc:
            raise MDParamsError(exc.reason, source) from None
        return cls(**q, units=str(d["units"]), details=d.get("details", {}))

    @classmethod
    def from_json(cls, text_or_path: str | Path) -> "FibreParameters":
        """From JSON text, or from a file path."""
        source = None
        text = str(text_or_path)
        if isinstance(text_or_path, Path) or not text.lstrip().startswith("{"):
            source = text
            try:
                text = Path(text_or_path).read_text()
            except OSError as exc:
                raise MDParamsError(f"cannot read: {exc.strerror}", source) from None
        try:
            d = json.loads(text)
        except json.JSONDecodeError as exc:
            raise MDParamsError(f"not JSON: {exc.msg}", source, exc.lineno) from None
        if not isinstance(d, dict):
            raise MDParamsError("FibreParameters JSON must be an object", source)
        return cls.from_dict(d, source)

    def table(self) -> str:
        """A plain-text table of the results with units."""
        names = {
            "E": "Young's modulus E",
            "nu": "Poisson's ratio nu",
            "K": "bulk modulus K",
            "G0": "energy release rate G0",
            "R0": "initial effective radius R0",
            "strain_initiation": "strain at crack initiation",
            "strain_separation": "strain at total separation",
            "peak_stress": "tensile strength (peak stress)",
            "strain_at_peak": "strain at the peak",
        }
        width = max(len(v) for v in names.values())
        lines = [f"{'units (LAMMPS)':<{width}}  {self.units}"]
        for key in QUANTITY_KEYS:
            lines.append(f"{names[key]:<{width}}  {getattr(self, key)}")
        for note in self.details.get("notes", []):
            lines.append(f"note: {note}")
        return "\n".join(lines)
