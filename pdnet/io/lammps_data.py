"""LAMMPS data files of ``atom_style peri`` (Atoms line: id type volume density x y z).

Values in the file are in the LAMMPS unit style given (default ``micro``, the
style of the PERI decks); pdnet's Body is SI. Note LAMMPS' peri "density" is a
mass density (``set density`` sets rmass = rho), so it round-trips as a density.
"""
from __future__ import annotations

import os
import re

import numpy as np

from ..body import Body
from ..units import LAMMPS_STYLES

__all__ = ["read_lammps_data", "write_lammps_data", "LammpsDataError"]


class LammpsDataError(ValueError):
    """A LAMMPS data file that cannot be read; the message names the file and line."""


_HEADER = re.compile(r"^\s*(\d+)\s+(atoms|atom types)\s*$")
_BOX = re.compile(r"^\s*(\S+)\s+(\S+)\s+([xyz])lo\s+\1?.*$")


def _style(units: str):
    try:
        return LAMMPS_STYLES[units]
    except KeyError:
        raise ValueError(f"unknown LAMMPS unit style {units!r}; known: {sorted(LAMMPS_STYLES)}") from None


def read_lammps_data(path, units: str = "micro", lattice_constant: float | None = None):
    """Read an ``atom_style peri`` data file.

    Returns ``(body, info)``: a :class:`pdnet.Body` (SI; groups ``type<k>`` for
    each atom type) and a dict with ``ids`` (LAMMPS atom ids, in the body's
    point order, sorted by id), ``types``, ``density`` [kg/m^3] per point and
    ``box`` [m]. Raises :class:`LammpsDataError` naming the file and line.
    """
    path = os.fspath(path)
    us = _style(units)
    try:
        with open(path) as fh:
            lines = fh.read().splitlines()
    except OSError as e:
        raise LammpsDataError(f"{path}: cannot read ({e.strerror})") from None
    natoms = None
    box = np.zeros((3, 2))
    atoms_at = None
    for ln, line in enumerate(lines[1:], start=2):
        text = line.split("#", 1)[0].strip()
        if not text:
            continue
        m = _HEADER.match(text)
        if m:
            if m.group(2) == "atoms":
                natoms = int(m.group(1))
            continue
        parts = text.split()
        if len(parts) == 4 and parts[2] in ("xlo", "ylo", "zlo") and parts[3] == parts[2][0] + "hi":
            try:
                box["xyz".index(parts[2][0])] = [float(parts[0]), float(parts[1])]
            except ValueError:
                raise LammpsDataError(f"{path}:{ln}: bad box bounds {line!r}") from None
            continue
        if parts[0] == "Atoms":
            if len(parts) > 1 and parts[1] == "#" and len(parts) > 2 and parts[2] != "peri":
                raise LammpsDataError(f"{path}:{ln}: Atoms section is atom_style {parts[2]!r}, expected peri")
            style = line.split("#", 1)[1].strip() if "#" in line else "peri"
            if style != "peri":
                raise LammpsDataError(f"{path}:{ln}: Atoms section is atom_style {style!r}, expected peri")
            atoms_at = ln
            break
        if parts[0] in ("Velocities", "Masses", "Bonds"):
            continue
    if natoms is None:
        raise LammpsDataError(f"{path}: no 'N atoms' line in the header")
    if atoms_at is None:
        raise LammpsDataError(f"{path}: no 'Atoms' section")
    rows = []
    ln = atoms_at  # 1-based number of the Atoms line; lines[ln] is the next line
    while ln < len(lines) and not lines[ln].strip():
        ln += 1
    while ln < len(lines) and len(rows) < natoms:
        text = lines[ln].split("#", 1)[0].strip()
        ln += 1
        if not text:
            break
        parts = text.split()
        if len(parts) not in (7, 10):
            raise LammpsDataError(f"{path}:{ln}: expected 'id type volume density x y z [ix iy iz]', "
                                  f"got {len(parts)} fields: {text!r}")
        try:
            rows.append([float(p) for p in parts[:7]])
        except ValueError:
            raise LammpsDataError(f"{path}:{ln}: not a number in {text!r}") from None
    if len(rows) < natoms:
        raise LammpsDataError(f"{path}: truncated: the header declares {natoms} atoms, "
                              f"the Atoms section has {len(rows)} (ends at line {ln})")
    a = np.array(rows)
    ids = a[:, 0].astype(np.int64)
    if np.unique(ids).size != ids.size:
        raise LammpsDataError(f"{path}: duplicate atom ids in the Atoms section")
    order = np.argsort(ids, kind="stable")
    a = a[order]
    L = us.length
    types = a[:, 1].astype(np.int64)
    groups = {f"type{t}": np.flatnonzero(types == t) for t in np.unique(types)}
    try:
        body = Body(a[:, 4:7] * L, a[:, 2] * us.volume, groups=groups,
                    lattice_constant=None if lattice_constant is None else lattice_constant)
    except ValueError as e:
        raise LammpsDataError(f"{path}: {e}") from None
    info = {"ids": a[:, 0].astype(np.int64), "types": types, "density": a[:, 3] * us.density,
            "box": box * L}
    return body, info


def write_lammps_data(path, body: Body, density, units: str = "micro", ids=None, types=None,
                      pad: float = 0.0) -> str:
    """Write ``body`` as an ``atom_style peri`` data file in LAMMPS unit style ``units``.

    ``density`` [kg/m^3] scalar or per point; ``pad`` [m] widens the box on each side.
    Values are written with 17 significant digits (exact round trip).
    """
    path = os.fspath(path)
    us = _style(units)
    n = body.n
    rho = np.broadcast_to(np.asarray(density, dtype=float), (n,))
    ids = np.arange(1, n + 1) if ids is None else np.asarray(ids)
    types = np.ones(n, dtype=int) if types is None else np.asarray(types)
    x = body.positions / us.length
    lo = x.min(axis=0) - pad / us.length
    hi = x.max(axis=0) + pad / us.length
    hi = np.where(hi > lo, hi, lo + 1.0)
    with open(path, "w") as fh:
        fh.write(f"LAMMPS data file (atom_style peri, units {units}) written by pdnet\n\n")
        fh.write(f"{n} atoms\n{int(types.max())} atom types\n\n")
        for d, ax in enumerate("xyz"):
            fh.write(f"{lo[d]:.17g} {hi[d]:.17g} {ax}lo {ax}hi\n")
        fh.write("\nAtoms # peri\n\n")
        vol = body.volumes / us.volume
        dens = rho / us.density
        for k in range(n):
            fh.write(f"{ids[k]} {types[k]} {vol[k]:.17g} {dens[k]:.17g} "
                     f"{x[k, 0]:.17g} {x[k, 1]:.17g} {x[k, 2]:.17g}\n")
    return path
