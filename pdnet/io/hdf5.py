"""HDF5 run files: static data once, append-only time series and field snapshots.

Layout (schema ``pdnet-run`` version 1; every dataset has a ``units`` attribute)::

    /                     attrs: schema, schema_version, status ("running", "complete", "interrupted",
                                 "failed"),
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
sidecar (``RUN.xdmf`` beside ``RUN.h5``, see :func:`sidecar_path`) lets ParaView open
the snapshots. Every dataset carries a Fletcher-32 checksum (HDF5's filter): a corrupted
checkpoint is refused on resume instead of continued.

Files are never lost: an existing path is refused unless ``overwrite`` is given, and then
the new run is written beside it (``RUN.h5.part``) and renamed over it when the run ends;
a lock (``RUN.h5.lock``, held with ``flock`` while the run writes) refuses a second writer.
Opening a file checks its size against the end-of-file address of its superblock first, so
a truncated file fails at once instead of hanging.
"""
from __future__ import annotations

import fcntl
import io
import os
import struct

import h5py
import numpy as np

from ..errors import UserError


SCHEMA = "pdnet-run"
SCHEMA_VERSION = 1

# The file format written: HDF5 1.10's, the oldest that has SWMR, and never "latest". HDF5 2.0's
# latest format writes a filtered (Fletcher-32) dataset's layout in a version that the HDF5 1.14
# inside VTK, and so ParaView's XDMF reader, cannot decode ("Cannot find dataset //static/positions").
_LIBVER = ("v110", "v110")

_SERIES_UNITS = {"step": "1", "time": "s", "reaction": "N", "kinetic_energy": "J",
                 "strain_energy": "J", "broken_bonds": "1", "max_damage": "1"}
_FIELD_UNITS = {"displacement": "m", "velocity": "m/s", "damage": "1", "force": "N/m^3"}


def _fixed(value):
    """An attribute value with strings as fixed-length bytes, never HDF5 variable-length strings:
    those live in the global heap, which has no checksum, and HDF5 can loop forever on a corrupted
    one. Numbers pass unchanged."""
    if isinstance(value, str):
        return np.bytes_(value.encode("utf-8"))
    if isinstance(value, (list, tuple)) and value and all(isinstance(v, str) for v in value):
        return np.array([v.encode("utf-8") for v in value], dtype="S")
    return value


def _text(value):
    """Decode what :func:`_fixed` wrote (and the variable-length strings of older files)."""
    if isinstance(value, bytes):
        return value.decode("utf-8")
    if isinstance(value, np.ndarray) and value.dtype.kind in "SO":
        return [v.decode("utf-8") if isinstance(v, bytes) else str(v) for v in value]
    return value


def check_output_path(path: str, overwrite: bool = False, inputs=()) -> None:
    """Refuse an output path that would lose a file or cannot be written, before any work.

    ``inputs``: paths read by the same command; writing over one of them is refused always.
    """
    if not path:
        raise UserError("empty output path")
    for src in inputs:
        if src and os.path.exists(src) and os.path.exists(path) and os.path.samefile(src, path):
            raise UserError(f"{path}: is an input of this command; choose another output path")
    if os.path.isdir(path):
        raise UserError(f"{path}: is a folder; give a file name for the run file")
    d = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(d):
        raise UserError(f"{path}: the folder {d} does not exist")
    if not os.access(d, os.W_OK | os.X_OK):
        raise UserError(f"{path}: the folder {d} is not writable")
    if os.path.exists(path) and not overwrite:
        raise UserError(f"{path}: exists (give overwrite=True to replace it)", flags=OVERWRITE)
    side = sidecar_path(path)
    if os.path.exists(side) and os.path.exists(path) and os.path.samefile(side, path):
        raise UserError(f"{path}: its XDMF sidecar would be the file itself")


#: the keyword that replaces an existing file, and its flag on the command line
OVERWRITE = {"overwrite=True": "--overwrite"}


def _acquire_lock(path: str):
    """Hold ``path + ".lock"`` with flock (released when the process ends, even by SIGKILL)."""
    lock = path + ".lock"
    fd = os.open(lock, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        os.close(fd)
        raise UserError(f"{path}: another process is writing this run file (lock {lock} is held)") from None
    os.ftruncate(fd, 0)
    os.write(fd, f"{os.getpid()}\n".encode())
    return fd


def _release_lock(fd, path: str) -> None:
    if fd is None:
        return
    try:
        os.unlink(path + ".lock")
    except OSError:
        pass
    os.close(fd)


_M32 = 0xFFFFFFFF


def _rot32(x, k):
    return ((x << k) | (x >> (32 - k))) & _M32


def _lookup3(data: bytes, initval: int = 0) -> int:
    """Bob Jenkins' lookup3 ``hashlittle`` (what HDF5 uses for its metadata checksums)."""
    n = len(data)
    a = b = c = (0xDEADBEEF + n + initval) & _M32
    k = 0
    while n > 12:
        a = (a + int.from_bytes(data[k:k + 4], "little")) & _M32
        b = (b + int.from_bytes(data[k + 4:k + 8], "little")) & _M32
        c = (c + int.from_bytes(data[k + 8:k + 12], "little")) & _M32
        a = (a - c) & _M32; a ^= _rot32(c, 4); c = (c + b) & _M32
        b = (b - a) & _M32; b ^= _rot32(a, 6); a = (a + c) & _M32
        c = (c - b) & _M32; c ^= _rot32(b, 8); b = (b + a) & _M32
        a = (a - c) & _M32; a ^= _rot32(c, 16); c = (c + b) & _M32
        b = (b - a) & _M32; b ^= _rot32(a, 19); a = (a + c) & _M32
        c = (c - b) & _M32; c ^= _rot32(b, 4); b = (b + a) & _M32
        n -= 12
        k += 12
    if n == 0:
        return c
    tail = data[k:k + n] + bytes(12 - n)
    a = (a + int.from_bytes(tail[0:4], "little")) & _M32
    b = (b + int.from_bytes(tail[4:8], "little")) & _M32
    c = (c + int.from_bytes(tail[8:12], "little")) & _M32
    c ^= b; c = (c - _rot32(b, 14)) & _M32
    a ^= c; a = (a - _rot32(c, 11)) & _M32
    b ^= a; b = (b - _rot32(a, 25)) & _M32
    c ^= b; c = (c - _rot32(b, 16)) & _M32
    a ^= c; a = (a - _rot32(c, 4)) & _M32
    b ^= a; b = (b - _rot32(a, 14)) & _M32
    c ^= b; c = (c - _rot32(b, 24)) & _M32
    return c


class _ClearedFlags(io.RawIOBase):
    """A read-only view of an HDF5 file whose superblock's "open for writing" flags read as 0
    (with the superblock checksum recomputed), as ``h5clear -s`` would leave it, without
    changing the file. Lets a file whose writer is running or was killed be opened by a plain
    reader: a SWMR reader retries failed metadata checksums for a long time instead of failing."""

    def __init__(self, path: str, superblock: bytes):
        self._fh = open(path, "rb")
        sb = bytearray(superblock)
        sb[11] = 0
        sb[44:48] = _lookup3(bytes(sb[:44])).to_bytes(4, "little")
        self._sb = bytes(sb)

    def readable(self):
        return True

    def seekable(self):
        return True

    def seek(self, offset, whence=io.SEEK_SET):
        return self._fh.seek(offset, whence)

    def tell(self):
        return self._fh.tell()

    def readinto(self, buf):
        pos = self._fh.tell()
        n = self._fh.readinto(buf)
        if n and pos < len(self._sb):
            end = min(len(self._sb), pos + n)
            memoryview(buf)[0:end - pos] = self._sb[pos:end]
        return n

    def close(self):
        self._fh.close()
        super().close()


def _check_superblock(path: str) -> bytes:
    """Fail at once on a file that is not HDF5 or is shorter than its superblock says.

    Returns the first 48 bytes (the superblock of versions 2 and 3)."""
    try:
        size = os.path.getsize(path)
        with open(path, "rb") as fh:
            head = fh.read(48)
    except FileNotFoundError:
        raise UserError("no such file", path) from None
    except IsADirectoryError:
        raise UserError("is a folder, not a run file", path) from None
    if head[:8] != b"\x89HDF\r\n\x1a\n":
        raise UserError("not an HDF5 file (no HDF5 signature at its start)", path)
    if len(head) < 12:
        raise UserError(f"truncated HDF5 file ({size} bytes)", path)
    version = head[8]
    if version in (2, 3):
        so = head[9]
        if so not in (4, 8) or len(head) < 12 + 3 * so + so:
            raise UserError(f"corrupted HDF5 superblock (offset size {so})", path)
        eof = struct.unpack("<Q" if so == 8 else "<I", head[12 + 2 * so:12 + 3 * so])[0]
        if size < eof:
            raise UserError(f"truncated HDF5 file: {size} bytes, its superblock says {eof}", path)
        if so == 8 and int.from_bytes(head[44:48], "little") != _lookup3(head[:44]):
            raise UserError("corrupted HDF5 superblock (checksum mismatch)", path)
    return head


def open_run_file(path):
    """Open a run file for reading; fails fast on a truncated, corrupted or non-HDF5 file.

    Never a SWMR reader (it retries corrupted metadata for many minutes). A file whose writer
    is running or was killed (flagged as open for writing) is read through a view with the
    flags cleared (:class:`_ClearedFlags`); the file itself is not changed.
    """
    path = os.fspath(path)
    head = _check_superblock(path)
    try:
        if head[8] in (2, 3) and head[11] != 0 and head[9] == 8:
            return h5py.File(_ClearedFlags(path, head[:48]), "r")
        return h5py.File(path, "r", libver=_LIBVER)
    except OSError as e:
        raise UserError(f"not a readable HDF5 run file ({e})", path) from None


def _check_state(state: dict, path: str) -> None:
    """Refuse a checkpoint whose arrays cannot be a state (for files without checksums)."""
    for k in ("x", "v", "f"):
        if k in state and not np.all(np.isfinite(state[k])):
            raise UserError(f"checkpoint array {k!r} holds non-finite values; it cannot be resumed", path)
    if "alive" in state and state["alive"].size and state["alive"].max() > 1:
        raise UserError("checkpoint bond flags are not 0/1; the checkpoint is corrupted", path)
    if "indices" in state and "x" in state and state["indices"].size and (
            state["indices"].min() < 0 or state["indices"].max() >= state["x"].shape[0]):
        raise UserError("checkpoint bond indices are out of range; the checkpoint is corrupted", path)


def _copy_run_file(path: str, tmp: str, libver) -> None:
    with open_run_file(path) as src, h5py.File(tmp, "w", libver=libver) as dst:
        for k, v in src.attrs.items():
            dst.attrs[k] = v
        for name in src:
            src.copy(src[name], dst, name=name)


class RunWriter:
    """Append-only writer of one run file (see the module docstring for the layout)."""

    def __init__(self, path, sim, fields=(), checkpoints=False, run_options=None, scene_text=None,
                 overwrite=False):
        self.path = os.fspath(path)
        self.fields = tuple(fields)
        n = sim.body.n
        self.n = n
        check_output_path(self.path, overwrite=overwrite)
        self._lock = _acquire_lock(self.path)
        if os.path.exists(self.path) and not overwrite:      # created while we waited for the lock
            _release_lock(self._lock, self.path)
            raise UserError(f"{self.path}: exists (give overwrite=True to replace it)", flags=OVERWRITE)
        # an existing file is replaced only when the new run ends (written beside, renamed)
        self._write_path = self.path + ".part" if os.path.exists(self.path) else self.path
        try:
            f = h5py.File(self._write_path, "w", libver=_LIBVER)
        except BaseException:
            _release_lock(self._lock, self.path)
            raise
        self.f = f
        for k, v in (run_options or {}).items():
            f.attrs[f"run.{k}"] = _fixed(v)
        if scene_text is not None:
            f.attrs["scene_toml"] = _fixed(scene_text)
            f.attrs["scene_base"] = _fixed(os.path.abspath(getattr(sim, "scene_base", ".")))
        f.attrs["schema"] = _fixed(SCHEMA)
        f.attrs["schema_version"] = _fixed(SCHEMA_VERSION)
        f.attrs["status"] = _fixed("running")
        f.attrs["message"] = _fixed("")
        for k, v in sim.provenance().items():
            f.attrs[f"provenance.{k}"] = _fixed(v)
        st = f.create_group("static")
        d = st.create_dataset("positions", data=sim.body.positions, fletcher32=True)
        d.attrs["units"] = _fixed("m")
        d = st.create_dataset("volumes", data=sim.body.volumes, fletcher32=True)
        d.attrs["units"] = _fixed("m^3")
        g = st.create_group("groups")
        for name, idx in sim.body.groups.items():
            g.create_dataset(name, data=idx)
        m = st.create_group("material")
        for k, v in sim.material.to_dict().items():
            m.attrs[k] = _fixed(v)
        m.attrs["units"] = _fixed("c: N/m^6, horizon: m, s00: 1, alpha: 1, density: kg/m^3")
        b = st.create_group("bonds")
        b.attrs["directed"] = _fixed(sim.bonds.n_directed)
        b.attrs["physical"] = _fixed(sim.bonds.n_directed // 2)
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
                                   dtype=dtypes.get(name, np.float64), chunks=chunks, fletcher32=True)
            ds.attrs["units"] = _fixed(unit)
        fl = f.create_group("fields")
        for name in ("step", "time"):
            ds = fl.create_dataset(name, shape=(0,), maxshape=(None,),
                                   dtype=np.int64 if name == "step" else np.float64, chunks=(64,), fletcher32=True)
            ds.attrs["units"] = _fixed("1" if name == "step" else "s")
        for name in self.fields:
            shape = (n,) if name == "damage" else (n, 3)
            ds = fl.create_dataset(name, shape=(0,) + shape, maxshape=(None,) + shape,
                                   dtype=np.float64, chunks=(1,) + shape, fletcher32=True)
            ds.attrs["units"] = _fixed(_FIELD_UNITS[name])
        if checkpoints:
            # two slots written alternately: one always holds the last complete checkpoint
            cp = f.create_group("checkpoint")
            for slot in ("A", "B"):
                g = cp.create_group(slot)
                meta = g.create_dataset("meta", data=np.array([0, -1], dtype=np.int64), fletcher32=True)
                meta.attrs["meaning"] = _fixed("[complete (0/1), step]")
                for name, arr in sim.get_state().items():
                    if name != "step":
                        g.create_dataset(name, data=arr, fletcher32=True)
            cp.attrs["units"] = _fixed("kernel units (LAMMPS micro: pg, um, us)")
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
        if self._write_path == self.path:
            # a replacement (RUN.h5.part) gets its sidecar when it is renamed over RUN.h5: until
            # then the sidecar keeps describing the old run file, which is still there
            self._write_sidecar()

    def _write_sidecar(self):
        write_xdmf(self.path, self.n, self._snapshots, self.fields, self.f["fields"]["time"][:])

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
        """Continue an existing run file (see :func:`pdnet.protocols.resume`).

        A writer killed by a signal leaves the file flagged as open for writing,
        and HDF5 then refuses to open it for writing again. So its content is
        copied, through a SWMR reader, into a new file that atomically replaces
        the old one; nothing in it is lost.
        """
        path = os.fspath(path)
        lock = _acquire_lock(path)
        try:
            tmp = path + ".resume"
            libver = _LIBVER
            try:
                _copy_run_file(path, tmp, libver)
            except RuntimeError as e:
                if "out of bounds" not in str(e):
                    raise
                # written in HDF5's newest format (by pdnet builds before _LIBVER): kept in it
                libver = (_LIBVER[0], "latest")
                _copy_run_file(path, tmp, libver)
            os.replace(tmp, path)
            f = h5py.File(path, "r+", libver=libver)
        except BaseException:
            _release_lock(lock, path)
            raise
        self = cls.__new__(cls)
        self.path = path
        self._write_path = path
        self._lock = lock
        self.fields = tuple(fields)
        self.n = sim.body.n
        self.f = f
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
        self.f.attrs["status"] = _fixed("running")
        self.f.attrs["message"] = _fixed("")
        self.f.swmr_mode = True
        self.f.flush()

    def record_dt_change(self, run_opts: dict, dt_changes: list, dt: float):
        """Record a continuation at a finer time step: the new step intervals ``run_opts``
        (``run.<name>`` attributes), every change so far (``dt_changes``) and the new ``dt`` [s]."""
        for name, v in run_opts.items():
            self.f.attrs[f"run.{name}"] = v
        self.f.attrs["dt_changes"] = _fixed(list(dt_changes))
        self.f.attrs["provenance.dt"] = dt
        self.f.flush()

    def mark_failed(self, message: str):
        self.f.attrs["status"] = _fixed("failed")
        self.f.attrs["message"] = _fixed(message)
        self.f.flush()

    def mark_interrupted(self, message: str):
        self.f.attrs["status"] = _fixed("interrupted")
        self.f.attrs["message"] = _fixed(message)
        self.f.flush()

    def close(self, wall_time: float = 0.0, complete: bool = True):
        """Close the file; a run still ``running`` becomes ``complete`` only when ``complete``
        (the requested end was reached), else ``interrupted``. Renames a replacement over the
        old file and releases the lock."""
        if self.f.id.valid:
            if _text(self.f.attrs["status"]) == "running":
                self.f.attrs["status"] = _fixed("complete" if complete else "interrupted")
                if not complete and not self.f.attrs.get("message"):
                    self.f.attrs["message"] = _fixed("stopped before the requested end")
            self.f.attrs["wall_time"] = _fixed(wall_time)
            replaced = self._write_path != self.path
            if replaced:
                times = self.f["fields"]["time"][:]
            self.f.close()
            if replaced:
                os.replace(self._write_path, self.path)
                self._write_path = self.path
                if self._snapshots:
                    write_xdmf(self.path, self.n, self._snapshots, self.fields, times)
            _release_lock(self._lock, self.path)


def sidecar_path(h5path: str) -> str:
    """The XDMF sidecar of a run file: ``RUN.h5`` -> ``RUN.xdmf``; any other name gets ``.xdmf``
    appended (``run.xdmf`` -> ``run.xdmf.xdmf``), so the sidecar is never the run file itself."""
    root, ext = os.path.splitext(h5path)
    return root + ".xdmf" if ext.lower() in (".h5", ".hdf5", ".hdf") else h5path + ".xdmf"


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
    path = sidecar_path(h5path)
    with open(path, "w") as fh:
        fh.write("\n".join(lines) + "\n")
    return path


def last_checkpoint(path) -> tuple[dict, dict]:
    """The last complete checkpoint of a run file: (state dict, run attributes)."""
    path = os.fspath(path)
    with open_run_file(path) as f:
        if "checkpoint" not in f:
            raise UserError("has no checkpoints (run with checkpoint_every / --checkpoint-every)", path)
        best = None
        for slot in ("A", "B"):
            complete, step = f["checkpoint"][slot]["meta"][:]
            if complete and (best is None or step > best[1]):
                best = (slot, int(step))
        if best is None:
            raise UserError("no complete checkpoint yet", path)
        g = f["checkpoint"][best[0]]
        try:
            state = {k: g[k][:] for k in g if k != "meta"}
        except OSError as e:
            raise UserError(f"checkpoint {best[0]} (step {best[1]}) is corrupted ({e}); it cannot be resumed",
                            path) from None
        _check_state(state, path)
        state["step"] = best[1]
        attrs = {k: _text(v) for k, v in f.attrs.items()}
    return state, attrs


def read_run(path) -> dict:
    """Read a run file into plain dicts: ``attrs``, ``static``, ``series``, ``fields`` (SI)."""
    path = os.fspath(path)
    with open_run_file(path) as f:
        try:
            return _read_open_run(f, path)
        except KeyError as e:
            what = str(e.args[0]) if e.args else str(e)
            if "Unable to" in what and "doesn't exist" not in what:   # h5py: unreadable metadata
                raise UserError(f"corrupted run file ({what})", path) from None
            raise UserError(f"not a complete pdnet run file (missing {what})", path) from None
        except OSError as e:
            raise UserError(f"corrupted run file ({e})", path) from None


def _read_open_run(f, path: str) -> dict:
    if _text(f.attrs.get("schema")) != SCHEMA:
        raise UserError(f"not a pdnet run file (schema attribute {_text(f.attrs.get('schema'))!r})", path)
    out = {"attrs": {k: _text(v) for k, v in f.attrs.items()}}
    st = f["static"]
    out["static"] = {"positions": st["positions"][:], "volumes": st["volumes"][:],
                     "groups": {k: v[:] for k, v in st["groups"].items()},
                     "material": {k: _text(v) for k, v in st["material"].attrs.items()},
                     "bonds": dict(st["bonds"].attrs),
                     "driven_groups": [s.decode() for s in st.attrs["driven_groups"]]}
    out["series"] = {k: v[:] for k, v in f["series"].items()}
    out["fields"] = {k: v[:] for k, v in f["fields"].items()}
    out["units"] = {f"series/{k}": _text(v.attrs["units"]) for k, v in f["series"].items()}
    out["units"].update({f"fields/{k}": _text(v.attrs["units"]) for k, v in f["fields"].items()})
    return out
