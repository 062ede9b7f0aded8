"""Streaming reader for LAMMPS text dumps (``dump atom``, ``dump custom``; plain or gzip).

Frames are read one at a time (:func:`iter_dump`), so memory is bounded by one frame however
large the file. Every per-atom column is kept, keyed by its LAMMPS name (``id``, ``type``,
``xu``, ``vx``, ``c_pe``, ``element``...); integer columns (ids, types, image flags) are
int64, string columns (``element``) are arrays of str, everything else float64.

Supported headers: ``ITEM: UNITS`` (``dump_modify units yes``), ``ITEM: TIME``
(``dump_modify time yes``), ``ITEM: TIMESTEP``, ``ITEM: NUMBER OF ATOMS``, ``ITEM: BOX BOUNDS``
for orthogonal boxes and for triclinic ones (``xy xz yz``: the first two numbers of each line
are then the *bounding* box, converted here to ``xlo``/``xhi`` as LAMMPS documents), and
``ITEM: ATOMS <columns>``.

Why not only ASE
----------------
``ase.io.read(..., format="lammps-dump-text")`` reads these files too and is used by our tests
as an independent cross-check of positions, but it (1) maps LAMMPS types to chemical elements
(type 1 -> H, type 2 -> He, ...), (2) prefers wrapped over unwrapped coordinates when both
are present, (3) keeps only the columns it knows (other columns go into ``arrays`` or are
dropped depending on version), and (4) parses line by line in Python, which is several times
slower on large dumps (see ``benchmarks/md_reader_speed.py``).
"""

from __future__ import annotations

import gzip
import zlib
import io
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterator

import numpy as np

from ..errors import MDParamsError

__all__ = ["Box", "Frame", "iter_dump", "read_dump", "dump_summary", "INTEGER_COLUMNS"]

#: Columns LAMMPS writes as integers.
INTEGER_COLUMNS = frozenset({"id", "type", "mol", "ix", "iy", "iz", "proc", "procp1"})

#: Columns that may hold text (``dump_modify element``, type labels); every other column must be
#: numbers, and a word that is not is refused with its line.
TEXT_COLUMNS = frozenset({"element", "type"})

_COORDINATE_SETS = {
    # name: (columns, scaled, unwrapped)
    "unwrapped": (("xu", "yu", "zu"), False, True),
    "scaled_unwrapped": (("xsu", "ysu", "zsu"), True, True),
    "wrapped": (("x", "y", "z"), False, False),
    "scaled": (("xs", "ys", "zs"), True, False),
}


@dataclass(frozen=True)
class Box:
    """A LAMMPS simulation box.

    Attributes
    ----------
    lo, hi : numpy.ndarray
        ``[xlo, ylo, zlo]`` and ``[xhi, yhi, zhi]`` of the (untilted) parallelepiped, shape [3].
    tilt : numpy.ndarray
        ``[xy, xz, yz]``; zeros for an orthogonal box.
    triclinic : bool
    boundary : tuple of str
        Boundary flags per dimension as written (``pp``, ``ff``, ``sm``...).
    """

    lo: np.ndarray
    hi: np.ndarray
    tilt: np.ndarray
    triclinic: bool
    boundary: tuple[str, str, str]

    @property
    def lengths(self) -> np.ndarray:
        """``[lx, ly, lz]``, shape [3]."""
        return self.hi - self.lo

    @property
    def matrix(self) -> np.ndarray:
        """Cell matrix H with the edge vectors a, b, c as columns, shape [3, 3]:
        ``a = (lx, 0, 0)``, ``b = (xy, ly, 0)``, ``c = (xz, yz, lz)``."""
        lx, ly, lz = self.lengths
        xy, xz, yz = self.tilt
        return np.array([[lx, xy, xz], [0.0, ly, yz], [0.0, 0.0, lz]])

    @property
    def volume(self) -> float:
        """Box volume, ``lx * ly * lz``."""
        return float(np.prod(self.lengths))

    def periodic(self, dim: int) -> bool:
        """Whether dimension ``dim`` (0, 1, 2) is periodic."""
        return self.boundary[dim] == "pp"


@dataclass
class Frame:
    """One dump snapshot.

    Attributes
    ----------
    timestep : int
    natoms : int
    box : Box
    columns : dict of str to numpy.ndarray
        Every per-atom column, shape [natoms], keyed by its LAMMPS name, in file order.
    time : float or None
        Elapsed time from ``ITEM: TIME`` (``dump_modify time yes``).
    units : str or None
        Unit style from ``ITEM: UNITS`` (first frame only in LAMMPS; carried forward here).
    path : str
    line : int
        1-based line of the frame's ``ITEM: TIMESTEP`` (``ITEM: UNITS``/``TIME`` if first).
    atoms_line : int
        1-based line of its ``ITEM: ATOMS`` header.
    """

    timestep: int
    natoms: int
    box: Box
    columns: dict[str, np.ndarray]
    time: float | None = None
    units: str | None = None
    path: str = ""
    line: int = 0
    atoms_line: int = 0

    def __getitem__(self, name: str) -> np.ndarray:
        return self.columns[name]

    def __contains__(self, name: str) -> bool:
        return name in self.columns

    @property
    def names(self) -> list[str]:
        """Per-atom column names in file order."""
        return list(self.columns)

    def coordinate_kind(self, prefer: str = "unwrapped") -> str:
        """Which coordinates :meth:`positions` would use.

        Parameters
        ----------
        prefer : {"unwrapped", "wrapped"}
            ``unwrapped``: ``xu``, then ``xsu``, then ``x`` (+ image flags), then ``xs``
            (+ image flags). ``wrapped``: ``x``, then ``xs``, then the unwrapped ones.

        Returns
        -------
        str
            One of ``unwrapped``, ``scaled_unwrapped``, ``wrapped``, ``scaled``, with
            ``+image`` appended when image flags are applied.
        """
        have = [k for k, (cols, _, _) in _COORDINATE_SETS.items() if all(c in self.columns for c in cols)]
        if not have:
            raise MDParamsError(
                "dump frame has no coordinate columns (x y z, xs ys zs, xu yu zu or xsu ysu zsu); "
                f"columns are: {' '.join(self.columns)}",
                self.path,
                self.atoms_line,
            )
        images = all(c in self.columns for c in ("ix", "iy", "iz"))
        if prefer == "unwrapped":
            order = ["unwrapped", "scaled_unwrapped", "wrapped", "scaled"]
        elif prefer == "wrapped":
            order = ["wrapped", "scaled", "unwrapped", "scaled_unwrapped"]
        else:
            raise MDParamsError(f"prefer must be 'unwrapped' or 'wrapped', not {prefer!r}")
        kind = next(k for k in order if k in have)
        if prefer == "unwrapped" and kind in ("wrapped", "scaled") and images:
            kind += "+image"
        return kind

    def positions(self, prefer: str = "unwrapped") -> np.ndarray:
        """Cartesian positions, shape [natoms, 3], in the dump's length unit.

        Scaled coordinates are fractional coordinates of the (possibly tilted) cell:
        ``r = lo + H @ s``. With ``prefer="unwrapped"`` and only wrapped coordinates plus image
        flags, the flags are applied: ``r + H @ (ix, iy, iz)``.
        """
        kind = self.coordinate_kind(prefer)
        base = kind.split("+")[0]
        cols, scaled, _ = _COORDINATE_SETS[base]
        r = np.column_stack([np.asarray(self.columns[c], dtype=float) for c in cols])
        h = self.box.matrix
        if scaled:
            r = self.box.lo + r @ h.T
        if kind.endswith("+image"):
            img = np.column_stack([self.columns[c] for c in ("ix", "iy", "iz")]).astype(float)
            r = r + img @ h.T
        bad = np.flatnonzero(~np.isfinite(r).all(axis=1))
        if bad.size:
            raise MDParamsError(f"atom coordinates at step {self.timestep} are not finite ({bad.size} atom(s))",
                                self.path, self.atoms_line + 1 + int(bad[0]))
        return r

    def sorted_by_id(self) -> "Frame":
        """A copy with every column reordered by atom id (LAMMPS writes unsorted dumps unless
        ``dump_modify sort id``)."""
        if "id" not in self.columns:
            raise MDParamsError("dump frame has no 'id' column to sort by", self.path, self.atoms_line)
        order = np.argsort(self.columns["id"], kind="stable")
        cols = {k: v[order] for k, v in self.columns.items()}
        return Frame(self.timestep, self.natoms, self.box, cols, self.time, self.units, self.path, self.line, self.atoms_line)


def _open(path: str):
    with open(path, "rb") as fh:
        magic = fh.read(2)
    if magic == b"\x1f\x8b":
        # a small buffer: a cut-off gzip stream loses at most this much before its EOFError
        return io.BufferedReader(gzip.open(path, "rb"), buffer_size=1 << 16)
    return open(path, "rb", buffering=1 << 20)


def _parse_atoms(blob: bytes, names: list[str], natoms: int, path: str, first_line: int) -> dict[str, np.ndarray]:
    """Parse ``natoms`` atom lines (already joined) into named columns."""
    ncol = len(names)
    values = None
    with warnings.catch_warnings():
        warnings.simplefilter("error", DeprecationWarning)
        try:
            values = np.fromstring(blob, dtype=float, sep=" ")  # C parser, whitespace incl. newlines
        except (ValueError, DeprecationWarning):
            values = None  # a non-numeric column (element) or a malformed line: slow path
    if values is not None and values.size == natoms * ncol:
        table = values.reshape(natoms, ncol)
        out = {}
        for i, n in enumerate(names):
            col = table[:, i]
            out[n] = col.astype(np.int64) if n in INTEGER_COLUMNS else col.copy()
        return out
    # slow path: per line, so errors can name the line
    lines = blob.decode("utf-8", "replace").split("\n")
    if lines and lines[-1] == "":
        lines.pop()
    rows = []
    for k, ln in enumerate(lines):
        words = ln.split()
        if len(words) != ncol:
            raise MDParamsError(
                f"atom line has {len(words)} values but ITEM: ATOMS lists {ncol} columns", path, first_line + k
            )
        rows.append(words)
    table = np.array(rows, dtype=object).reshape(natoms, ncol)
    out = {}
    for i, n in enumerate(names):
        col = table[:, i]
        try:
            arr = col.astype(float)
        except ValueError:
            if n not in TEXT_COLUMNS:
                k = next(k for k, w in enumerate(col) if not _is_float(w))
                raise MDParamsError(f"column {n!r} holds {col[k][:40]!r}, not a number", path,
                                    first_line + k) from None
            out[n] = col.astype(str)
            continue
        out[n] = arr.astype(np.int64) if n in INTEGER_COLUMNS else arr
    return out


def _is_float(word: str) -> bool:
    try:
        float(word)
    except ValueError:
        return False
    return True


def _header_int(value: bytes, what: str, path: str, line: int, minimum: int = 0) -> int:
    """An integer header value (``TIMESTEP``, ``NUMBER OF ATOMS``), refused with its line when it is
    not an integer >= ``minimum``."""
    try:
        n = int(value)
    except ValueError:
        raise MDParamsError(f"ITEM: {what} is {value.decode('ascii', 'replace').strip()[:40]!r}, "
                            "not an integer", path, line) from None
    if n < minimum:
        raise MDParamsError(f"ITEM: {what} is {n}, expected an integer >= {minimum}", path, line)
    return n


def _parse_box(header: str, lines: list[bytes], path: str, lineno: int) -> Box:
    flags = header.split()[3:]  # after 'ITEM: BOX BOUNDS'
    triclinic = flags[:3] == ["xy", "xz", "yz"]
    boundary = tuple(flags[3:6] if triclinic else flags[:3])
    if len(boundary) != 3:
        boundary = ("pp", "pp", "pp")  # very old LAMMPS wrote no flags
    try:
        rows = [[float(w) for w in ln.split()] for ln in lines]
    except ValueError:
        raise MDParamsError("BOX BOUNDS lines are not numbers", path, lineno + 1) from None
    need = 3 if triclinic else 2
    if len(rows) != 3 or any(len(r) != need for r in rows):
        raise MDParamsError(f"BOX BOUNDS needs 3 lines of {need} numbers", path, lineno + 1)
    if triclinic:
        (xlb, xhb, xy), (ylb, yhb, xz), (zlb, zhb, yz) = rows
        # https://docs.lammps.org/Howto_triclinic.html: the dump gives the bounding box
        xlo = xlb - min(0.0, xy, xz, xy + xz)
        xhi = xhb - max(0.0, xy, xz, xy + xz)
        ylo = ylb - min(0.0, yz)
        yhi = yhb - max(0.0, yz)
        lo, hi, tilt = np.array([xlo, ylo, zlb]), np.array([xhi, yhi, zhb]), np.array([xy, xz, yz])
    else:
        lo = np.array([r[0] for r in rows])
        hi = np.array([r[1] for r in rows])
        tilt = np.zeros(3)
    return Box(lo, hi, tilt, triclinic, boundary)  # type: ignore[arg-type]


def iter_dump(path: str | Path, *, on_truncated: str = "error", parse_atoms: bool = True) -> Iterator[Frame]:
    """Stream the frames of a LAMMPS text dump, one at a time.

    Parameters
    ----------
    path : str or Path
        Text dump (``dump atom`` or ``dump custom``), plain or gzip (detected by content).
    on_truncated : {"error", "warn"}
        What to do when the last frame ends before its ``NUMBER OF ATOMS`` lines (a killed or
        still-running job): raise :class:`MDParamsError`, or warn and stop before it.
    parse_atoms : bool
        False skips parsing the atom lines (``columns`` is then empty); for fast summaries.

    Yields
    ------
    Frame

    Raises
    ------
    MDParamsError
        Naming the file and line, for an unknown or misplaced ``ITEM:`` header, a frame that
        ends early, or an atom line with the wrong number of values.
    """
    path = str(path)
    if on_truncated not in ("error", "warn"):
        raise MDParamsError(f"on_truncated must be 'error' or 'warn', not {on_truncated!r}")
    try:
        fh = _open(path)
    except OSError as exc:
        raise MDParamsError(f"cannot read dump: {exc.strerror or exc}", path) from None
    try:
        yield from _frames(fh, path, on_truncated, parse_atoms)
    except MDParamsError:
        raise
    except (EOFError, gzip.BadGzipFile, zlib.error) as exc:
        _truncated(path, None, on_truncated, f"the gzip stream is cut off or corrupted ({exc or type(exc).__name__})")
    except (ValueError, UnicodeDecodeError) as exc:
        raise MDParamsError(f"not a readable LAMMPS dump ({exc})", path) from None
    except OSError as exc:
        raise MDParamsError(f"cannot read dump: {exc.strerror or exc}", path) from None
    finally:
        fh.close()


def _frames(fh, path: str, on_truncated: str, parse_atoms: bool) -> Iterator[Frame]:
    """The frames of an open dump (see :func:`iter_dump`)."""
    lineno = 0
    units = None

    def readline() -> bytes:
        nonlocal lineno
        ln = fh.readline()
        if ln:
            lineno += 1
        return ln

    line = readline()
    if not line:
        raise MDParamsError("empty file: not a LAMMPS dump", path, 1)
    if not line.startswith(b"ITEM:"):
        raise MDParamsError(f"not a LAMMPS text dump: first line is {line[:60]!r}, expected 'ITEM: ...'", path, 1)
    while line:
        frame_line = lineno
        time = None
        timestep = natoms = natoms_line = None
        box = None
        while True:
            text = line.decode("ascii", "replace").strip()
            if not text.startswith("ITEM:"):
                raise MDParamsError(f"expected an 'ITEM:' header, found {text[:60]!r}", path, lineno)
            item = text[5:].strip()
            if item == "UNITS":
                units = readline().decode().strip()
            elif item == "TIME":
                value = readline()
                try:
                    time = float(value)
                except ValueError:
                    raise MDParamsError(f"ITEM: TIME is {value.decode('ascii', 'replace').strip()[:40]!r}, "
                                        "not a number", path, lineno) from None
            elif item == "TIMESTEP":
                value = readline()
                if not value:
                    return _truncated(path, lineno, on_truncated, "after ITEM: TIMESTEP")
                timestep = _header_int(value, "TIMESTEP", path, lineno)
            elif item.startswith("NUMBER OF ATOMS"):
                value = readline()
                if not value:
                    return _truncated(path, lineno, on_truncated, "after ITEM: NUMBER OF ATOMS")
                natoms = _header_int(value, "NUMBER OF ATOMS", path, lineno)
                natoms_line = lineno
            elif item.startswith("BOX BOUNDS"):
                hline = lineno
                blines = [readline() for _ in range(3)]
                if not all(blines):
                    return _truncated(path, lineno, on_truncated, "inside BOX BOUNDS")
                box = _parse_box(text, blines, path, hline)
            elif item.startswith("ATOMS"):
                break
            else:
                raise MDParamsError(f"unknown dump header 'ITEM: {item[:40]}'", path, lineno)
            line = readline()
            if not line:
                return _truncated(path, lineno, on_truncated, "before ITEM: ATOMS")
        atoms_line = lineno
        names = text.split()[2:]
        if timestep is None or natoms is None or box is None:
            raise MDParamsError("frame lacks TIMESTEP, NUMBER OF ATOMS or BOX BOUNDS before ITEM: ATOMS", path, atoms_line)
        if not names:
            raise MDParamsError("ITEM: ATOMS without column names (pre-2011 dump format)", path, atoms_line)
        # at most the lines the file has: the header's count is not trusted (a count of 10^12
        # must not loop 10^12 times past the end of the file)
        lines = []
        for _ in range(natoms):
            ln = fh.readline()
            if not ln:
                break
            if ln.startswith(b"ITEM:"):
                raise MDParamsError(
                    f"frame at step {timestep}: its NUMBER OF ATOMS (line {natoms_line}) gives {natoms} atoms "
                    f"but the next ITEM: header follows after {len(lines)} atom lines", path,
                    atoms_line + len(lines) + 1)
            lines.append(ln)
        got = len(lines)
        lineno += got
        complete = got == natoms and (natoms == 0 or lines[-1].endswith(b"\n"))
        if not complete:
            return _truncated(
                path, atoms_line, on_truncated,
                f"frame at step {timestep} ends early: {got} of the {natoms} atom lines its "
                f"NUMBER OF ATOMS (line {natoms_line}) gives"
                + ("" if got < natoms else " (last line incomplete)"),
            )
        columns = _parse_atoms(b"".join(lines), names, natoms, path, atoms_line + 1) if parse_atoms else {}
        yield Frame(timestep, natoms, box, columns, time, units, path, frame_line, atoms_line)
        line = readline()
        while line and not line.strip():
            line = readline()


def _truncated(path: str, line: int | None, mode: str, what: str) -> None:
    message = f"{what}; the dump is cut off (killed or still-running job?)"
    if mode == "error":
        raise MDParamsError(message + "; read the complete frames with on_truncated='warn' (CLI: --allow-truncated)", path, line)
    where = path if line is None else f"{path}, line {line}"
    warnings.warn(f"{where}: {message}; stopped before it", UserWarning, stacklevel=3)
    return None


def read_dump(path: str | Path, *, on_truncated: str = "error") -> list[Frame]:
    """All frames of a dump in a list (convenience for small files; use :func:`iter_dump`
    for large ones)."""
    return list(iter_dump(path, on_truncated=on_truncated))


@dataclass
class DumpSummary:
    """What :func:`dump_summary` reports about a dump file."""

    path: str
    frames: int
    steps: list[int]
    natoms: list[int]
    columns: list[str]
    triclinic: bool
    units: str | None
    compressed: bool
    extra: dict = field(default_factory=dict)


def dump_summary(path: str | Path, *, on_truncated: str = "warn") -> DumpSummary:
    """Frames, steps, atom counts and columns of a dump, without parsing atom values."""
    path = str(path)
    frames = list(iter_dump(path, on_truncated=on_truncated, parse_atoms=False))
    if not frames:
        raise MDParamsError("dump has no complete frame", path)
    with open(path, "rb") as fh:
        compressed = fh.read(2) == b"\x1f\x8b"
    # column names: read the first frame's ATOMS header again, cheaply
    first = next(iter_dump(path, on_truncated="warn"))
    return DumpSummary(
        path=path,
        frames=len(frames),
        steps=[f.timestep for f in frames],
        natoms=[f.natoms for f in frames],
        columns=first.names,
        triclinic=any(f.box.triclinic for f in frames),
        units=frames[0].units,
        compressed=compressed,
    )
