"""Command line: ``mdparams analyze`` and ``mdparams info``.

A failure prints one line, ``mdparams: error: <file>, line <n>: <what>``, to stderr and exits
with status 2 (bad input) or 1 (anything unexpected, with a pointer to ``--debug``, which shows
the traceback). An output file (``--json``) that exists is kept unless ``--overwrite`` is given;
one that is an input of the command is refused.
"""

from __future__ import annotations

import argparse
import os
import sys
import warnings

__all__ = ["main"]


class _Parser(argparse.ArgumentParser):
    """argparse, but a usage error is one line on stderr (exit status 2)."""

    def error(self, message: str):  # noqa: D401 - argparse API
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog.split()[0]} --help)\n")


def _parser() -> argparse.ArgumentParser:
    p = _Parser(prog="mdparams", description="Nanofibre E, nu, K and G0 from a LAMMPS tensile run.")
    p.add_argument("--debug", action="store_true", help="show the traceback of an error")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)
    a = sub.add_parser("analyze", help="analyse a tensile run (log + dump)")
    a.add_argument("--log", required=True, help="LAMMPS log of the tensile run")
    a.add_argument("--dump", required=True, help="text dump with coordinates (plain or gzip)")
    a.add_argument("--axis", choices=["x", "y", "z"], help="fibre axis (default: from fix deform)")
    a.add_argument("--types", help="comma-separated atom types of the fibre, e.g. 1,2 (default: all)")
    a.add_argument("-o", "--output", metavar="DIR",
                   help="write parameters.json and the figures into this folder (as pdnet's -o)")
    a.add_argument("--json", help="write the results to this JSON file")
    a.add_argument("--overwrite", action="store_true", help="replace an existing --json file and figures")
    a.add_argument("--plots", help="write figures into this directory")
    a.add_argument("--lj-scales", nargs=3, metavar=("SIGMA", "EPSILON", "MASS"),
                   help="the LJ units (units lj only), SI numbers or with units, e.g. '0.5 nm' 4e-21 1.66e-25 "
                        "(as pdnet paper --lj-scales): results in GPa, nm, mJ/m^2")
    a.add_argument("--window", nargs=2, type=float, metavar=("EPS_LO", "EPS_HI"), help="linear fit window in strain")
    a.add_argument("--initiation", default="peak", help="peak | dissipation | a strain (default peak)")
    a.add_argument("--separation", default="auto",
                   help="auto | force | gap | a strain (default auto: gap when the log gives a pair cutoff, else force)")
    a.add_argument("--allow-truncated", action="store_true", help="read a cut-off dump up to its last complete frame")
    i = sub.add_parser("info", help="summarise a LAMMPS log or dump")
    i.add_argument("file")
    return p


def _lj_scales(values):
    """The three ``--lj-scales`` (a length, an energy, a mass), each checked for its dimension."""
    if values is None:
        return None
    from pdnet.units import parse_lj_scales

    from .errors import MDParamsError

    try:
        return parse_lj_scales(values)
    except ValueError as exc:
        raise MDParamsError(str(exc)) from None


def _criterion(text: str):
    try:
        return float(text)
    except ValueError:
        return text


def _types(text: str | None):
    if text is None:
        return None
    from .errors import MDParamsError

    try:
        return [int(t) for t in text.split(",") if t.strip()]
    except ValueError:
        raise MDParamsError(f"--types must be comma-separated integers, got {text!r}") from None


def _info(path: str) -> str:
    from .lammps.dump import dump_summary
    from .lammps.log import read_log

    with open(path, "rb") as fh:
        head = fh.read(5)
    if head.startswith(b"\x1f\x8b"):              # gzip: a dump or a log inside
        import gzip

        try:
            with gzip.open(path, "rb") as fh:
                head = fh.read(5)
        except (OSError, EOFError):
            head = b"ITEM:"                          # the dump reader names what is wrong with it
    if head.startswith(b"ITEM:"):
        s = dump_summary(path)
        natoms = sorted(set(s.natoms))
        lines = [
            f"{path}: LAMMPS text dump{' (gzip)' if s.compressed else ''}",
            f"  frames: {s.frames}, steps {s.steps[0]}..{s.steps[-1]}",
            f"  atoms per frame: {natoms[0]}" + (f"..{natoms[-1]}" if len(natoms) > 1 else ""),
            f"  columns: {' '.join(s.columns)}",
            f"  box: {'triclinic' if s.triclinic else 'orthogonal'}",
            f"  units: {s.units or 'not written in the dump (see the log)'}",
        ]
        return "\n".join(lines)
    log = read_log(path)
    lines = [f"{path}: LAMMPS log ({log.version or 'no banner'})", f"  units: {log.units or 'not given'}",
             f"  runs: {len(log.runs)}"]
    for r in log.runs:
        steps = f"steps {int(r.steps[0])}..{int(r.steps[-1])}" if len(r) and "Step" in r else "no rows"
        deform = ", ".join(f"fix {f.fix_id} deform {' '.join(f.axes)}" for f in r.deform) or "no fix deform"
        lines.append(
            f"  [{r.index}] line {r.first_line}: {r.command} | {r.layout} | {len(r)} rows, {steps} | "
            f"energies {'per atom' if r.norm else 'extensive'} | {r.natoms} atoms | {deform}"
            + (" | TRUNCATED" if r.truncated else "")
        )
        lines.append(f"      columns: {' '.join(r.names)}")
        for ln, msg in r.messages[:3]:
            lines.append(f"      message line {ln}: {msg}")
        if len(r.messages) > 3:
            lines.append(f"      ... {len(r.messages) - 3} more messages")
    return "\n".join(lines)


def _check_output(path: str, inputs: list[str], overwrite: bool) -> None:
    from .errors import MDParamsError

    for src in inputs:
        if os.path.exists(src) and os.path.exists(path) and os.path.samefile(src, path):
            raise MDParamsError("is an input of this command; choose another output path", path)
    if os.path.isdir(path):
        raise MDParamsError("is a folder; give a file name", path)
    folder = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(folder):
        raise MDParamsError(f"the folder {folder} does not exist", path)
    if os.path.exists(path) and not overwrite:
        raise MDParamsError("exists (give --overwrite to replace it)", path)


def _run(args) -> int:
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            if args.command == "info":
                print(_info(args.file))
            else:
                from .pipeline import analyze_run

                if args.output:
                    if os.path.exists(args.output) and not os.path.isdir(args.output):
                        from .errors import MDParamsError

                        raise MDParamsError("exists and is not a folder (-o takes a folder)", args.output)
                    args.json = args.json or os.path.join(args.output, "parameters.json")
                    args.plots = args.plots or args.output
                if args.json:
                    folder = os.path.dirname(os.path.abspath(args.json))
                    if not (args.output and folder == os.path.abspath(args.output) and not os.path.isdir(folder)):
                        _check_output(args.json, [args.log, args.dump], args.overwrite)   # (-o makes its folder)
                if args.plots and os.path.exists(args.plots):
                    from .errors import MDParamsError
                    from .plots import FIGURES

                    if not os.path.isdir(args.plots):
                        raise MDParamsError("exists and is not a folder (--plots takes a folder)", args.plots)
                    there = [f for f in FIGURES if os.path.exists(os.path.join(args.plots, f))]
                    if there and not args.overwrite:
                        raise MDParamsError(f"holds {', '.join(there)} (give --overwrite to replace them)", args.plots)
                result = analyze_run(
                    args.log, args.dump, args.axis, _types(args.types), _lj_scales(args.lj_scales),
                    window=None if args.window is None else tuple(args.window),
                    initiation=_criterion(args.initiation), separation=_criterion(args.separation),
                    on_truncated="warn" if args.allow_truncated else "error",
                    _labels={"window": "--window", "initiation": "--initiation", "separation": "--separation"},
                )
                print(result.parameters.table())
                if args.output:
                    os.makedirs(args.output, exist_ok=True)
                if args.json:
                    tmp = args.json + ".part"
                    result.parameters.to_json(tmp)
                    os.replace(tmp, args.json)
                    print(f"wrote {args.json}")
                if args.plots:
                    from .plots import write_plots

                    for f in write_plots(result, args.plots):
                        print(f"wrote {f}")
        finally:
            for w in caught:
                print(f"mdparams: warning: {w.message}", file=sys.stderr)
    return 0


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``mdparams`` console script; returns the exit status."""
    argv = sys.argv[1:] if argv is None else list(argv)
    debug = "--debug" in argv
    argv = (["--debug"] if debug else []) + [a for a in argv if a != "--debug"]
    from pdnet.units import protect_negative_values

    argv = protect_negative_values(argv, "--lj-scales", 3)
    args = _parser().parse_args(argv)
    from pdnet.errors import run_cli

    return run_cli("mdparams", lambda: _run(args), debug=debug)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
