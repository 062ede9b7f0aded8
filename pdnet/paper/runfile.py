"""The paper's tensile runs as pdnet run files (schema ``pdnet-run``, readable by ``pdnet info``).

:func:`write_tensile_run` writes what :func:`pdnet.analysis.tensile_test` returns into the
layout of :mod:`pdnet.io.hdf5` (static data, series, damage snapshots as fields) with its XDMF
sidecar, plus a ``/tensile`` group (strain, stress [Pa], the pre-crack, the case's record).
:func:`read_tensile_run` reads it back as a dict of arrays.
"""
from __future__ import annotations

import json
import os

import h5py
import numpy as np

from ..io.hdf5 import SCHEMA, SCHEMA_VERSION, write_xdmf

__all__ = ["write_tensile_run", "read_tensile_run"]

_SERIES_UNITS = {"step": "1", "time": "s", "reaction": "N", "kinetic_energy": "J",
                 "strain_energy": "J", "broken_bonds": "1", "max_damage": "1"}


def write_tensile_run(path, body, material, res, record: dict, *, seed=None) -> str:
    """Write one tensile run (``res``: a :class:`pdnet.analysis.TensileRun` of ``body``) to ``path``."""
    import numba
    from .. import __version__
    from ..solver import _git_commit
    path = os.fspath(path)
    with h5py.File(path, "w") as f:
        f.attrs["schema"] = SCHEMA
        f.attrs["schema_version"] = SCHEMA_VERSION
        f.attrs["status"] = "complete"
        f.attrs["message"] = f"tensile test, stopped at {res.stopped}"
        f.attrs["wall_time"] = float(res.wall_time + res.setup_time)
        prov = {"version": __version__, "git_commit": _git_commit(), "threads": int(numba.get_num_threads()),
                "seed": -1 if seed is None else int(seed), "compat": "native", "contact": 0,
                "volume_correction": int(body.lattice_constant is not None), "dt": float(res.dt),
                "dt_bound": float(res.dt_bound)}
        for k, v in prov.items():
            f.attrs[f"provenance.{k}"] = v
        st = f.create_group("static")
        st.create_dataset("positions", data=body.positions).attrs["units"] = "m"
        st.create_dataset("volumes", data=body.volumes).attrs["units"] = "m^3"
        g = st.create_group("groups")
        for name, idx in body.groups.items():
            g.create_dataset(name, data=idx)
        m = st.create_group("material")
        for k, v in material.to_dict().items():
            m.attrs[k] = v
        m.attrs["units"] = "c: N/m^6, horizon: m, s00: 1, alpha: 1, density: kg/m^3"
        b = st.create_group("bonds")
        b.attrs["directed"] = int(res.n_directed)
        b.attrs["physical"] = int(res.n_bonds)
        st.attrs["driven_groups"] = np.array(["bottom", "top"], dtype="S")
        se = f.create_group("series")
        for name, unit in _SERIES_UNITS.items():
            se.create_dataset(name, data=np.asarray(res.series[name])).attrs["units"] = unit
        fl = f.create_group("fields")
        steps = np.rint(np.asarray(res.snapshot_times) / res.dt).astype(np.int64)
        fl.create_dataset("step", data=steps).attrs["units"] = "1"
        fl.create_dataset("time", data=np.asarray(res.snapshot_times)).attrs["units"] = "s"
        fl.create_dataset("damage", data=np.asarray(res.snapshots, dtype=np.float64),
                          compression="gzip").attrs["units"] = "1"
        t = f.create_group("tensile")
        for name, arr, unit in (("time", res.curve.time, "s"), ("strain", res.curve.strain, "1"),
                                ("stress", res.curve.stress, "Pa"), ("broken", res.curve.broken_bonds, "1")):
            t.create_dataset(name, data=np.asarray(arr)).attrs["units"] = unit
        crack = np.array(body.cracks[0].p0 + body.cracks[0].p1) if body.cracks else np.zeros(0)
        t.create_dataset("crack", data=crack).attrs["units"] = "m (x0, y0, x1, y1)"
        t.attrs["record"] = json.dumps(record, default=float)
    write_xdmf(path, body.n, len(res.snapshot_times), ("damage",), np.asarray(res.snapshot_times))
    return path


def read_tensile_run(path) -> dict:
    """time, strain, stress, broken, snapshot_times, snapshots, positions, crack, record of a run file."""
    with h5py.File(os.fspath(path), "r") as f:
        if f.attrs.get("schema") != SCHEMA or "tensile" not in f:
            raise ValueError(f"{path}: not a pdnet tensile run file")
        t = f["tensile"]
        return {"time": t["time"][:], "strain": t["strain"][:], "stress": t["stress"][:], "broken": t["broken"][:],
                "crack": t["crack"][:], "record": json.loads(t.attrs["record"]),
                "snapshot_times": f["fields/time"][:], "snapshots": f["fields/damage"][:],
                "positions": f["static/positions"][:]}
