"""The paper's tensile runs as pdnet run files (schema ``pdnet-run``, readable by ``pdnet info``).

:func:`write_tensile_run` writes what :func:`pdnet.protocols.tensile_test` returns into the
layout of :mod:`pdnet.io.hdf5` (static data, series, damage snapshots as fields) with its XDMF
sidecar, plus a ``/tensile`` group (strain, stress [Pa], the pre-crack, the case's record).
As in :mod:`pdnet.io.hdf5`: text as fixed-length strings, Fletcher-32 checksums, and the file
written beside (``RUN.h5.part``) and renamed over ``path`` when it is complete.
:func:`read_tensile_run` reads it back as a dict of arrays.
"""
from __future__ import annotations

import json
import os

import h5py
import numpy as np

from ..io.hdf5 import SCHEMA, SCHEMA_VERSION, _fixed, _text, open_run_file, write_xdmf

__all__ = ["write_tensile_run", "read_tensile_run"]

_SERIES_UNITS = {"step": "1", "time": "s", "reaction": "N", "kinetic_energy": "J",
                 "strain_energy": "J", "broken_bonds": "1", "max_damage": "1"}


def write_tensile_run(path, body, material, res, record: dict, *, seed=None) -> str:
    """Write one tensile run (``res``: a :class:`pdnet.analysis.TensileRun` of ``body``) to ``path``."""
    import numba
    from .. import __version__
    from ..solver import _git_commit
    path = os.fspath(path)
    part = path + ".part"           # renamed over ``path`` when complete: an older file survives a kill
    with h5py.File(part, "w") as f:
        f.attrs["schema"] = _fixed(SCHEMA)
        f.attrs["schema_version"] = SCHEMA_VERSION
        f.attrs["status"] = _fixed("complete")
        f.attrs["message"] = _fixed(f"tensile test, stopped at {res.stopped}")
        f.attrs["wall_time"] = float(res.wall_time + res.setup_time)
        prov = {"version": __version__, "git_commit": _git_commit(), "threads": int(numba.get_num_threads()),
                "seed": -1 if seed is None else int(seed), "compat": "native", "contact": 0,
                "volume_correction": int(body.lattice_constant is not None), "dt": float(res.dt),
                "dt_bound": float(res.dt_bound)}
        for k, v in prov.items():
            f.attrs[f"provenance.{k}"] = _fixed(v)
        st = f.create_group("static")
        st.create_dataset("positions", data=body.positions, fletcher32=True).attrs["units"] = _fixed("m")
        st.create_dataset("volumes", data=body.volumes, fletcher32=True).attrs["units"] = _fixed("m^3")
        g = st.create_group("groups")
        for name, idx in body.groups.items():
            g.create_dataset(name, data=idx)
        m = st.create_group("material")
        for k, v in material.to_dict().items():
            m.attrs[k] = _fixed(v)
        m.attrs["units"] = _fixed("c: N/m^6, horizon: m, s00: 1, alpha: 1, density: kg/m^3")
        b = st.create_group("bonds")
        b.attrs["directed"] = int(res.n_directed)
        b.attrs["physical"] = int(res.n_bonds)
        st.attrs["driven_groups"] = np.array(["bottom", "top"], dtype="S")
        se = f.create_group("series")
        for name, unit in _SERIES_UNITS.items():
            se.create_dataset(name, data=np.asarray(res.series[name]), fletcher32=True).attrs["units"] = _fixed(unit)
        fl = f.create_group("fields")
        steps = np.rint(np.asarray(res.snapshot_times) / res.dt).astype(np.int64)
        fl.create_dataset("step", data=steps, fletcher32=True).attrs["units"] = _fixed("1")
        fl.create_dataset("time", data=np.asarray(res.snapshot_times), fletcher32=True).attrs["units"] = _fixed("s")
        fl.create_dataset("damage", data=np.asarray(res.snapshots, dtype=np.float64),
                          compression="gzip", fletcher32=True).attrs["units"] = _fixed("1")
        t = f.create_group("tensile")
        for name, arr, unit in (("time", res.curve.time, "s"), ("strain", res.curve.strain, "1"),
                                ("stress", res.curve.stress, "Pa"), ("broken", res.curve.broken_bonds, "1")):
            t.create_dataset(name, data=np.asarray(arr), fletcher32=True).attrs["units"] = _fixed(unit)
        crack = np.array(body.cracks[0].p0 + body.cracks[0].p1) if body.cracks else np.zeros(0)
        t.create_dataset("crack", data=crack).attrs["units"] = _fixed("m (x0, y0, x1, y1)")
        t.attrs["record"] = _fixed(json.dumps(record, default=float))
    os.replace(part, path)
    write_xdmf(path, body.n, len(res.snapshot_times), ("damage",), np.asarray(res.snapshot_times))
    return path


def read_tensile_run(path) -> dict:
    """time, strain, stress, broken, snapshot_times, snapshots, positions, crack, record of a run file."""
    with open_run_file(path) as f:          # fails fast on a truncated or corrupted file
        if _text(f.attrs.get("schema")) != SCHEMA or "tensile" not in f:
            raise ValueError(f"{path}: not a pdnet tensile run file")
        t = f["tensile"]
        return {"time": t["time"][:], "strain": t["strain"][:], "stress": t["stress"][:], "broken": t["broken"][:],
                "crack": t["crack"][:], "record": json.loads(_text(t.attrs["record"])),
                "snapshot_times": f["fields/time"][:], "snapshots": f["fields/damage"][:],
                "positions": f["static/positions"][:]}
