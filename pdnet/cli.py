"""The ``pdnet`` command line. Heavy imports (Numba) happen inside the commands."""
from __future__ import annotations

import argparse
import os
import sys

from .errors import UserError, run_cli

_DESC = """pdnet: bond-based (PMB) peridynamics of nanofibrous mats.

commands:
  run SCENE.toml -o RUN.h5   run a scene (or a shipped one by name: fibre, plate)
  run --resume RUN.h5        continue an interrupted run from its last checkpoint
  info RUN.h5                summarise a run file
  export SCENE.toml -o DIR   the scene as a LAMMPS data file and deck (pair peri/pmb, runs with MPI)
  paper [-o REPORT] [--model fibres|paper] [--quick|--full] [--md-pristine DIR --md-doped DIR --lj-scales S E M]
                             the paper's chain: MD fibre -> fibre-resolved (or point-cloud) mats -> report
  paper-table [-o DIR] [--fibres M] [--runs intact,mode1,mixed] ...
                             the four Table 2 cases with the paper's PMB constants, beside its values
  ensemble SCENE.toml --seeds 0:32 [--vary table.key=v1,v2] -o DIR
                             every (seed, parameter) combination as a Dask task
"""


class _Parser(argparse.ArgumentParser):
    """argparse, but a usage error is one line on stderr (exit status 2), as mdparams' is."""

    def error(self, message: str):  # noqa: D401 - argparse API
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def _integer(minimum: int):
    """argparse type: an integer >= ``minimum`` (the flag is named by argparse's message)."""
    def read(text: str) -> int:
        try:
            n = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected an integer >= {minimum}, got {text!r}") from None
        if n < minimum:
            raise argparse.ArgumentTypeError(f"expected an integer >= {minimum}, got {n}")
        return n
    return read


def _positive(text: str) -> float:
    """argparse type: a finite number > 0."""
    import math
    try:
        x = float(text)
    except ValueError:
        x = float("nan")
    if not (math.isfinite(x) and x > 0):
        raise argparse.ArgumentTypeError(f"expected a number > 0, got {text!r}")
    return x


def _parser() -> argparse.ArgumentParser:
    p = _Parser(prog="pdnet", description=_DESC, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--version", action="store_true", help="print the version and exit")
    p.add_argument("--debug", action="store_true", help="show the traceback of an error")
    sub = p.add_subparsers(dest="command", parser_class=_Parser)
    r = sub.add_parser("run", help="run a scene file")
    r.add_argument("scene", nargs="?", help="scene TOML file, or the name of a shipped scene (fibre, plate)")
    r.add_argument("-o", "--output", help="HDF5 run file to write")
    r.add_argument("--overwrite", action="store_true",
                   help="replace an existing run file (written beside it, renamed when the run ends)")
    r.add_argument("--resume", metavar="RUN.h5", help="continue this run file from its last complete checkpoint")
    r.add_argument("--refine-dt", type=_integer(1), default=None, metavar="K",
                   help="with --resume of a failed run: continue from the last checkpoint with dt / K")
    r.add_argument("--checkpoint-every", type=_integer(0), default=None, metavar="N",
                   help="write a checkpoint every N steps (overrides the scene's [output] checkpoint_every)")
    r.add_argument("--checkpoint-minutes", type=_positive, default=None, metavar="M",
                   help="write a checkpoint every M minutes of wall time")
    r.add_argument("--threads", type=_integer(1), default=None, help="Numba threads (default: all cores)")
    r.add_argument("--quiet", action="store_true", help="no progress bar and no summary")
    e = sub.add_parser("ensemble", help="run seeds x parameter values of a scene on Dask")
    e.add_argument("scene", help="scene TOML file (or a shipped scene name)")
    e.add_argument("--seeds", default="0:1", help="'A:B' (A..B-1) or 'a,b,c' (default 0:1)")
    e.add_argument("--vary", action="append", default=[], metavar="TABLE.KEY=V1,V2",
                   help="a scene key and its values, e.g. material.horizon='60 um','50 um' (repeatable)")
    e.add_argument("--scheduler", default=None, help="address of a running Dask scheduler (default: a LocalCluster)")
    e.add_argument("--workers", type=_integer(1), default=None, help="LocalCluster workers (default: cores / --numba-threads)")
    e.add_argument("--numba-threads", type=_integer(1), default=1, help="Numba threads per task (default 1)")
    e.add_argument("-o", "--output", required=True, help="folder for run files and the summary")
    e.add_argument("--max-tasks", type=_integer(1), default=None, metavar="N",
                   help="allow up to N tasks (default 10000: a larger seed range is refused)")
    e.add_argument("--timeout", type=_positive, default=30.0, metavar="S",
                   help="seconds to wait for --scheduler to answer (default 30)")
    pt = sub.add_parser("paper-table", add_help=False,
                        help="Table 2: E, strength, K_IC, K_IIC, theta_0 of the four network cases")
    pt.add_argument("args", nargs=argparse.REMAINDER, help="options of pdnet.paper.table (see --help)")
    pp = sub.add_parser("paper", help="the paper's pipeline: fibre parameters -> mats -> Table 2 -> report")
    pp.add_argument("-o", "--output", default="paper_report", help="report folder (default paper_report)")
    pp.add_argument("--model", choices=("fibres", "paper"), default="fibres",
                    help="fibres: fibre-resolved mats of the fibre's E, strength and G0 (default); paper: the "
                         "paper's point-cloud PMB networks")
    size = pp.add_mutually_exclusive_group()
    size.add_argument("--quick", action="store_true",
                      help="small mats (default; fibres: the paper's mat scaled by 0.2 in-plane, d_f = 2.5 um; "
                           "paper: 10 fibres per face pair)")
    size.add_argument("--full", action="store_true",
                      help="the paper's 500 x 500 x 5 um mats (fibres: d_f = 2 um; paper: 150 fibres per face pair)")
    pp.add_argument("--md-pristine", metavar="DIR", help="LAMMPS tensile run (log.lammps + dump) of the pristine fibre")
    pp.add_argument("--md-doped", metavar="DIR", help="LAMMPS tensile run of the doped fibre")
    pp.add_argument("--md-types", "--types", dest="md_types", default=None,
                    help="atom types of the fibre cross-section, e.g. 1 (default all)")
    pp.add_argument("--lj-scales", nargs=3, metavar=("SIGMA", "EPSILON", "MASS"),
                    help="the LJ units (LJ runs only), SI numbers or with units, e.g. '0.5 nm' '4e-21 J' '1.66e-25 kg' "
                         "(as mdparams analyze --lj-scales)")
    pp.add_argument("--fibres", type=_integer(1), default=None,
                    help="--model paper: fibres per face pair (overrides --quick/--full)")
    pp.add_argument("--seed", type=_integer(0), default=1, help="random network seed (default 1)")
    pp.add_argument("--from", dest="from_stage", default=None,
                    help="re-run from this stage on: parameters, fibres, networks, report (--model paper: "
                         "parameters, calibration, networks, report)")
    pp.add_argument("--overwrite", action="store_true",
                    help="recompute stages whose inputs changed, replacing the earlier report in the folder")
    pp.add_argument("--threads", type=_integer(1), default=None, help="Numba threads")
    i = sub.add_parser("info", help="summarise a run file")
    i.add_argument("run", help="HDF5 run file")
    x = sub.add_parser("export", help="write the scene as a LAMMPS data file and deck (docs/lammps.md)")
    x.add_argument("scene", help="scene TOML file (or a shipped scene name)")
    x.add_argument("-o", "--output", required=True, help="folder for data.peri and in.pdnet")
    x.add_argument("--force", action="store_true", help="overwrite data.peri and in.pdnet in the folder")
    return p


def _fail(msg: str, status: int = 2) -> int:
    print(f"pdnet: error: {msg}", file=sys.stderr)
    return status


def _cmd_resume(args) -> int:
    import numba
    if args.threads:
        numba.set_num_threads(args.threads)
    from .protocols.resume import resume
    from .solver import BlowUpError
    try:
        sim, res = resume(args.resume, progress=None if not args.quiet else False, refine=args.refine_dt)
    except BlowUpError as e:
        return _fail(f"{e} (run file kept: {e.path})")
    except KeyboardInterrupt:
        return _fail(f"interrupted; {args.resume} is marked interrupted: continue it with --resume", 130)
    if not args.quiet:
        print(f"resumed    {args.resume} to step {sim.step} (t = {sim.time:.4g} s), "
              f"{sim.broken_bonds()} broken bonds, {res.wall_time:.2f} s")
    return 0


def _cmd_run(args) -> int:
    from .scene import load_scene
    if args.resume:
        if args.scene or args.output:
            return _fail("--resume takes only the run file (the scene is stored in it)")
        return _cmd_resume(args)
    if not args.scene or not args.output:
        return _fail("run needs a scene and -o RUN.h5 (or --resume RUN.h5)")
    if args.refine_dt is not None:
        return _fail("--refine-dt goes with --resume RUN.h5")
    from .io.hdf5 import check_output_path
    scene_path = args.scene if os.path.exists(args.scene) else None
    check_output_path(args.output, overwrite=args.overwrite, inputs=[scene_path] if scene_path else [])
    scene = load_scene(args.scene)
    if args.checkpoint_every is not None:
        scene.output["checkpoint_every"] = args.checkpoint_every
    if args.checkpoint_minutes is not None:
        scene.output["checkpoint_minutes"] = args.checkpoint_minutes
    threads = args.threads if args.threads is not None else scene.solver.get("threads")
    import numba
    if threads:
        if not 1 <= threads <= numba.config.NUMBA_NUM_THREADS:
            what = "--threads" if args.threads is not None else f"{scene.source}: [solver] threads"
            return _fail(f"{what} must be in 1..{numba.config.NUMBA_NUM_THREADS}, got {threads}")
        numba.set_num_threads(threads)
    from .solver import BlowUpError
    import time
    t0 = time.perf_counter()
    try:
        sim, res = scene.run(output=args.output, progress=None if not args.quiet else False,
                             overwrite=args.overwrite)
    except BlowUpError as e:
        return _fail(f"{e} (run file kept: {e.path})")
    except KeyboardInterrupt:
        return _fail(f"interrupted; {args.output} is marked interrupted (continue it with --resume "
                     f"{args.output} if it has checkpoints)", 130)
    except UserError as e:
        raise UserError(f"{scene.source}: {e}") from None
    except (ValueError, KeyError) as e:
        return _fail(f"{scene.source}: {e}")
    if not args.quiet:
        import numpy as np
        react = res.series["reaction"]
        print(f"scene      {scene.source}")
        print(f"points     {sim.body.n}, bonds {sim.bonds.n_directed // 2} "
              f"({sim.bonds.n_directed} directed), neighbour list {sim.neighbour_time:.2f} s")
        print(f"time step  {sim.dt:.4g} s (stable bound {sim.dt_bound:.4g} s), {res.steps} steps, "
              f"t = {sim.time:.4g} s")
        if react.size:
            top = react[:, -1, :]
            k = int(np.argmax(np.linalg.norm(top, axis=1)))
            print(f"peak force {np.linalg.norm(top[k]):.6g} N on group '{res.groups[-1]}' "
                  f"at t = {res.series['time'][k]:.4g} s")
        print(f"broken     {sim.broken_bonds()} bonds, max damage {res.series['max_damage'][-1]:.3f}")
        print(f"wall time  {time.perf_counter() - t0:.2f} s ({res.wall_time:.2f} s stepping)")
        print(f"wrote      {args.output}")
    return 0


def _cmd_info(args) -> int:
    from .io.hdf5 import read_run
    run = read_run(args.run)
    a = run["attrs"]
    st = run["static"]
    se = run["series"]
    print(f"file        {args.run}  (schema {a.get('schema')} v{a.get('schema_version')}, status {a.get('status')})")
    if a.get("message"):
        print(f"message     {a['message']}")
    print(f"pdnet       {a.get('provenance.version')} commit {a.get('provenance.git_commit')}, "
          f"threads {a.get('provenance.threads')}, compat {a.get('provenance.compat')}")
    print(f"points      {st['positions'].shape[0]}, bonds {st['bonds'].get('physical')}")
    mat = st["material"]
    print(f"material    c {mat['c']:.6g} N/m^6, horizon {mat['horizon']:.6g} m, s00 {mat['s00']:.6g}, "
          f"alpha {mat['alpha']:.3g}, density {mat['density']:.6g} kg/m^3")
    print(f"groups      {', '.join(f'{k} ({v.size})' for k, v in st['groups'].items())}")
    n = se["step"].shape[0]
    if n:
        print(f"series      {n} outputs, steps {se['step'][0]}..{se['step'][-1]}, "
              f"t = {se['time'][0]:.4g}..{se['time'][-1]:.4g} s, dt {a.get('provenance.dt'):.4g} s")
        print(f"final       broken bonds {se['broken_bonds'][-1]}, max damage {se['max_damage'][-1]:.3f}, "
              f"KE {se['kinetic_energy'][-1]:.4g} J, strain energy {se['strain_energy'][-1]:.4g} J")
    nf = run["fields"].get("step", [])
    print(f"snapshots   {len(nf)} ({', '.join(k for k in run['fields'] if k not in ('step', 'time'))})")
    print(f"wall time   {a.get('wall_time', float('nan')):.3f} s")
    return 0


def _cmd_export(args) -> int:
    from .scene import load_scene, SceneError
    from .io.lammps_deck import DeckError, lammps_differences, write_lammps_deck
    try:
        scene = load_scene(args.scene)
        sim = scene.simulation()          # the dt, bonds and modes pdnet would use
    except (SceneError, ValueError) as e:
        return _fail(str(e))
    steps = scene.solver.get("steps", int(round(scene.solver.get("t_end", 0.0) / sim.dt)))
    notes = lammps_differences(sim.body, compat=sim.compat, contact=sim.contact,
                               volume_correction=sim.volume_correction, setup_bonds=sim.setup_bonds)
    drivers = [(bc.group, bc.velocity) for bc in scene.boundary if hasattr(bc, "velocity")]
    if len(drivers) != len(scene.boundary):
        notes.append("body forces are not exported")
    try:
        info = write_lammps_deck(args.output, sim.body, sim.material, drivers=drivers,
                                 initial_velocity=scene.initial_velocity, dt=sim.dt, steps=steps,
                                 setup_bonds=sim.setup_bonds, every=scene.output.get("every", 100),
                                 fields_every=scene.output.get("fields_every", 0), notes=notes,
                                 source=scene.source, overwrite=args.force)
    except (DeckError, OSError) as e:
        return _fail(f"{scene.source}: {e}")
    print(f"wrote      {info['data']} ({sim.body.n} atoms, {info['types']} types), {info['deck']}")
    print(f"bonds      {sim.bonds.n_directed // 2} ({info['removed']} removed by pre-cracks, "
          f"{len(info['excluded'])} excluded type pairs); dt {sim.dt:.6g} s, {steps} steps")
    print(f"run        cd {args.output} && mpirun -np 4 lmp -in in.pdnet")
    for note in info["notes"]:
        print(f"not exact  {note}")
    return 0


def _cmd_ensemble(args) -> int:
    try:
        import dask.distributed  # noqa: F401
    except ImportError:
        return _fail("pdnet ensemble needs Dask: pip install 'pdnet[ensemble]'")
    from .ensembles import MAX_TASKS, ensemble, parse_seeds, parse_vary
    max_tasks = MAX_TASKS if args.max_tasks is None else args.max_tasks
    try:
        seeds = parse_seeds(args.seeds, max_tasks=max_tasks)
        vary = parse_vary(args.vary)
    except ValueError as e:
        raise UserError(str(e)) from None
    res = ensemble(args.scene, seeds, vary, out_dir=args.output, scheduler=args.scheduler,
                   n_workers=args.workers, numba_threads=args.numba_threads, progress=True,
                   max_tasks=max_tasks, timeout=args.timeout)
    done = [r for r in res.rows if r["status"] == "complete"]
    print(f"{len(done)} of {len(res.rows)} tasks complete "
          f"({sum(bool(r.get('skipped')) for r in res.rows)} skipped as already done), {res.wall_time:.1f} s")
    for r in res.failed():
        print(f"FAILED {r['task']}: {r['error']}")
    for s in res.summary:
        case = ", ".join(f"{k}={s[k]}" for k in s if "." in k)
        print(f"{case or 'all':30s} {s['quantity']:15s} {s['mean']:.5g} +- {s['std']:.3g} {s['unit']} "
              f"(95 % CI {s['ci95_low']:.5g}..{s['ci95_high']:.5g}, n = {s['n']})")
    print(f"wrote {args.output}/tasks.csv, summary.csv, summary.json, distributions.png")
    return 0 if not res.failed() else 1


def _paper_arguments(args):
    """Every ``pdnet paper`` argument checked, with its flag, before any stage runs:
    (md folders or None, LJ scales or None, atom types or None)."""
    md = None
    if args.md_pristine or args.md_doped:
        if not (args.md_pristine and args.md_doped):
            raise UserError("give both --md-pristine and --md-doped")
        md = {"pristine": args.md_pristine, "doped": args.md_doped}
        for k, d in md.items():
            if not os.path.isdir(d):
                raise UserError(f"--md-{k} {d}: not a folder")
    lj = None
    if args.lj_scales:
        if not md:
            raise UserError("--lj-scales are the LJ units of the MD runs: they go with --md-pristine and "
                            "--md-doped (the shipped Table 1 values are SI)")
        from .units import parse_lj_scales
        try:
            lj = parse_lj_scales(args.lj_scales)
        except ValueError as e:
            raise UserError(str(e)) from None
    types = None
    if args.md_types:
        if not md:
            raise UserError("--md-types selects atoms of the MD runs: it goes with --md-pristine and --md-doped")
        try:
            types = [int(t) for t in args.md_types.split(",")]
        except ValueError:
            raise UserError(f"--md-types must be a comma list of integers, got {args.md_types!r}") from None
        if any(t < 1 for t in types):
            raise UserError(f"--md-types: LAMMPS atom types are integers >= 1, got {args.md_types!r}")
    if args.seed < 0:
        raise UserError(f"--seed must be an integer >= 0, got {args.seed}")
    if args.fibres is not None:
        if args.model != "paper":
            raise UserError("--fibres (fibres per face pair) belongs to --model paper; the fibre-resolved "
                            "mats are set by their solid volume fraction and fibre diameter")
        if args.fibres < 1:
            raise UserError(f"--fibres must be an integer >= 1, got {args.fibres}")
    if args.threads is not None:
        import numba
        if not 1 <= args.threads <= numba.config.NUMBA_NUM_THREADS:
            raise UserError(f"--threads must be in 1..{numba.config.NUMBA_NUM_THREADS}, got {args.threads}")
    return md, lj, types


def _cmd_paper(args) -> int:
    import signal
    import threading

    def stop(signum, frame):
        raise KeyboardInterrupt(f"{signal.Signals(signum).name} received")

    old = None
    if threading.current_thread() is threading.main_thread():
        old = signal.signal(signal.SIGTERM, stop)     # SIGTERM as Ctrl-C, from the first import on
    try:
        return _paper(args)
    except KeyboardInterrupt as e:
        name = "SIGTERM" if str(e.args[0] if e.args else "").startswith("SIGTERM") else "SIGINT"
        when = "after the last stage (the report is written)" if getattr(args, "finished", False) else \
            "while setting up, before any stage ran"
        print(f"pdnet: {args.output}: stopped by {name} {when}", file=sys.stderr)
        return 143 if name == "SIGTERM" else 130
    finally:
        if old is not None:
            signal.signal(signal.SIGTERM, old)


def _paper(args) -> int:
    from .paper.pipeline import Pipeline, PipelineError, PipelineStopped
    md, lj, types = _paper_arguments(args)
    if args.threads:
        import numba
        numba.set_num_threads(args.threads)
    import time
    t0 = time.perf_counter()
    try:
        pipe = Pipeline(args.output, mode="full" if args.full else "quick", md=md, lj_scales=lj, md_types=types,
                        seed=args.seed, fibres=args.fibres, model=args.model, log=lambda s: print(s, flush=True),
                        overwrite=args.overwrite)
        pipe.run(from_stage=args.from_stage)
        args.finished = True
    except PipelineError as e:
        raise UserError(str(e)) from None
    except PipelineStopped as e:
        print(f"pdnet: {args.output}: {e}", file=sys.stderr)
        return e.status
    if args.model == "paper":
        cal = pipe.load("calibration")["result"]
        for m, c in cal.items():
            for n in c["notes"]:
                if n.startswith("NOT CALIBRATED"):
                    print(f"warning: {m}: {n}", file=sys.stderr)
    print(f"report: {os.path.join(args.output, 'summary.md')} (and summary.html, results.json, figures/, runs/); "
          f"{time.perf_counter() - t0:.3g} s")
    return 0


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    debug = "--debug" in argv
    if debug and argv[:1] != ["--debug"]:
        argv = ["--debug"] + [a for a in argv if a != "--debug"]
    if argv[1:2] == ["paper-table"] or argv[:1] == ["paper-table"]:   # its own option parser
        from .paper.table import main as paper_table_main
        rest = argv[argv.index("paper-table") + 1:]
        return run_cli("pdnet", lambda: paper_table_main(rest), debug=debug)
    from .units import protect_negative_values
    argv = protect_negative_values(protect_negative_values(argv, "--lj-scales", 3), "--seeds", 1)
    return run_cli("pdnet", lambda: _main(argv), debug=debug)


def _main(argv) -> int:
    p = _parser()
    args = p.parse_args(argv)
    if args.version:
        from . import __version__
        print(__version__)
        return 0
    if args.command == "run":
        return _cmd_run(args)
    if args.command == "info":
        return _cmd_info(args)
    if args.command == "ensemble":
        return _cmd_ensemble(args)
    if args.command == "export":
        return _cmd_export(args)
    if args.command == "paper":
        return _cmd_paper(args)
    p.print_help()
    return 0


if __name__ == "__main__":
    sys.exit(main())
