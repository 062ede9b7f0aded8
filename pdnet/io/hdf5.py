"""HDF5 run files: static data once, append-only time series and field snapshots.

Layout (schema ``pdnet-run`` version 1; every dataset has a ``units`` attribute)::

    /                     attrs: schema, schema_version, status ("running", "complete", "failed"),
                                 message, wall_time, provenance (version, git_commit, threads, seed, ...)
    /static/positions     (N, 3) m       reference positions
    /static/volumes       (N,)   m^3
    /static/groups/<g>    (k,)   point indices
    /static/material      attrs: c [N/m^6], horizon [m], s00, alpha, density [kg/m^3]
    /static/bonds         attrs: directed, physical
    /series/<name>        (n_out, ...)   step, time, reaction (n_out, n_groups, 3), energies, ...
    /fields/step, time    (n_snap,)
    /fields/<name>        (n_snap, N, 3) or (n_snap, N)   displacement, velocity, damage, force

Written in SWMR mode and flushed after every append, so a run that is
interrupted leaves a readable file with every output written so far. An XDMF
sidecar (``RUN.xdmf``) lets ParaView open the snapshots.
"""
from __future__ import annotations

import os

import h5py
import numpy as np


SCHEMA = "pdnet-run"
SCHEMA_VERSION = 1

_SERIES_UNITS = {"step": "1", "time": "s", "reaction": "N", "kinetic_energy": "J",
                 "strain_energy": "J", "broken_bonds": "1", "max_damage": "1"}
_FIELD_UNITS = {"displacement": "m", "velocity": "m/s", "damage": "1", "force": "N/m^3"}


class RunWriter:
    """Append-only writer of one run file (see the module docstring for the layout)."""

    def __init__(self, path, sim, fields=(), checkpoints=False, run_options=None, scene_text=None):
        self.path = os.fspath(path)
        self.fields = tuple(fields)
        n = sim.body.n
        self.n = n
        f = h5py.File(self.path, "w", libver="latest")
        self.f = f
        for k, v in (run_options or {}).items():
            f.attrs[f"run.{k}"] = v
        if scene_text is not None:
            f.attrs["scene_toml"] = scene_text
            f.attrs["scene_base"] = os.path.abspath(getattr(sim, "scene_base", "."))
        f.attrs["schema"] = SCHEMA
        f.attrs["schema_version"] = SCHEMA_VERSION
        f.attrs["status"] = "running"
        f.attrs["message"] = ""
        for k, v in sim.provenance().items():
            f.attrs[f"provenance.{k}"] = v
        st = f.create_group("static")
        d = st.create_dataset("positions", data=sim.body.positions)
        d.attrs["units"] = "m"
        d = st.create_dataset("volumes", data=sim.body.volumes)
        d.attrs["units"] = "m^3"
        g = st.create_group("groups")
        for name, idx in sim.body.groups.items():
            g.create_dataset(name, data=idx)
        m = st.create_group("material")
        for k, v in sim.material.to_dict().items():
            m.attrs[k] = v
        m.attrs["units"] = "c: N/m^6, horizon: m, s00: 1, alpha: 1, density: kg/m^3"
        b = st.create_group("bonds")
        b.attrs["directed"] = sim.bonds.n_directed
        b.attrs["physical"] = sim.bonds.n_directed // 2
        st.attrs["driven_groups"] = np.array(sim.driven, dtype="S")
        se = f.create_group("series")
        ng = len(sim.driven)
        shapes = {"reaction": (ng, 3)}
        dtypes = {"step": np.int64, "broken_bonds": np.int64}
        for name, unit in _SERIES_UNITS.items():
            shape = shapes.get(name, ())
            # a body without driven groups has a (n_out, 0, 3) reaction: HDF5 chunks need
            # positive sizes, so that dimension is chunked by 1 and left unlimited
            chunks = (256,) + tuple(max(1, d) for d in shape)
            maxshape = (None,) + tuple(d if d > 0 else None for d in shape)
            ds = se.create_dataset(name, shape=(0,) + shape, maxshape=maxshape,
                                   dtype=dtypes.get(name, np.float64), chunks=chunks)
            ds.attrs["units"] = unit
        fl = f.create_group("fields")
        for name in ("step", "time"):
            ds = fl.create_dataset(name, shape=(0,), maxshape=(None,),
                                   dtype=np.int64 if name == "step" else np.float64, chunks=(64,))
            ds.attrs["units"] = "1" if name == "step" else "s"
        for name in self.fields:
            shape = (n,) if name == "damage" else (n, 3)
            ds = fl.create_dataset(name, shape=(0,) + shape, maxshape=(None,) + shape,
                                   dtype=np.float64, chunks=(1,) + shape)
            ds.attrs["units"] = _FIELD_UNITS[name]
        if checkpoints:
            # two slots written alternately: one always holds the last complete checkpoint
            cp = f.create_group("checkpoint")
            for slot in ("A", "B"):
                g = cp.create_group(slot)
                meta = g.create_dataset("meta", data=np.array([0, -1], dtype=np.int64))
                meta.attrs["meaning"] = "[complete (0/1), step]"
                for name, arr in sim.get_state().items():
                    if name != "step":
                        g.create_dataset(name, data=arr)
            cp.attrs["units"] = "kernel units (LAMMPS micro: pg, um, us)"
        f.swmr_mode = True
        f.flush()
        self._snapshots = 0

    @staticmethod
    def _append(ds, value):
        i = ds.shape[0]
        ds.resize(i + 1, axis=0)
        ds[i] = value

    def append_series(self, obs: dict):
        se = self.f["series"]
        for name in _SERIES_UNITS:
            self._append(se[name], obs[name])
        self.f.flush()

    def append_fields(self, sim, damage=None):
        fl = self.f["fields"]
        self._append(fl["step"], sim.step)
        self._append(fl["time"], sim.time)
        for name in self.fields:
            if name == "displacement":
                val = sim.displacements
            elif name == "velocity":
                val = sim.velocities
            elif name == "force":
                val = sim.forces
            else:
                val = sim.damage() if damage is None else damage
            self._append(fl[name], val)
        self.f.flush()
        self._snapshots += 1
        write_xdmf(self.path, self.n, self._snapshots, self.fields, fl["time"][:])

    def write_checkpoint(self, sim):
        """Write the full state into the older checkpoint slot; mark it complete last."""
        cp = self.f["checkpoint"]
        steps = {k: cp[k]["meta"][:] for k in ("A", "B")}
        slot = "A" if steps["A"][1] <= steps["B"][1] else "B"
        g = cp[slot]
        g["meta"][...] = np.array([0, -1], dtype=np.int64)
        self.f.flush()
        for name, arr in sim.get_state().items():
            if name != "step":
                g[name][...] = arr
        self.f.flush()
        g["meta"][...] = np.array([1, sim.step], dtype=np.int64)
        self.f.flush()

    @classmethod
    def reopen(cls, path, sim, fields=()):
        """Continue an existing run file (see :func:`resume`).

        A writer killed by a signal leaves the file flagged as open for writing,
        and HDF5 then refuses to open it for writing again. So its content is
        copied, through a SWMR reader, into a new file that atomically replaces
        the old one; nothing in it is lost.
        """
        path = os.fspath(path)
        tmp = path + ".resume"
        with h5py.File(path, "r", libver="latest", swmr=True) as src, \
                h5py.File(tmp, "w", libver="latest") as dst:
            for k, v in src.attrs.items():
                dst.attrs[k] = v
            for name in src:
                src.copy(src[name], dst, name=name)
        os.replace(tmp, path)
        self = cls.__new__(cls)
        self.path = path
        self.fields = tuple(fields)
        self.n = sim.body.n
        self.f = h5py.File(path, "r+", libver="latest")
        self._snapshots = int(self.f["fields"]["step"].shape[0])
        return self

    def truncate_after(self, step: int):
        """Drop the outputs after ``step`` (they were written after the last checkpoint)."""
        se = self.f["series"]
        keep = int(np.searchsorted(se["step"][:], step, side="right"))
        for name in se:
            se[name].resize(keep, axis=0)
        fl = self.f["fields"]
        keepf = int(np.searchsorted(fl["step"][:], step, side="right"))
        for name in fl:
            fl[name].resize(keepf, axis=0)
        self._snapshots = keepf
        self.f.attrs["status"] = "running"
        self.f.attrs["message"] = ""
        self.f.swmr_mode = True
        self.f.flush()

    def mark_failed(self, message: str):
        self.f.attrs["status"] = "failed"
        self.f.attrs["message"] = message
        self.f.flush()

    def close(self, wall_time: float = 0.0):
        if self.f.id.valid:
            if self.f.attrs["status"] == "running":
                self.f.attrs["status"] = "complete"
            self.f.attrs["wall_time"] = wall_time
            self.f.close()


def write_xdmf(h5path: str, n: int, nsnap: int, fields, times) -> str:
    """Write the XDMF sidecar of a run file: a temporal collection of point clouds."""
    base = os.path.basename(h5path)
    lines = ['<?xml version="1.0" ?>', '<Xdmf Version="3.0">', "<Domain>",
             '<Grid Name="run" GridType="Collection" CollectionType="Temporal">']
    for s in range(nsnap):
        lines.append(f'<Grid Name="snap{s}" GridType="Uniform">')
        lines.append(f'<Time Value="{times[s]:.9g}"/>')
        lines.append(f'<Topology TopologyType="Polyvertex" NumberOfElements="{n}"/>')
        lines.append('<Geometry GeometryType="XYZ">')
        lines.append(f'<DataItem Dimensions="{n} 3" Format="HDF" NumberType="Float" Precision="8">'
                     f"{base}:/static/positions</DataItem></Geometry>")
        for name in fields:
            shape = f"{n}" if name == "damage" else f"{n} 3"
            atype = "Scalar" if name == "damage" else "Vector"
            ncomp = "1" if name == "damage" else "3"
            lines.append(f'<Attribute Name="{name}" AttributeType="{atype}" Center="Node">')
            lines.append(f'<DataItem ItemType="HyperSlab" Dimensions="{shape}">')
            lines.append(f'<DataItem Dimensions="3 {"2" if name == "damage" else "3"}" Format="XML">'
                         + (f"{s} 0 1 1 1 {n}" if name == "damage" else f"{s} 0 0 1 1 1 1 {n} {ncomp}")
                         + "</DataItem>")
            full = f"{nsnap} {n}" if name == "damage" else f"{nsnap} {n} 3"
            lines.append(f'<DataItem Dimensions="{full}" Format="HDF" NumberType="Float" Precision="8">'
                         f"{base}:/fields/{name}</DataItem></DataItem></Attribute>")
        lines.append("</Grid>")
    lines += ["</Grid>", "</Domain>", "</Xdmf>"]
    path = os.path.splitext(h5path)[0] + ".xdmf"
    with open(path, "w") as fh:
        fh.write("\n".join(lines) + "\n")
    return path


def last_checkpoint(path) -> tuple[dict, dict]:
    """The last complete checkpoint of a run file: (state dict, run attributes)."""
    path = os.fspath(path)
    with h5py.File(path, "r", libver="latest", swmr=True) as f:
        if "checkpoint" not in f:
            raise ValueError(f"{path}: has no checkpoints (run with checkpoint_every / --checkpoint-every)")
        best = None
        for slot in ("A", "B"):
            complete, step = f["checkpoint"][slot]["meta"][:]
            if complete and (best is None or step > best[1]):
                best = (slot, int(step))
        if best is None:
            raise ValueError(f"{path}: no complete checkpoint yet")
        g = f["checkpoint"][best[0]]
        state = {k: g[k][:] for k in g if k != "meta"}
        state["step"] = best[1]
        attrs = {k: (v.decode() if isinstance(v, bytes) else v) for k, v in f.attrs.items()}
    return state, attrs


def resume(path, sim=None, progress=None):
    """Continue a run file from its last complete checkpoint, bit for bit.

    ``sim``: the same Simulation, freshly built (same body, material, boundary
    conditions, dt); None builds it from the scene TOML stored in the file
    (runs started by ``pdnet run``). The outputs written after the checkpoint
    are recomputed (identically); everything up to the checkpoint stays as it was.
    Returns (sim, RunResult of the resumed part).
    """
    state, attrs = last_checkpoint(path)
    if attrs.get("status") == "complete":
        raise ValueError(f"{path}: the run is already complete")
    if sim is None:
        if "scene_toml" not in attrs:
            raise ValueError(f"{path}: no scene stored in the file; pass the Simulation to resume()")
        import tomllib
        from ..scene import parse_scene
        scene = parse_scene(tomllib.loads(attrs["scene_toml"]), source=f"{path}:scene_toml",
                            base=attrs.get("scene_base", "."))
        sim = scene.simulation()
    if abs(sim.dt - float(attrs["provenance.dt"])) > 1e-15 * sim.dt:
        raise ValueError(f"{path}: the simulation's dt {sim.dt!r} differs from the run's {attrs['provenance.dt']!r}")
    sim.set_state(state)
    all_fields = tuple(v.decode() if isinstance(v, bytes) else str(v) for v in attrs["run.fields"])
    fields = all_fields if int(attrs["run.fields_every"]) else ()
    writer = RunWriter.reopen(path, sim, fields=fields)
    writer.truncate_after(sim.step)
    end = int(attrs["run.end_step"])
    cm = float(attrs["run.checkpoint_minutes"])
    res = sim.run(steps=end - sim.step, every=int(attrs["run.every"]), fields_every=int(attrs["run.fields_every"]),
                  fields=all_fields, checkpoint_every=int(attrs["run.checkpoint_every"]),
                  checkpoint_minutes=cm if cm > 0 else None, progress=progress, _writer=writer)
    return sim, res


def read_run(path) -> dict:
    """Read a run file into plain dicts: ``attrs``, ``static``, ``series``, ``fields`` (SI)."""
    path = os.fspath(path)
    try:
        f = h5py.File(path, "r", libver="latest", swmr=True)
    except OSError as e:
        raise ValueError(f"{path}: not a readable HDF5 run file ({e})") from None
    with f:
        if f.attrs.get("schema") != SCHEMA:
            raise ValueError(f"{path}: not a pdnet run file (schema attribute {f.attrs.get('schema')!r})")
        out = {"attrs": {k: (v.decode() if isinstance(v, bytes) else v) for k, v in f.attrs.items()}}
        st = f["static"]
        out["static"] = {"positions": st["positions"][:], "volumes": st["volumes"][:],
                         "groups": {k: v[:] for k, v in st["groups"].items()},
                         "material": dict(st["material"].attrs),
                         "bonds": dict(st["bonds"].attrs),
                         "driven_groups": [s.decode() for s in st.attrs["driven_groups"]]}
        out["series"] = {k: v[:] for k, v in f["series"].items()}
        out["fields"] = {k: v[:] for k, v in f["fields"].items()}
        out["units"] = {f"series/{k}": v.attrs["units"] for k, v in f["series"].items()}
        out["units"].update({f"fields/{k}": v.attrs["units"] for k, v in f["fields"].items()})
    return out
