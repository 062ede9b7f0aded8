"""Reader for LAMMPS log files: every run's thermo block as named columns.

What is read
------------
* Thermo blocks of the three output layouts LAMMPS writes: ``one``/``custom`` (a header line of
  keywords, one row per output step), ``multi`` (``---- Step N ----- CPU = ...`` followed by
  ``Key = value`` lines) and YAML (``thermo_style yaml`` or ``thermo_modify line yaml``: a
  ``---`` / ``keywords:`` / ``data:`` / ``...`` document inside the log).
* Every column LAMMPS wrote, keyed by the name in the header (``PotEng``, ``Pzz``, ``v_fz``...).
* State taken from the echoed input: ``units``, ``thermo_style`` and ``thermo_modify norm``
  (LAMMPS' default is ``norm yes`` for ``units lj`` and ``no`` otherwise; a new
  ``thermo_style`` command resets it), active ``fix ... deform`` commands, ``pair_style``
  and the atom count (``Loop time ... with N atoms``, else ``N atoms`` from ``read_data``).
* Lines inside a thermo block that are not rows (``WARNING: ...``, ``Fix halt condition ...
  met``, ``fix print`` output) are skipped and kept, with their line numbers, as messages.
* A log that ends in the middle of a run (killed job, copied while running) is read up to its
  last complete row; the run is marked ``truncated`` and a :class:`UserWarning` says so.

Only echoed commands that LAMMPS has already expanded are used: lines that still contain a
``${name}`` reference are followed by their expanded echo, which is the one we read.
"""

from __future__ import annotations

import gzip
import math
import re
import warnings
import zlib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import MDParamsError

__all__ = ["ThermoRun", "LammpsLog", "DeformFix", "read_log", "ENERGY_KEYWORDS"]

#: Thermo header names of extensive energies; LAMMPS divides them by the atom count when
#: ``thermo_modify norm yes`` is in effect (https://docs.lammps.org/thermo_modify.html).
ENERGY_KEYWORDS = frozenset(
    {
        "PotEng", "KinEng", "TotEng", "E_pair", "E_bond", "E_angle", "E_dihed", "E_impro",
        "E_mol", "E_vdwl", "E_coul", "E_long", "E_tail", "Enthalpy", "Ecouple", "Econserve",
    }
)

_NUMBER = re.compile(r"^[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$|^[-+]?(nan|inf|infinity)$", re.I)
_MULTI_HEAD = re.compile(r"^-+ Step\s+(\S+)\s+-+ CPU =\s+(\S+) \(sec\) -+\s*$")
_KEY_VALUE = re.compile(r"(\S+)\s+=\s+(\S+)")
_LOOP = re.compile(r"^Loop time of \S+ on \d+ procs for (\d+) steps with (\d+) atoms")
_READ_ATOMS = re.compile(r"^\s+(\d+) atoms\s*$")
_BANNER = re.compile(r"^LAMMPS \(")


def _is_number(token: str) -> bool:
    return bool(_NUMBER.match(token))


@dataclass(frozen=True)
class DeformFix:
    """A ``fix ID group deform N ...`` command as echoed in the log.

    Attributes
    ----------
    fix_id : str
    dims : dict
        Deformed box parameter (``x``, ``y``, ``z``, ``xy``, ``xz``, ``yz``) -> its style and
        arguments as written, e.g. ``{"z": ("erate", ("0.002",))}``.
    line : int
        1-based line of the command in the log.
    """

    fix_id: str
    dims: dict
    line: int

    @property
    def axes(self) -> tuple[str, ...]:
        """The box lengths (``x``, ``y``, ``z``) this fix changes, excluding tilts and
        ``volume``-style compensation."""
        return tuple(d for d, (style, _) in self.dims.items() if d in "xyz" and style != "volume")


@dataclass
class ThermoRun:
    """One thermo block (one ``run`` or ``minimize`` command) of a log.

    Attributes
    ----------
    index : int
        0-based position of the block in the log.
    command : str
        The ``run``/``minimize`` command that produced it (as echoed, expanded).
    layout : {"one", "multi", "yaml"}
        How LAMMPS printed the thermo output.
    columns : dict of str to numpy.ndarray
        Every column, keyed by its LAMMPS header name, values as float64 (shape ``[n_rows]``).
    norm : bool
        Whether ``thermo_modify norm yes`` was in effect: extensive energies are per atom.
    natoms : int or None
        Atom count during the run.
    units : str or None
        The unit style in effect.
    deform : list of DeformFix
        ``fix deform`` commands active during the run.
    first_line, last_line : int
        1-based log lines of the header and of the last row read.
    messages : list of (int, str)
        Non-row lines found inside the block (warnings, ``fix halt``, ``fix print``), with
        their line numbers.
    truncated : bool
        True when the log ended inside this block (no ``Loop time`` line).
    row_lines : numpy.ndarray
        1-based log line of each row (shape ``[n_rows]``), for errors that name a row.
    """

    index: int
    command: str
    layout: str
    columns: dict[str, np.ndarray]
    norm: bool
    natoms: int | None
    units: str | None
    deform: list[DeformFix]
    first_line: int
    last_line: int
    messages: list[tuple[int, str]] = field(default_factory=list)
    truncated: bool = False
    row_lines: np.ndarray = field(default_factory=lambda: np.empty(0, dtype=np.int64))

    @property
    def names(self) -> list[str]:
        """Column names in the order LAMMPS wrote them."""
        return list(self.columns)

    def __len__(self) -> int:
        return len(next(iter(self.columns.values()))) if self.columns else 0

    def __getitem__(self, name: str) -> np.ndarray:
        return self.columns[name]

    def __contains__(self, name: str) -> bool:
        return name in self.columns

    def column(self, name: str, path: str | None = None) -> np.ndarray:
        """A column by its LAMMPS name; case-insensitive fallback (``pzz`` finds ``Pzz``).

        Raises
        ------
        MDParamsError
            Naming the log, the block's header line and the columns present.
        """
        if name in self.columns:
            return self.columns[name]
        lowered = {k.lower(): k for k in self.columns}
        if name.lower() in lowered:
            return self.columns[lowered[name.lower()]]
        raise MDParamsError(
            f"thermo block of '{self.command}' has no column {name!r} (columns: {' '.join(self.columns)})",
            path,
            self.first_line,
        )

    def extensive(self, name: str, path: str | None = None) -> np.ndarray:
        """An energy column as an extensive (total) energy: multiplied by the atom count when
        the block was written with ``thermo_modify norm yes``."""
        values = self.column(name, path)
        if self.norm:
            if not self.natoms:
                raise MDParamsError(
                    f"energies of '{self.command}' are per atom (norm yes) but the atom count is unknown",
                    path,
                    self.first_line,
                )
            return values * self.natoms
        return values

    @property
    def steps(self) -> np.ndarray:
        """The ``Step`` column."""
        return self.column("Step")

    def finite_column(self, name: str, path: str | None = None) -> np.ndarray:
        """:meth:`column`, refusing a NaN or infinite value with the log line of its row."""
        values = self.column(name, path)
        bad = np.flatnonzero(~np.isfinite(values))
        if bad.size:
            line = int(self.row_lines[bad[0]]) if len(self.row_lines) == len(values) else self.first_line
            raise MDParamsError(
                f"column {name!r} of '{self.command}' is {values[bad[0]]} ({bad.size} non-finite value(s) in "
                "this thermo block)", path, line)
        return values


@dataclass
class LammpsLog:
    """A parsed LAMMPS log.

    Attributes
    ----------
    path : str
    runs : list of ThermoRun
        Every thermo block in order, each with its own columns.
    units : str or None
        The last ``units`` command echoed (None if the log has none).
    version : str or None
        The banner, e.g. ``22 Jul 2025 - Update 4``.
    pair_style : tuple of str or None
        The last echoed ``pair_style`` command's arguments.
    warnings : list of (int, str)
        Every ``WARNING`` line with its line number, in or out of thermo blocks.
    """

    path: str
    runs: list[ThermoRun]
    units: str | None
    version: str | None
    pair_style: tuple[str, ...] | None
    warnings: list[tuple[int, str]]

    def unit_style(self) -> str:
        """The unit style; a log without a ``units`` command is an error here.

        LAMMPS would default to ``lj``, but guessing the units of a user's numbers is how a
        GPa becomes an eps/sigma^3, so we do not.
        """
        if self.units is None:
            raise MDParamsError(
                "no 'units' command echoed in the log; cannot tell the unit style "
                "(LAMMPS' default would be lj: add 'units lj' to the deck if that is meant)",
                self.path,
            )
        return self.units

    def pair_cutoff(self) -> float | None:
        """Global cutoff of the pair style (its first numeric argument), if any."""
        if not self.pair_style:
            return None
        for token in self.pair_style[1:]:
            if _is_number(token):
                return float(token)
        return None

    def segments(self) -> list[list[ThermoRun]]:
        """Consecutive runs that continue each other: same columns, same normalisation, and a
        first step equal to the previous run's last step."""
        out: list[list[ThermoRun]] = []
        for run in self.runs:
            if len(run) == 0:
                continue
            prev = out[-1][-1] if out else None
            if (
                prev is not None
                and prev.names == run.names
                and prev.norm == run.norm
                and "Step" in run
                and prev.steps[-1] == run.steps[0]
            ):
                out[-1].append(run)
            else:
                out.append([run])
        return out

    def merged(self, runs: list[ThermoRun]) -> dict[str, np.ndarray]:
        """The columns of continuing runs joined, the repeated first row of each following run
        dropped (LAMMPS prints a run's starting step as its first row)."""
        names = runs[0].names
        for r in runs[1:]:
            if r.names != names:
                raise MDParamsError(
                    f"runs '{runs[0].command}' and '{r.command}' have different columns", self.path, r.first_line
                )
        pieces = {n: [runs[0].columns[n]] for n in names}
        for prev, r in zip(runs, runs[1:]):
            skip = 1 if ("Step" in r and len(prev) and r.steps[0] == prev.steps[-1]) else 0
            for n in names:
                pieces[n].append(r.columns[n][skip:])
        return {n: np.concatenate(v) for n, v in pieces.items()}


class _Parser:
    """Line-by-line state machine over a log (one pass, no regex over the whole file)."""

    def __init__(self, path: str):
        self.path = path
        self.units: str | None = None
        self.version: str | None = None
        self.pair_style: tuple[str, ...] | None = None
        self.norm_explicit: bool | None = None  # thermo_modify norm; None = style default
        self.natoms: int | None = None
        self.fixes: dict[str, DeformFix] = {}
        self.command = ""
        self.runs: list[ThermoRun] = []
        self.warnings: list[tuple[int, str]] = []

    # -- input echo -----------------------------------------------------------------------
    def command_line(self, lineno: int, line: str) -> None:
        if "${" in line:  # unexpanded echo: the expanded one follows
            return
        text = line.split("#", 1)[0].strip()
        if not text:
            return
        words = text.split()
        cmd = words[0]
        if cmd == "units" and len(words) >= 2:
            self.units = words[1]
        elif cmd == "thermo_style":
            self.norm_explicit = None
        elif cmd == "thermo_modify":
            for key, value in zip(words[1:], words[2:]):
                if key == "norm" and value in ("yes", "no"):
                    self.norm_explicit = value == "yes"
        elif cmd == "fix" and len(words) >= 5 and words[3] == "deform":
            self.fixes[words[1]] = DeformFix(words[1], _deform_dims(words[5:]), lineno)
        elif cmd == "fix" and len(words) >= 2:
            self.fixes.pop(words[1], None)  # a redefined fix of another style
        elif cmd == "unfix" and len(words) >= 2:
            self.fixes.pop(words[1], None)
        elif cmd == "pair_style":
            self.pair_style = tuple(words[1:])
        elif cmd in ("run", "minimize", "rerun"):
            self.command = " ".join(words)

    @property
    def norm(self) -> bool:
        if self.norm_explicit is not None:
            return self.norm_explicit
        return self.units in (None, "lj")

    # -- thermo blocks --------------------------------------------------------------------
    def new_run(self, layout: str, names: list[str], lineno: int) -> ThermoRun:
        run = ThermoRun(
            index=len(self.runs),
            command=self.command,
            layout=layout,
            columns={},
            norm=self.norm,
            natoms=self.natoms,
            units=self.units,
            deform=list(self.fixes.values()),
            first_line=lineno,
            last_line=lineno,
        )
        run._names = names  # type: ignore[attr-defined]
        run._rows = []  # type: ignore[attr-defined]
        run._lines = []  # type: ignore[attr-defined]
        self.runs.append(run)
        return run


def _deform_dims(args: list[str]) -> dict:
    """Parse ``fix deform`` arguments after ``N``: dims with their style and parameters."""
    nargs = {"final": 2, "delta": 2, "scale": 1, "vel": 1, "erate": 1, "trate": 1, "volume": 0,
             "wiggle": 2, "variable": 2, "pressure": 2, "pressure/mean": 1}
    dims: dict = {}
    i = 0
    while i < len(args):
        key = args[i]
        if key in ("x", "y", "z", "xy", "xz", "yz") and i + 1 < len(args):
            style = args[i + 1]
            n = nargs.get(style, 1)
            if key in ("xy", "xz", "yz") and style == "final":
                n = 1
            if key in ("xy", "xz", "yz") and style == "delta":
                n = 1
            dims[key] = (style, tuple(args[i + 2 : i + 2 + n]))
            i += 2 + n
        else:
            i += 1
    return dims


def read_log(path: str | Path) -> LammpsLog:
    """Read a LAMMPS log file.

    Parameters
    ----------
    path : str or Path
        A ``log.lammps`` file (or any file LAMMPS' ``-log`` / ``log`` wrote).

    Returns
    -------
    LammpsLog

    Raises
    ------
    MDParamsError
        If the file cannot be read, is not a LAMMPS log (no ``LAMMPS (...)`` banner and no
        thermo block), or has a thermo row whose value count differs from its header (other
        than an incomplete last line), each naming the file and line.

    Warns
    -----
    UserWarning
        When the log ends inside a run: the rows up to the last complete one are kept.
    """
    path = str(path)
    try:
        with open(path, "rb") as fh:
            raw = fh.read()
        if raw[:2] == b"\x1f\x8b":            # a gzipped log (log.lammps.gz) is read as the log
            raw = gzip.decompress(raw)
    except OSError as exc:
        if isinstance(exc, gzip.BadGzipFile):
            raise MDParamsError(f"the gzip stream is corrupted ({exc})", path) from None
        raise MDParamsError(f"cannot read log: {exc.strerror or exc}", path) from None
    except (EOFError, zlib.error) as exc:
        raise MDParamsError(f"the gzip stream is cut off or corrupted ({exc or type(exc).__name__})", path) from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        text = raw.decode("latin-1")
    lines = text.split("\n")
    ends_complete = text.endswith("\n")
    if ends_complete:
        lines.pop()  # the empty string after the final newline
    p = _Parser(path)
    run: ThermoRun | None = None
    state = "input"  # input | expect_header | one | multi | yaml_head | yaml
    yaml_keys: list[str] = []
    multi_row: dict[str, float] | None = None
    multi_line = 0
    last = len(lines)

    def finish(run: ThermoRun, truncated: bool) -> None:
        nonlocal multi_row, multi_line
        if run.layout == "multi" and multi_row is not None:
            run._rows.append([multi_row.get(k, math.nan) for k in run._names])
            run._lines.append(multi_line)
            multi_row = None
        names = run._names
        rows = np.array(run._rows, dtype=float).reshape(-1, len(names)) if run._rows else np.empty((0, len(names)))
        run.columns = {n: rows[:, i].copy() for i, n in enumerate(names)}
        run.truncated = truncated
        run.row_lines = np.array(run._lines, dtype=np.int64)
        del run._rows, run._names, run._lines
        if truncated:
            warnings.warn(
                f"{path}: the log ends inside the thermo block of '{run.command}' (line {run.first_line}); "
                f"read {len(rows)} complete rows up to line {run.last_line}",
                UserWarning,
                stacklevel=3,
            )

    for lineno, line in enumerate(lines, start=1):
        is_last = lineno == last
        incomplete = is_last and not ends_complete
        stripped = line.strip()
        if lineno <= 3 and _BANNER.match(line) and p.version is None:
            p.version = line[line.find("(") + 1 : line.rfind(")")]
            continue
        if line.startswith("WARNING"):
            p.warnings.append((lineno, stripped))
        if state == "input":
            m = _READ_ATOMS.match(line)
            if m:
                p.natoms = int(m.group(1))
            if line.startswith("Per MPI rank memory allocation"):
                state = "expect_header"
            else:
                p.command_line(lineno, line)
            continue
        if state == "expect_header":
            if not stripped or line.startswith("WARNING") or line.startswith("For more information"):
                continue
            m = _MULTI_HEAD.match(line)
            if m:
                run = p.new_run("multi", ["Step", "CPU"], lineno)
                multi_row = {"Step": float(m.group(1)), "CPU": float(m.group(2))}
                state = "multi"
                continue
            if stripped == "---":
                state = "yaml_head"
                yaml_keys = []
                run = None
                continue
            words = stripped.split()
            if words and not all(_is_number(w) for w in words):
                run = p.new_run("one", words, lineno)
                state = "one"
                continue
            raise MDParamsError(f"expected a thermo header after 'Per MPI rank memory', found {stripped[:60]!r}", path, lineno)
        if state in ("one", "multi", "yaml") and line.startswith("Loop time of"):
            m = _LOOP.match(line)
            if m:
                run.natoms = int(m.group(2))
                p.natoms = run.natoms
            finish(run, truncated=False)
            run = None
            state = "input"
            continue
        if state == "one":
            words = stripped.split()
            if words and all(_is_number(w) for w in words):
                if incomplete:
                    break  # a partial last row: dropped below with a warning
                if len(words) != len(run._names):
                    raise MDParamsError(
                        f"thermo row has {len(words)} values but the header (line {run.first_line}) has "
                        f"{len(run._names)} columns",
                        path,
                        lineno,
                    )
                run._rows.append([float(w) for w in words])
                run._lines.append(lineno)
                run.last_line = lineno
            elif len(words) == len(run._names) and _is_number(words[0]) and not incomplete:
                # a row with a word that is not a number: an error, as a NaN in a used column is
                # (a message line has the header's count of words and starts with a number rarely)
                k = next(k for k, w in enumerate(words) if not _is_number(w))
                raise MDParamsError(f"thermo row: column {run._names[k]!r} holds {words[k][:40]!r}, not a number",
                                    path, lineno)
            elif stripped:
                run.messages.append((lineno, stripped))
            continue
        if state == "multi":
            m = _MULTI_HEAD.match(line)
            if m:
                if multi_row is not None:
                    run._rows.append([multi_row.get(k, math.nan) for k in run._names])
                    run._lines.append(multi_line)
                multi_row = {"Step": float(m.group(1)), "CPU": float(m.group(2))}
                multi_line = lineno
                run.last_line = lineno
                continue
            pairs = _KEY_VALUE.findall(line)
            bad = [(k, v) for k, v in pairs if k in run._names and not _is_number(v)]
            if bad and not incomplete:
                raise MDParamsError(f"thermo row: {bad[0][0]} = {bad[0][1][:40]!r} is not a number", path, lineno)
            if pairs and not incomplete and all(_is_number(v) for _, v in pairs):
                for k, v in pairs:
                    if k not in run._names:
                        if run._rows:
                            raise MDParamsError(f"multi thermo block gained a new keyword {k!r}", path, lineno)
                        run._names.append(k)
                    multi_row[k] = float(v)
                run.last_line = lineno
            elif stripped and not incomplete:
                run.messages.append((lineno, stripped))
            elif incomplete:
                multi_row = None  # the last block was cut: drop it
            continue
        if state == "yaml_head":
            if stripped.startswith("keywords:"):
                inner = stripped[len("keywords:") :].strip().strip("[]")
                yaml_keys = [k.strip().strip("'\"") for k in inner.split(",") if k.strip()]
            elif stripped == "data:":
                if not yaml_keys:
                    raise MDParamsError("YAML thermo block without 'keywords:'", path, lineno)
                run = p.new_run("yaml", yaml_keys, lineno)
                state = "yaml"
            elif stripped and not stripped.startswith("#"):
                raise MDParamsError(f"unexpected line in YAML thermo header: {stripped[:60]!r}", path, lineno)
            continue
        if state == "yaml":
            if stripped.startswith("- ["):
                if incomplete or not stripped.endswith("]"):
                    if incomplete:
                        break
                    raise MDParamsError("YAML thermo row is not closed by ']'", path, lineno)
                values = [v.strip() for v in stripped[3:-1].split(",") if v.strip()]
                if len(values) != len(run._names) or not all(_is_number(v) for v in values):
                    raise MDParamsError(
                        f"YAML thermo row has {len(values)} values, keywords list {len(run._names)}", path, lineno
                    )
                run._rows.append([float(v) for v in values])
                run._lines.append(lineno)
                run.last_line = lineno
            elif stripped == "...":
                state = "yaml_done"
            elif stripped:
                run.messages.append((lineno, stripped))
            continue
        if state == "yaml_done":
            # after '...' LAMMPS prints 'Loop time'; anything else is kept as a message
            if line.startswith("Loop time of"):
                m = _LOOP.match(line)
                if m:
                    run.natoms = int(m.group(2))
                    p.natoms = run.natoms
                finish(run, truncated=False)
                run = None
                state = "input"
            elif stripped:
                run.messages.append((lineno, stripped))
            continue

    if run is not None and state in ("one", "multi", "yaml", "yaml_done"):
        finish(run, truncated=state != "yaml_done")
    if p.version is None and not p.runs:
        first = lines[0][:60] if lines else ""
        raise MDParamsError(
            f"not a LAMMPS log: no 'LAMMPS (version)' banner and no thermo block (first line: {first!r})", path, 1
        )
    return LammpsLog(path, p.runs, p.units, p.version, p.pair_style, p.warnings)
