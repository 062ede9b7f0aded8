"""``pdnet paper``: the paper's whole chain, MD fibre -> PD constants -> networks -> report.

Two mat models (``model``): ``"fibres"`` (the default), mats of fibre-resolved PD trusses with the
fibre's own E_f, sigma_f and G0 (:mod:`pdnet.paper.fibres`), stages ``parameters -> fibres ->
networks -> report``; ``"paper"``, the paper's method, 3D PMB point clouds, stages as below.

Stages of ``model="paper"`` (each reads its inputs from and writes its outputs to files under
``OUT/stages/``, so each can be re-run alone with ``--from STAGE``; a stage
whose inputs did not change since its last run is reused, not recomputed):

1. ``parameters``: E, nu, K, G0 of the pristine and the doped fibre: the paper's
   Table 1 by default, or mdparams' analysis of the user's LAMMPS runs
   (``--md-pristine DIR --md-doped DIR``; LJ runs need ``--lj SIGMA EPSILON MASS``).
2. ``calibration``: PMB constants from (K, G0) and the horizon. With an MD curve the
   horizon is calibrated so that the PD fibre's peak strength equals the MD fibre's
   (:func:`pdnet.bridge.calibrate_horizon`) and the PD strain scale factor is
   reported; Table 1 has no MD curve, so the paper's calibrated 60 um is used (and said).
3. ``networks``: aligned and random networks, untreated and doped, loaded intact,
   with a mode-I crack and with an inclined crack (12 runs; HDF5 run files).
4. ``report``: ``summary.md`` / ``summary.html`` (the table with units), ``results.json``
   (every number), figures, and the time each stage took.

Under ``model="fibres"`` the ``parameters`` stage also carries the fibre's strength sigma_f
(mdparams' peak stress of an MD run; Table 1 has none, see :data:`pdnet.paper.data.FIBRE_STRENGTH`),
the ``fibres`` stage derives each fibre's truss constants and the ``networks`` stage pulls the
four Table-2 mats (aligned / random x pristine / doped) intact, with a mode-I and with an
inclined crack.
"""
from __future__ import annotations

import fcntl
import hashlib
import json
import math
import os
import signal
import threading
import time
import warnings
from pathlib import Path

import numpy as np

from .. import bridge
from ..protocols import fibre_test
from .data import DENSITY, FIBRE, FIBRES_PER_PAIR, HORIZON as PAPER_HORIZON, TABLE1
from .report import _jsonable

STAGES = ("parameters", "calibration", "networks", "report")
#: the stages of each mat model
MODEL_STAGES = {"paper": STAGES, "fibres": ("parameters", "fibres", "networks", "report")}
MATERIALS = ("pristine", "doped")
ORIENTATIONS = ("aligned", "random")
RUNS = ("intact", "mode1", "mixed")
#: network sizes: quick keeps the paper's geometry (500 x 500 x 5 um, delta = 60 um, 2a = 200 um)
#: with fewer, thicker fibres (the same solid volume); full is the paper's 150 fibres per face pair
MODES = {"quick": {"fibres": 10, "t_end": 2e-6}, "full": {"fibres": FIBRES_PER_PAIR, "t_end": 2e-6}}


class PipelineError(ValueError):
    """A pipeline input that cannot be used (the message says which)."""


class PipelineStopped(KeyboardInterrupt):
    """SIGINT or SIGTERM stopped the pipeline in ``stage``; the stages before it are kept.

    Attributes: ``signal`` (``"SIGINT"`` or ``"SIGTERM"``), ``stage``, ``done`` (the stages whose
    results are in the folder), ``status`` (the conventional exit status, 128 + the signal number).
    """

    def __init__(self, signame: str, stage: str | None, done: list):
        self.signal, self.stage, self.done = signame, stage, list(done)
        self.status = 128 + int(getattr(signal, signame, signal.SIGINT))
        where = f"in stage {stage!r}" if stage else "between stages"
        kept = f"finished stages kept: {', '.join(done)}" if done else "no stage had finished"
        super().__init__(f"stopped by {signame} {where}; {kept}; the same command continues from "
                         + (repr(stage) if stage else "the next stage"))


def _check_int(name: str, value, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < minimum:
        raise PipelineError(f"{name} must be an integer >= {minimum}, got {value!r}")
    return int(value)


def _check_positive(name: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not (math.isfinite(value) and value > 0):
        raise PipelineError(f"{name} must be a finite number > 0, got {value!r}")
    return float(value)


class _StopOnSignal:
    """While a pipeline runs (main thread only), SIGINT and SIGTERM raise :class:`KeyboardInterrupt`
    naming the signal, wherever the pipeline is: set-up, a stage's own work, or between two runs
    (during a run the engine's own handler stops the run at its next step and raises the same;
    a signal it received after the run's last stop is passed on here)."""

    def __init__(self):
        self._old = {}

    def _handle(self, signum, frame):
        raise KeyboardInterrupt(f"{signal.Signals(signum).name} received")

    def __enter__(self):
        if threading.current_thread() is threading.main_thread():
            for sig in (signal.SIGINT, signal.SIGTERM):
                self._old[sig] = signal.signal(sig, self._handle)
        return self

    def __exit__(self, *exc):
        for sig, old in self._old.items():
            signal.signal(sig, old)
        self._old = {}
        return False


def _signal_name(exc: KeyboardInterrupt) -> str:
    """The signal a KeyboardInterrupt came from (its message starts with the name; Ctrl-C: SIGINT)."""
    text = str(exc.args[0]) if exc.args else ""
    return "SIGTERM" if text.startswith("SIGTERM") else "SIGINT"


def _md_dumps(d: Path) -> list:
    """The dumps in an MD run folder (``*.lammpstrj``, ``dump.*``, ``*.dump*``), sorted."""
    return sorted(set(d.glob("*.lammpstrj")) | set(d.glob("dump.*")) | set(d.glob("*.dump*")))


def _hash(obj) -> str:
    return hashlib.sha256(json.dumps(obj, sort_keys=True, default=str).encode()).hexdigest()[:16]


class Pipeline:
    """The staged pipeline writing into ``out`` (see the module docstring)."""

    def __init__(self, out, *, mode="quick", md=None, lj_scales=None, md_types=None, seed=1, fibres=None,
                 model="fibres", log=print, overwrite=False, mat_scale=None, diameter=None):
        from . import fibres as fibre_model
        if mode not in MODES:
            raise PipelineError(f"mode must be one of {sorted(MODES)}, got {mode!r}")
        if model not in MODEL_STAGES:
            raise PipelineError(f"model must be one of {', '.join(MODEL_STAGES)}, got {model!r}")
        if model == "fibres" and fibres is not None:
            raise PipelineError("--fibres (fibres per face pair) belongs to --model paper; the fibre-resolved "
                                "mats are set by their solid volume fraction and fibre diameter")
        # every argument is checked here, before any stage runs
        seed = _check_int("seed", seed, 0)
        if fibres is not None:
            fibres = _check_int("fibres", fibres, 1)
        if lj_scales is not None:
            if not md:
                raise PipelineError("lj_scales are the LJ units of the MD runs: they go with md (the paper's "
                                    "Table 1 values are SI)")
            if isinstance(lj_scales, (str, bytes)) or len(lj_scales) != 3:
                raise PipelineError(f"lj_scales must be (sigma [m], epsilon [J], mass [kg]), got {lj_scales!r}")
            lj_scales = tuple(_check_positive(f"lj_scales {n}", v) for n, v in zip(("sigma", "epsilon", "mass"),
                                                                                  lj_scales))
        if md_types is not None:
            if not md:
                raise PipelineError("md_types select atoms of the MD runs: they go with md")
            md_types = [_check_int("md_types", t, 1) for t in md_types]
        if md:
            if set(md) != set(MATERIALS):
                raise PipelineError(f"md must give the folders of both {' and '.join(MATERIALS)} runs, got {sorted(md)}")
            for m, d in md.items():
                if not Path(d).is_dir():
                    raise PipelineError(f"md {m}: {d} is not a folder")
                if not (Path(d) / "log.lammps").is_file() or not _md_dumps(Path(d)):
                    raise PipelineError(f"--md-{m} {d}: needs log.lammps and a dump (*.lammpstrj, dump.*)")
        self.stages = MODEL_STAGES[model]
        fm = fibre_model.MODES[mode]
        self.mat_scale = _check_positive("mat_scale", mat_scale if mat_scale is not None else fm["scale"])
        self.diameter = _check_positive("diameter", diameter if diameter is not None else fm["diameter"])
        self.out = Path(out)
        self.mode = mode
        self.md = md            # {"pristine": dir, "doped": dir} or None
        self.lj_scales = lj_scales
        self.md_types = md_types
        self.seed = seed
        self.fibres = fibres if fibres is not None else MODES[mode]["fibres"]
        self.t_end = MODES[mode]["t_end"]
        self.model = model
        self.log = log
        self.overwrite = overwrite
        if self.out.exists() and not self.out.is_dir():
            raise PipelineError(f"{self.out}: is a file; give a folder for the report")
        if (self.out.is_dir() and not (self.out / "stages").is_dir() and any(self.out.iterdir())
                and not overwrite):
            raise PipelineError(f"{self.out}: exists and is not a pdnet paper report (no stages/); give "
                                "--overwrite to write the report into it, or choose another -o")
        (self.out / "stages").mkdir(parents=True, exist_ok=True)
        (self.out / "runs").mkdir(exist_ok=True)
        (self.out / "figures").mkdir(exist_ok=True)

    # ---- stage bookkeeping ------------------------------------------------------------
    def _path(self, stage):
        return self.out / "stages" / f"{stage}.json"

    def load(self, stage):
        p = self._path(stage)
        if not p.exists():
            raise PipelineError(f"stage {stage!r} has no output yet ({p}); run the stages before it")
        return json.loads(p.read_text())

    def _inputs(self, stage):
        if stage == "parameters":
            md = None
            if self.md:
                md = {}
                for k, d in self.md.items():
                    files = sorted(str(p) for p in Path(d).iterdir() if p.is_file())
                    md[k] = {f: os.path.getmtime(f) for f in files}
            inputs = {"md": md, "lj": self.lj_scales, "types": self.md_types}
            if self.model != "paper":
                inputs["model"] = self.model
            return inputs
        prev = self.stages[self.stages.index(stage) - 1]
        base = {"upstream": self.load(prev)["hash"]}
        if stage == "fibres":
            base.update(diameter=self.diameter)
        if stage == "networks" and self.model == "fibres":
            from .fibres import PHI
            base.update(seed=self.seed, scale=self.mat_scale, diameter=self.diameter, phi=PHI, model=self.model)
        elif stage == "networks":
            base.update(fibres=self.fibres, seed=self.seed, t_end=self.t_end, model=self.model)
        return base

    def run(self, from_stage=None, until=None):
        """Run the stages (up to ``until``), reusing the finished ones whose inputs did not change.

        A stage whose earlier result in the folder came from other inputs is recomputed only with
        ``overwrite`` or from ``from_stage`` on (else :class:`PipelineError`, before any work); a
        second pipeline on the same folder is refused while one runs (lock ``stages/lock``).
        Returns {stage: {"wall_time": s, "reused": bool}}.
        """
        for name, val in (("--from", from_stage), ("until", until)):
            if val is not None and val not in self.stages:
                raise PipelineError(f"{name} must be one of {', '.join(self.stages)} (model {self.model!r}), "
                                    f"got {val!r}")
        last = self.stages.index(until) if until else len(self.stages) - 1
        lock = self.out / "stages" / "lock"
        fd = os.open(lock, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                raise PipelineError(f"{self.out}: another pdnet paper is writing this report "
                                    f"(lock {lock} is held)") from None
            self._check_replace(from_stage, last)
            self._current = None
            try:
                with _StopOnSignal():
                    return self._run(from_stage, last)
            except KeyboardInterrupt as e:
                if isinstance(e, PipelineStopped):
                    raise
                done = [st for st in self.stages if self._path(st).exists()]
                raise PipelineStopped(_signal_name(e), self._current, done) from None
        finally:
            os.close(fd)

    def _check_replace(self, from_stage, last):
        """Refuse, unless ``overwrite``, to recompute a stage whose earlier result (of other
        inputs) is in the folder. Stages whose inputs did not change are reused, stages that
        never finished are run, and ``--from STAGE`` asks for its stages to be recomputed."""
        first = None
        for stage in self.stages[:last + 1]:
            p = self._path(stage)
            if stage == from_stage or not p.exists() or \
                    json.loads(p.read_text()).get("inputs_hash") != _hash(self._inputs(stage)):
                first = stage
                break
        if first is None or first == from_stage or self.overwrite:
            return
        done = [s for s in self.stages[self.stages.index(first):last + 1] if self._path(s).exists()]
        if done:
            raise PipelineError(f"{self.out}: holds a report made from other inputs (its stage {first!r} "
                                f"would be recomputed, replacing {', '.join(done)}); give --overwrite to "
                                "replace it, or choose another -o")

    def _run(self, from_stage, last):
        forced = False
        times = {}
        for stage in self.stages[:last + 1]:
            forced = forced or stage == from_stage
            inputs = self._inputs(stage)
            h = _hash(inputs)
            p = self._path(stage)
            if not forced and p.exists():
                done = json.loads(p.read_text())
                if done.get("inputs_hash") == h:
                    self.log(f"[{stage}] reused ({p})")
                    times[stage] = {"wall_time": done["wall_time"], "reused": True}
                    continue
            forced = True          # a stage that ran invalidates every later stage
            self._current = stage
            if p.exists():
                p.unlink()         # its old result is not this stage's: a stop now must not leave it
            self.log(f"[{stage}] running")
            t0 = time.perf_counter()
            result = getattr(self, f"_stage_{stage}")()
            wall = time.perf_counter() - t0
            record = {"stage": stage, "inputs_hash": h, "wall_time": wall, "result": _jsonable(result)}
            record["hash"] = _hash(record["result"])
            tmp = p.with_suffix(".json.part")      # written whole, then renamed: a stop leaves no half record
            tmp.write_text(json.dumps(record, indent=1))
            os.replace(tmp, p)
            self._current = None
            times[stage] = {"wall_time": wall, "reused": False}
            self.log(f"[{stage}] done in {wall:.3g} s")
        return times

    # ---- 1. parameters ----------------------------------------------------------------
    def _stage_parameters(self):
        from ..units import parse_quantity
        out = {}
        if not self.md:
            for m in MATERIALS:
                t = TABLE1[m]
                out[m] = {"source": "paper Table 1 (no MD curve)",
                          "E": parse_quantity(t["E"], "E", "pressure"), "nu": t["nu"],
                          "K": parse_quantity(t["K"], "K", "pressure"),
                          "G0": parse_quantity(t["G0"], "G0", "energy per area"), "md_curve": None}
                if self.model == "fibres":
                    from .fibres import strength_of
                    sf, sfu, src = strength_of(m, None)
                    out[m].update(sigma_f=sf, sigma_f_uncertainty=sfu, sigma_f_source=src)
            return out
        import mdparams
        for m in MATERIALS:
            d = Path(self.md[m])
            log = d / "log.lammps"
            dumps = _md_dumps(d)
            if not log.exists() or not dumps:
                raise PipelineError(f"--md-{m} {d}: needs log.lammps and a dump (*.lammpstrj, dump.*)")
            try:
                a = mdparams.analyze_run(log, dumps[0], types=self.md_types, lj_scales=self.lj_scales)
            except mdparams.MDParamsError as e:
                raise PipelineError(str(e)) from None
            if a.units.reduced:
                raise PipelineError(f"--md-{m} {d}: the run is in LJ units; give --lj-scales SIGMA EPSILON MASS "
                                    "(the PD constants depend on them)")
            p = a.parameters
            from ..units import to_si
            vals = {}
            for k in ("E", "K", "G0"):
                q = getattr(p, k)
                if q.value is None:
                    raise PipelineError(f"--md-{m} {d}: {k} is not defined ({q}); {p.details.get('notes', '')}")
                dim = "energy per area" if k == "G0" else "pressure"
                vals[k] = to_si(q.value, q.unit, dim)
                vals[k + "_uncertainty"] = to_si(q.uncertainty, q.unit, dim) if q.uncertainty is not None else None
            # the MD force is noisy (thermal): the peak is that of the force averaged over +-1 % strain
            # (mdparams' smoothing width for its initiation criterion); the peak strength is the
            # equally averaged stress F / (pi R_eff^2) there (after the peak the fibre necks, so the
            # stress can keep rising while the force falls)
            eps = np.asarray(a.series.strain)
            win = [np.abs(eps - e) <= 0.01 for e in eps]
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)     # rows without R_eff give NaN
                f_s = np.array([np.nanmean(a.series.force[w]) for w in win])
                k_pk = int(np.nanargmax(f_s))
                smooth = np.array([np.nanmean(a.stress[w]) for w in win])
            np.savez(self.out / "stages" / f"md_{m}.npz", strain=a.series.strain, stress=a.stress,
                     force=a.series.force)
            out[m] = {"source": f"mdparams on {log} and {dumps[0]}", **vals, "nu": p.nu.value,
                      "nu_uncertainty": p.nu.uncertainty, "units": p.units,
                      "lj_scales": self.lj_scales, "md_curve": f"md_{m}.npz",
                      "md_peak_stress": float(smooth[k_pk]), "md_strain_at_peak": float(eps[k_pk]),
                      "md_peak_force": float(f_s[k_pk]),
                      "md_peak_note": "at the peak of the force averaged over +-1 % strain",
                      "parameters_json": json.loads(p.to_json())}
            if self.model == "fibres":
                q = p.peak_stress
                if q.value is None:
                    raise PipelineError(f"--md-{m} {d}: the fibre's peak stress is not defined ({q}); the fibre "
                                        "model needs it as the fibre's strength")
                out[m].update(sigma_f=to_si(q.value, q.unit, "pressure"),
                              sigma_f_uncertainty=to_si(q.uncertainty, q.unit, "pressure")
                              if q.uncertainty is not None else None,
                              sigma_f_source=f"mdparams' peak stress of {log}")
        return out

    # ---- 2. bridge + calibration ------------------------------------------------------------
    def _stage_calibration(self):
        params = self.load("parameters")["result"]
        out = {}
        for m in MATERIALS:
            p = params[m]
            notes = []
            with warnings.catch_warnings(record=True) as w:
                warnings.simplefilter("always")
                bridge.pmb_constants(K=p["K"], E=p["E"], nu=p["nu"], G0=p["G0"], horizon=PAPER_HORIZON,
                                     density=DENSITY)
            notes += [str(x.message) for x in w]
            horizon, trials, err, calibrated = PAPER_HORIZON, [], None, False
            if p.get("md_curve"):
                target = p["md_peak_stress"]
                bracket = (2 * FIBRE["spacing"], 0.25 * FIBRE["length"])      # m = 2 .. a quarter of the fibre
                try:
                    cal = bridge.calibrate_horizon(K=p["K"], G0=p["G0"], density=DENSITY, target_strength=target,
                                                   bracket=bracket, fibre=FIBRE)
                    horizon, trials, err, calibrated = cal.horizon, cal.trials, cal.rel_error, True
                    notes.append(f"horizon calibrated against the MD peak strength {target / 1e6:.4g} MPa "
                                 f"to {err:+.1e} in {len(trials)} PD runs")
                except bridge.BracketError as e:
                    why = ("the PD line fibre's strength falls with the horizon, so no horizon on the "
                           f"{FIBRE['spacing'] * 1e6:.0f} um grid (delta >= 2 dx) reaches it" if e.target > e.strength_lo
                           else "a longer fibre or a coarser grid would be needed to go below it")
                    notes.append(f"NOT CALIBRATED: the MD peak strength {target / 1e6:.4g} MPa is outside the PD fibre's "
                                 f"{min(e.strength_lo, e.strength_hi) / 1e6:.4g}-{max(e.strength_lo, e.strength_hi) / 1e6:.4g} MPa "
                                 f"over horizons {e.lo * 1e6:.0f}-{e.hi * 1e6:.0f} um: {why}. The paper's "
                                 f"{PAPER_HORIZON * 1e6:.0f} um horizon is used instead (docs/pipeline.md)")
                except (ValueError, RuntimeError) as e:
                    notes.append(f"NOT CALIBRATED: {e}. The paper's {PAPER_HORIZON * 1e6:.0f} um horizon is used instead")
            else:
                notes.append("no MD curve (the paper's Table 1 values): the paper's calibrated horizon 60 um is used")
            mat = bridge.pmb_constants(K=p["K"], G0=p["G0"], horizon=horizon, density=DENSITY, warn=False)
            fib = fibre_test(mat, **FIBRE)
            np.savez(self.out / "stages" / f"pd_fibre_{m}.npz", strain=fib["strain"], force=fib["force"],
                     area=FIBRE["spacing"] ** 2)
            row = {"horizon": horizon, "calibrated": calibrated, "c": mat.c, "s00": mat.s00, "alpha": mat.alpha, "density": DENSITY,
                   "c_micro": mat.c / 1e27, "trials": trials, "calibration_error": err,
                   "pd_peak_force": fib["peak_force"], "pd_strength": fib["strength"],
                   "pd_strain_at_peak": fib["strain_at_peak"], "notes": notes}
            if p.get("md_curve"):
                row["strain_scale"] = bridge.strain_scale(p["md_strain_at_peak"], fib["strain_at_peak"])
            out[m] = row
            self.log(f"  {m}: horizon {horizon * 1e6:.3f} um, c {mat.c / 1e27:.5g} pg/(us^2 um^5), "
                     f"s00 {mat.s00:.5f}, PD fibre strength {fib['strength'] / 1e6:.4g} MPa")
            for n in notes:
                if n.startswith("NOT CALIBRATED"):
                    self.log(f"  {m}: {n}")
        return out

    # ---- 2'. fibres (model "fibres"): each fibre's truss constants ---------------------------------
    def _stage_fibres(self):
        from .fibres import fibre_properties, lattice_constants
        params = self.load("parameters")["result"]
        out = {}
        for m in MATERIALS:
            f = fibre_properties(params[m])
            out[m] = {"E": f.E, "sigma_f": f.strength, "G0": f.G0, "density": f.density, "source": f.source,
                      **lattice_constants(f, self.diameter)}
            c = out[m]
            self.log(f"  {m}: E_f {f.E / 1e9:.4g} GPa, sigma_f {f.strength / 1e6:.4g} MPa, G0 {f.G0:.4g} J/m^2, "
                     f"d_f {self.diameter * 1e6:.3g} um, h {c['spacing'] * 1e6:.3g} um, "
                     f"a break dissipates {c['G_break_over_G0']:.3g} x G0 A")
        return out

    # ---- 3. networks --------------------------------------------------------------------------
    def _stage_networks(self):
        if self.model == "fibres":
            return self._stage_fibre_networks()
        from .. import PMB
        from .table import run_case
        cal = self.load("calibration")["result"]
        rows = []
        for o in ORIENTATIONS:
            for m in MATERIALS:
                c = cal[m]
                mat = PMB(c["c"], c["horizon"], c["s00"], alpha=c["alpha"], density=c["density"])
                for r in RUNS:
                    row, _ = run_case(o, mat, r, fibres=self.fibres, seed=self.seed, t_end=self.t_end,
                                      out=str(self.out / "runs"), label=m, model=self.model,
                                      log=lambda s: self.log(s))
                    rows.append(row)
        return {"rows": rows, "fibres": self.fibres, "seed": self.seed, "model": self.model}

    def _stage_fibre_networks(self):
        from .fibres import PHI, Geometry, fibre_properties, run_case
        params = self.load("parameters")["result"]
        geo = Geometry(self.mat_scale)
        rows = []
        for o in ORIENTATIONS:
            for m in MATERIALS:
                f = fibre_properties(params[m])
                for r in RUNS:
                    rows.append(run_case(o, f, r, label=m, geometry=geo, diameter=self.diameter, phi=PHI,
                                         seed=self.seed, out=str(self.out / "runs"), log=lambda s: self.log(s)))
        return {"rows": rows, "seed": self.seed, "model": self.model, "scale": self.mat_scale,
                "diameter": self.diameter, "phi": PHI, "size": list(geo.size), "crack_length": geo.crack_length,
                "strip": geo.strip}

    # ---- 4. report ----------------------------------------------------------------------------
    def _stage_report(self):
        from .fibre_report import build_fibres
        from .report import build
        times = {st: {"wall_time": self.load(st)["wall_time"]} for st in self.stages[:-1]}
        if self.model == "fibres":
            res = build_fibres(self.out, params=self.load("parameters")["result"], fib=self.load("fibres")["result"],
                               net=self.load("networks")["result"], mode=self.mode, seed=self.seed,
                               stage_times=times, command=self.command())
            return {"table": res["table"], "figures": res["figures"]}
        res = build(self.out, params=self.load("parameters")["result"], cal=self.load("calibration")["result"],
                    net=self.load("networks")["result"], mode=self.mode, seed=self.seed, fibres=self.fibres,
                    stage_times=times, command=self.command(), model=self.model)
        return {"table": res["table"], "figures": res["figures"]}

    def command(self) -> str:
        """The command line that reproduces this report."""
        cmd = ["pdnet paper", "-o", str(self.out), f"--{self.mode}"]
        if self.model != "fibres":
            cmd += ["--model", self.model]
        if self.model == "paper" and self.fibres != MODES[self.mode]["fibres"]:
            cmd += ["--fibres", str(self.fibres)]
        if self.seed != 1:
            cmd += ["--seed", str(self.seed)]
        if self.md:
            cmd += ["--md-pristine", str(self.md["pristine"]), "--md-doped", str(self.md["doped"])]
        if self.md_types:
            cmd += ["--md-types", ",".join(str(t) for t in self.md_types)]
        if self.lj_scales:
            cmd += ["--lj-scales", f"'{self.lj_scales[0]:.6g} m'", f"'{self.lj_scales[1]:.6g} J'", f"'{self.lj_scales[2]:.6g} kg'"]
        return " ".join(cmd)
