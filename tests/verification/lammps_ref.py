"""Readers for the outputs of the decks in ../shared/lammps (test support)."""
from __future__ import annotations

from pathlib import Path

import numpy as np


def read_fd(path) -> tuple[list[str], np.ndarray]:
    """The ``fix ave/time`` file: (column names, array)."""
    lines = Path(path).read_text().splitlines()
    names = lines[1].lstrip("#").split()
    data = np.loadtxt(path, comments="#", ndmin=2)
    return names, data


def read_dump(path) -> tuple[int, dict]:
    """One text dump frame (sorted by id): (timestep, {column: array})."""
    with open(path) as fh:
        lines = fh.read().splitlines()
    step = int(lines[1])
    n = int(lines[3])
    cols = lines[8].split()[2:]
    data = np.array([ln.split() for ln in lines[9:9 + n]], dtype=float)
    out = {c: data[:, k] for k, c in enumerate(cols)}
    order = np.argsort(out["id"])
    return step, {c: v[order] for c, v in out.items()}


def damage_dumps(prefix) -> dict[int, dict]:
    """Every ``<prefix>_damage.<step>.dump``: {step: columns}."""
    prefix = Path(prefix)
    frames = {}
    for p in prefix.parent.glob(prefix.name + "_damage.*.dump"):
        step, cols = read_dump(p)
        frames[step] = cols
    return dict(sorted(frames.items()))
