"""A quasi-static fracture run (:class:`pdnet.quasistatic.FractureRun`) as a pdnet run file.

:func:`write_fracture_run` writes it through the one run-file writer (:class:`pdnet.io.hdf5.RunFile`,
``kind = "quasi-static"``): the body, the curve as series (one row per equilibrium state: ``state``,
``strain``, ``stress`` [Pa], ``force`` [N], ``broken`` bonds, and the energies ``work``,
``strain_energy``, ``broken_energy``, ``released`` [J]), the damage of every point at chosen states
as snapshots (axes ``step``: the state, ``strain``: the load parameter) with the XDMF sidecar, and a
``/fracture`` group (the curve again, the pre-crack, the order in which bonds broke, the record as
JSON). :func:`read_fracture_run` reads it back.

A point's damage is the fraction of its bonds broken; the bonds broken by state k are those whose
last change in the run's ``order`` came before the state's count of changes.
"""
from __future__ import annotations

import json
import os

import numpy as np

from ..io.hdf5 import SCHEMA, RunFile, _text, open_run_file, reading

__all__ = ["write_fracture_run", "read_fracture_run", "damage_at_states", "snapshot_states"]

_SERIES = {"state": "1", "strain": "1", "stress": "Pa", "force": "N", "broken": "1", "work": "J",
           "strain_energy": "J", "broken_energy": "J", "released": "J"}


def damage_at_states(run, n_points: int, states) -> np.ndarray:
    """(len(states), n_points) damage (broken fraction of each point's bonds) at the curve's ``states``."""
    net = run.network
    counts = np.bincount(net.i, minlength=n_points) + np.bincount(net.j, minlength=n_points)
    gone = run.network.current_secant() == 0.0
    # where in the order of changes each broken bond made its last change (its break)
    last = np.full(net.n_pairs, -1, dtype=np.int64)
    last[run.order] = np.arange(run.order.size)
    out = np.zeros((len(states), n_points))
    for row, k in enumerate(states):
        b = np.flatnonzero(gone & (last >= 0) & (last < run.changed[k]))
        hit = np.bincount(net.i[b], minlength=n_points) + np.bincount(net.j[b], minlength=n_points)
        out[row] = np.divide(hit, counts, out=np.zeros(n_points), where=counts > 0)
    return out


def snapshot_states(run, n: int = 24) -> np.ndarray:
    """About ``n`` states of the curve, spread evenly over its bond changes, with the first, the
    peak and the last always among them (sorted, distinct)."""
    m = run.stress.size
    k_peak = int(np.argmax(run.stress))
    spread = np.searchsorted(run.changed, np.linspace(0, run.changed[-1], n), side="left")
    return np.unique(np.concatenate([[0, k_peak, m - 1], np.clip(spread, 0, m - 1)]))


def write_fracture_run(path, body, material, run, record: dict, *, seed=None, snapshots: int = 24,
                       overwrite: bool = True) -> str:
    """Write ``run`` (a FractureRun of ``body``, made of ``material``) to ``path`` with about
    ``snapshots`` damage snapshots (:func:`snapshot_states`); ``record``: the case's numbers (JSON).
    An existing file is replaced only once the new one is complete (``overwrite``)."""
    from .. import __version__
    from ..solver import _git_commit
    path = os.fspath(path)
    n = int(np.shape(body.positions)[0])
    prov = {"version": __version__, "git_commit": _git_commit(), "threads": 1,
            "seed": -1 if seed is None else int(seed), "solver": "quasi-static (pdnet.quasistatic.fracture)",
            "factorisations": int(run.factorisations), "solves": int(run.solves),
            "factor": str(run.extra.get("factor", "superlu"))}
    w = RunFile(path, positions=body.positions, volumes=body.volumes, groups=body.groups, material=material,
                bonds=(2 * run.network.n_pairs, run.network.n_pairs), driven=("bottom", "top"), provenance=prov,
                kind="quasi-static", series=_SERIES, fields=("damage",),
                snapshot_axes={"step": "1", "strain": "1"}, overwrite=overwrite)
    try:
        m = run.stress.size
        w.extend_series({"state": np.arange(m, dtype=np.float64), "strain": run.strain, "stress": run.stress,
                         "force": run.force, "broken": run.broken.astype(np.float64), "work": run.work,
                         "strain_energy": run.strain_energy, "broken_energy": run.broken_energy,
                         "released": run.released})
        states = snapshot_states(run, snapshots)
        for k, dmg in zip(states, damage_at_states(run, n, states)):
            w.append_snapshot({"step": int(k), "strain": float(run.strain[k])}, {"damage": dmg})
        crack = np.array(body.cracks[0].p0 + body.cracks[0].p1, dtype=float) if body.cracks else np.zeros(0)
        w.write_group("fracture", {"strain": (run.strain, "1"), "stress": (run.stress, "Pa"),
                                   "broken": (run.broken.astype(np.float64), "1"),
                                   "crack": (crack, "m (x0, y0, x1, y1)"),
                                   "order": (run.order.astype(np.int64), "pair index"),
                                   "pairs": (np.stack([run.network.i, run.network.j], axis=1), "point index")},
                      {"record": json.dumps(record, default=float), "stopped": run.stopped})
    except BaseException as e:
        w.__exit__(type(e), e, None)
        raise
    w.close(wall_time=float(run.wall_time), message=f"quasi-static fracture, stopped at {run.stopped}")
    return path


def read_fracture_run(path) -> dict:
    """strain, stress, broken, crack, record, snapshot_states, snapshot_strains, snapshots (damage),
    positions of a file written by :func:`write_fracture_run`."""
    with reading(path), open_run_file(path) as f:      # fails fast on a truncated or corrupted file
        if _text(f.attrs.get("schema")) != SCHEMA or "fracture" not in f:
            raise ValueError(f"{path}: not a pdnet quasi-static fracture run file")
        g = f["fracture"]
        return {"strain": g["strain"][:], "stress": g["stress"][:], "broken": g["broken"][:],
                "crack": g["crack"][:], "record": json.loads(_text(g.attrs["record"])),
                "snapshot_states": f["fields/step"][:], "snapshot_strains": f["fields/strain"][:],
                "snapshots": f["fields/damage"][:], "positions": f["static/positions"][:]}
