"""``pdnet paper``: the paper's whole chain, MD fibre -> PD constants -> networks -> report.

Stages (each reads its inputs from and writes its outputs to files under
``OUT/stages/``, so each can be re-run alone with ``--from STAGE``; a stage
whose inputs did not change since its last run is reused, not recomputed):

1. ``parameters``: E, nu, K, G0 of the pristine and the doped fibre: the paper's
   Table 1 by default, or mdparams' analysis of the user's LAMMPS runs
   (``--md-pristine DIR --md-doped DIR``; LJ runs need ``--lj-sigma/--lj-epsilon/--lj-mass``).
2. ``calibration``: PMB constants from (K, G0) and the horizon. With an MD curve the
   horizon is calibrated so that the PD fibre's peak strength equals the MD fibre's
   (:func:`pdnet.bridge.calibrate_horizon`) and the PD strain scale factor is
   reported; Table 1 has no MD curve, so the paper's calibrated 60 um is used (and said).
3. ``networks``: aligned and random networks, untreated and doped, loaded intact,
   with a mode-I crack and with an inclined crack (12 runs; HDF5 run files).
4. ``report``: ``summary.md`` / ``summary.html`` (the table with units), ``results.json``
   (every number), figures, and the time each stage took.
"""
from __future__ import annotations

import hashlib
import html
import json
import math
import os
import time
import warnings
from pathlib import Path

import numpy as np

from .. import bridge
from .data import BETA, CRACK_LENGTH, DENSITY, FIBRE, HORIZON as PAPER_HORIZON, SIZE, TABLE1, TABLE2, TABLE2_MATERIAL

STAGES = ("parameters", "calibration", "networks", "report")
MATERIALS = ("pristine", "doped")
ORIENTATIONS = ("aligned", "random")
RUNS = ("intact", "mode1", "mixed")
#: network sizes: quick keeps the paper's geometry (500 x 500 x 5 um, delta = 60 um, 2a = 200 um)
#: with fewer, thicker fibres (the same solid volume); full is the paper's 150 fibres per face pair
MODES = {"quick": {"fibres": 10, "t_end": 2e-6}, "full": {"fibres": 150, "t_end": 2e-6}}


class PipelineError(ValueError):
    """A pipeline input that cannot be used (the message says which)."""


def _hash(obj) -> str:
    return hashlib.sha256(json.dumps(obj, sort_keys=True, default=str).encode()).hexdigest()[:16]


def _jsonable(x):
    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return _jsonable(x.tolist())
    if isinstance(x, (np.floating, float)):
        return float(x) if math.isfinite(x) else None
    if isinstance(x, (np.integer,)):
        return int(x)
    return x


class Pipeline:
    """The staged pipeline writing into ``out`` (see the module docstring)."""

    def __init__(self, out, *, mode="quick", md=None, lj_scales=None, md_types=None, seed=1, fibres=None,
                 log=print):
        if mode not in MODES:
            raise PipelineError(f"mode must be one of {sorted(MODES)}, got {mode!r}")
        self.out = Path(out)
        self.mode = mode
        self.md = md            # {"pristine": dir, "doped": dir} or None
        self.lj_scales = lj_scales
        self.md_types = md_types
        self.seed = seed
        self.fibres = fibres or MODES[mode]["fibres"]
        self.t_end = MODES[mode]["t_end"]
        self.log = log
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
            return {"md": md, "lj": self.lj_scales, "types": self.md_types}
        prev = STAGES[STAGES.index(stage) - 1]
        base = {"upstream": self.load(prev)["hash"]}
        if stage == "networks":
            base.update(fibres=self.fibres, seed=self.seed, t_end=self.t_end)
        return base

    def run(self, from_stage=None, until=None):
        """Run the stages (up to ``until``), reusing the finished ones whose inputs did not change.

        Returns {stage: {"wall_time": s, "reused": bool}}.
        """
        for name, val in (("--from", from_stage), ("until", until)):
            if val is not None and val not in STAGES:
                raise PipelineError(f"{name} must be one of {', '.join(STAGES)}, got {val!r}")
        forced = False
        times = {}
        last = STAGES.index(until) if until else len(STAGES) - 1
        for stage in STAGES[:last + 1]:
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
            self.log(f"[{stage}] running")
            t0 = time.perf_counter()
            result = getattr(self, f"_stage_{stage}")()
            wall = time.perf_counter() - t0
            record = {"stage": stage, "inputs_hash": h, "wall_time": wall, "result": _jsonable(result)}
            record["hash"] = _hash(record["result"])
            p.write_text(json.dumps(record, indent=1))
            times[stage] = {"wall_time": wall, "reused": False}
            self.log(f"[{stage}] done in {wall:.1f} s")
        return times

    # ---- 1. parameters ----------------------------------------------------------------
    def _stage_parameters(self):
        from ..units import parse_quantity
        out = {}
        if not self.md:
            for m in MATERIALS:
                t = TABLE1[m]
                out[m] = {"source": "paper Table 1 (no MD curve)",
                          "E": parse_quantity(t["E"]), "nu": t["nu"], "K": parse_quantity(t["K"]),
                          "G0": parse_quantity(t["G0"]), "md_curve": None}
            return out
        import mdparams
        for m in MATERIALS:
            d = Path(self.md[m])
            log = d / "log.lammps"
            dumps = sorted(list(d.glob("*.lammpstrj")) + list(d.glob("dump.*")) + list(d.glob("*.dump*")))
            if not log.exists() or not dumps:
                raise PipelineError(f"--md-{m} {d}: needs log.lammps and a dump (*.lammpstrj, dump.*)")
            try:
                a = mdparams.analyze_run(log, dumps[0], types=self.md_types, lj_scales=self.lj_scales)
            except mdparams.MDParamsError as e:
                raise PipelineError(str(e)) from None
            if a.units.reduced:
                raise PipelineError(f"--md-{m} {d}: the run is in LJ units; give --lj-sigma, --lj-epsilon and "
                                    "--lj-mass (the PD constants depend on them)")
            p = a.parameters
            from ..units import to_si
            vals = {}
            for k in ("E", "K", "G0"):
                q = getattr(p, k)
                if q.value is None:
                    raise PipelineError(f"--md-{m} {d}: {k} is not defined ({q}); {p.details.get('notes', '')}")
                vals[k] = to_si(q.value, q.unit)
                vals[k + "_uncertainty"] = to_si(q.uncertainty, q.unit) if q.uncertainty is not None else None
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
                except (ValueError, RuntimeError) as e:
                    notes.append(f"NOT CALIBRATED: {e}. The PD line fibre cannot reach the MD strength with a "
                                 f"horizon of {bracket[0] * 1e6:.0f}-{bracket[1] * 1e6:.0f} um on the "
                                 "5 um grid (see docs/pipeline.md); the paper's 60 um is used instead")
            else:
                notes.append("no MD curve (the paper's Table 1 values): the paper's calibrated horizon 60 um is used")
            mat = bridge.pmb_constants(K=p["K"], G0=p["G0"], horizon=horizon, density=DENSITY, warn=False)
            fib = bridge.fibre_test(mat, **FIBRE)
            np.savez(self.out / "stages" / f"pd_fibre_{m}.npz", strain=fib["strain"], force=fib["force"])
            row = {"horizon": horizon, "calibrated": calibrated, "c": mat.c, "s00": mat.s00, "alpha": mat.alpha, "density": DENSITY,
                   "c_micro": mat.c / 1e27, "trials": trials, "calibration_error": err,
                   "pd_peak_force": fib["peak_force"], "pd_strength": fib["strength"],
                   "pd_strain_at_peak": fib["strain_at_peak"], "notes": notes}
            if p.get("md_curve"):
                row["strain_scale"] = bridge.strain_scale(p["md_strain_at_peak"], fib["strain_at_peak"])
            out[m] = row
            self.log(f"  {m}: horizon {horizon * 1e6:.3f} um, c {mat.c / 1e27:.5g} pg/(us^2 um^5), "
                     f"s00 {mat.s00:.5f}, PD fibre strength {fib['strength'] / 1e6:.4g} MPa")
        return out

    # ---- 3. networks --------------------------------------------------------------------------
    def _stage_networks(self):
        from .. import PMB
        from .table import run_case
        cal = self.load("calibration")["result"]
        rows = []
        for o in ORIENTATIONS:
            for m in MATERIALS:
                c = cal[m]
                mat = PMB(c["c"], c["horizon"], c["s00"], alpha=c["alpha"], density=c["density"])
                for r in RUNS:
                    row, res = run_case(o, mat, r, fibres=self.fibres, seed=self.seed, t_end=self.t_end,
                                        log=lambda s: self.log(s))
                    row["material"] = m
                    row["run_file"] = self._write_run(o, m, r, res, row)
                    rows.append(row)
        return {"rows": rows, "fibres": self.fibres, "seed": self.seed}

    def _write_run(self, o, m, r, res, row):
        import h5py
        path = self.out / "runs" / f"{o}_{m}_{r}.h5"
        with h5py.File(path, "w") as f:
            f.attrs["schema"] = "pdnet-tensile-test"
            f.attrs["case"] = f"{o} {m} {r}"
            for k, v in row.items():
                if isinstance(v, (int, float, str)) and not isinstance(v, bool):
                    f.attrs[k] = v
            for name, arr, unit in (("time", res.curve.time, "s"), ("strain", res.curve.strain, "1"),
                                    ("stress", res.curve.stress, "Pa"), ("snapshot_times", res.snapshot_times, "s"),
                                    ("damage", res.snapshots, "1"), ("positions", res.positions, "m")):
                d = f.create_dataset(name, data=arr, compression="gzip")
                d.attrs["units"] = unit
        return str(path.relative_to(self.out))

    # ---- 4. report ----------------------------------------------------------------------------
    def _stage_report(self):
        from ..analysis import mts_angle_for_crack
        from .table import derive
        params = self.load("parameters")["result"]
        cal = self.load("calibration")["result"]
        net = self.load("networks")["result"]
        rows = {(r["orientation"], r["material"], r["run"]): r for r in net["rows"]}
        table = []
        for o in ORIENTATIONS:
            for m in MATERIALS:
                # the paper-table's own derivation: E, strength, K_IC (Eq. 24), K_IIC (Eq. 25)
                d = {"case": f"{o} {m}", **derive(rows, o, m)}
                d["K_IIC"] = d.get("K_IIC_paper_F")         # the paper's F_I, F_II
                d["paper"] = TABLE2[(o, TABLE2_MATERIAL[m])]
                table.append(d)
        figs = self._figures(rows, cal, params)
        times = {s: self.load(s)["wall_time"] for s in STAGES[:-1]}
        results = {"mode": self.mode, "fibres": self.fibres, "seed": self.seed, "parameters": params,
                   "calibration": cal, "table": table, "mts_theta0": abs(mts_angle_for_crack(BETA)),
                   "stage_wall_time": times, "figures": figs, "runs": [r["run_file"] for r in net["rows"]]}
        (self.out / "results.json").write_text(json.dumps(_jsonable(results), indent=1))
        md = self._markdown(results)
        (self.out / "summary.md").write_text(md)
        (self.out / "summary.html").write_text(_html(md))
        return {"table": table, "figures": figs}

    def _figures(self, rows, cal, params):
        from ..analysis.figures import stress_strain_figure, damage_stages_figure, crack_angle_figure
        from ..analysis import mts_angle_for_crack
        import h5py
        figs = []
        curves = {}
        for o in ORIENTATIONS:
            for m in MATERIALS:
                with h5py.File(self.out / rows[(o, m, "intact")]["run_file"], "r") as f:
                    curves[f"{o} {m}"] = (f["strain"][:], f["stress"][:])
        figs.append(stress_strain_figure(curves, str(self.out / "figures" / "stress_strain.png"),
                                         title="intact networks (paper Fig. 13)"))
        for o in ORIENTATIONS:
            with h5py.File(self.out / rows[(o, "pristine", "mixed")]["run_file"], "r") as f:
                e, s, snaps, st, x = (f[k][:] for k in ("strain", "stress", "damage", "snapshot_times", "positions"))
                t = f["time"][:]
            k = int(np.argmax(s))
            picks = [int(np.flatnonzero(s[:k + 1] >= 0.5 * s[k])[0]), k]
            after = np.flatnonzero(s[k:] <= 0.5 * s[k])
            picks += [k + int(after[0]) if after.size else len(s) - 1, len(s) - 1]
            idx = [int(np.argmin(np.abs(st - t[p]))) for p in picks]
            figs.append(damage_stages_figure(x, [snaps[i] for i in idx], ["linear", "peak", "propagation", "severe"],
                                             str(self.out / "figures" / f"damage_{o}_mixed.png"), curve=(e, s),
                                             marks=[(e[p], s[p]) for p in picks],
                                             title=f"{o} pristine, inclined crack (paper Figs. 14-16)"))
            row = rows[(o, "pristine", "mixed")]
            from ..scenes import centre_crack
            crack = centre_crack(SIZE, CRACK_LENGTH, BETA)
            figs.append(crack_angle_figure(x, snaps[idx[2]], crack, row.get("theta0"), abs(mts_angle_for_crack(BETA)),
                                           str(self.out / "figures" / f"crack_angle_{o}.png"),
                                           title=f"{o} pristine (paper Fig. 17)"))
        figs.append(self._calibration_figure(cal, params))
        return [str(Path(f).relative_to(self.out)) for f in figs]

    def _calibration_figure(self, cal, params):
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, ax = plt.subplots(figsize=(5, 3.6))
        for m in MATERIALS:
            pd = np.load(self.out / "stages" / f"pd_fibre_{m}.npz")
            scale = cal[m].get("strain_scale", 1.0)
            area = 25e-12
            ax.plot(pd["strain"] * scale * 100, pd["force"] / area / 1e6, label=f"PD {m}"
                    + (f" (strain x {scale:.3g})" if "strain_scale" in cal[m] else ""))
            if params[m].get("md_curve"):
                md = np.load(self.out / "stages" / params[m]["md_curve"])
                ax.plot(md["strain"] * 100, md["stress"] / 1e6, ".", ms=2, alpha=0.5, label=f"MD {m}")
        ax.set_xlabel("strain [%]")
        ax.set_ylabel("stress [MPa]")
        ax.set_title("single fibre after calibration (paper Fig. 8a)", fontsize=9)
        ax.legend(fontsize=7)
        fig.tight_layout()
        path = self.out / "figures" / "calibration_fibre.png"
        fig.savefig(path, dpi=120)
        plt.close(fig)
        return str(path)

    def _markdown(self, r):
        def f(v, scale=1.0, d=3):
            return "-" if v is None else f"{v / scale:.{d}f}"
        lines = ["# pdnet paper: from the MD nanofibre to fibrous networks", "",
                 f"Mode `{r['mode']}` ({r['fibres']} fibres per face pair; the paper: 150), random network seed "
                 f"{r['seed']}.", "", "## Fibre parameters", "",
                 "| fibre | source | E [GPa] | nu | K [GPa] | G0 [mJ/m^2] |", "|---|---|---|---|---|---|"]
        for m in MATERIALS:
            p = r["parameters"][m]
            lines.append(f"| {m} | {p['source']} | {f(p['E'], 1e9)} | {f(p['nu'], 1, 3)} | {f(p['K'], 1e9)} | "
                         f"{f(p['G0'], 1e-3, 1)} |")
        if any(r["parameters"][m].get("lj_scales") for m in MATERIALS):
            lines += ["", f"LJ scales used (sigma [m], epsilon [J], mass [kg]): {r['parameters']['pristine']['lj_scales']}. "
                      "**Every number below depends on these scales.**"]
        lines += ["", "## PD constants (bridge and horizon calibration)", "",
                  "| fibre | horizon [um] | c [pg/(us^2 um^5)] | s0 | PD fibre strength [MPa] | strain scale |",
                  "|---|---|---|---|---|---|"]
        for m in MATERIALS:
            c = r["calibration"][m]
            lines.append(f"| {m} | {f(c['horizon'], 1e-6, 3)} | {f(c['c'], 1e27, 4)} | {f(c['s00'], 1, 5)} | "
                         f"{f(c['pd_strength'], 1e6, 3)} | {f(c.get('strain_scale'), 1, 3)} |")
        for m in MATERIALS:
            for n in r["calibration"][m]["notes"]:
                lines.append(f"- {m}: {n}")
        lines += ["", "## Networks (paper Table 2)", "",
                  "| case | E [MPa] | strength [MPa] | K_IC [MPa m^0.5] | K_IIC [MPa m^0.5] | theta0 [deg] |",
                  "|---|---|---|---|---|---|"]
        for d in r["table"]:
            p = d["paper"]
            th = d.get("theta0")
            lines.append(f"| {d['case']} | {f(d['E'], 1e6, 0)} (paper {p['E'] / 1e6:.0f}) | "
                         f"{f(d['strength'], 1e6, 2)} ({p['strength'] / 1e6:.2f}) | {f(d['K_IC'], 1e6, 4)} "
                         f"({p['K_IC'] / 1e6:.4f}) | {f(d['K_IIC'], 1e6, 4)} ({p['K_IIC'] / 1e6:.4f}) | "
                         f"{'-' if th is None else f'{abs(th):.0f}'} ({p['theta0'] if p['theta0'] else '-'}) |")
        lines += ["", f"MTS crack extension angle of a homogeneous isotropic plate at beta = 60 deg: "
                  f"{r['mts_theta0']:.1f} deg. K_IIC uses the paper's F_I = 0.8456, F_II = 0.4497.", "",
                  "## Figures", ""] + [f"![{Path(p).stem}]({p})" for p in r["figures"]]
        lines += ["", "## Time per stage", "", "| stage | wall time [s] |", "|---|---|"]
        lines += [f"| {s} | {t:.1f} |" for s, t in r["stage_wall_time"].items()]
        lines += ["", "HDF5 runs: " + ", ".join(f"`{p}`" for p in r["runs"]), ""]
        return "\n".join(lines)


def _html(md: str) -> str:
    """A minimal Markdown -> HTML for the summary (tables, headings, lists, images, paragraphs)."""
    out = ["<!doctype html><meta charset='utf-8'><title>pdnet paper</title>",
           "<style>body{font-family:sans-serif;max-width:60em;margin:auto}table{border-collapse:collapse}"
           "td,th{border:1px solid #999;padding:2px 6px}img{max-width:100%}</style>"]
    rows = []

    def flush():
        if rows:
            out.append("<table>" + "".join(rows) + "</table>")
            rows.clear()
    for line in md.splitlines():
        if line.startswith("|"):
            cells = [c.strip() for c in line.strip("|").split("|")]
            if all(set(c) <= {"-"} for c in cells):
                continue
            tag = "th" if not rows else "td"
            rows.append("<tr>" + "".join(f"<{tag}>{html.escape(c)}</{tag}>" for c in cells) + "</tr>")
            continue
        flush()
        if line.startswith("#"):
            n = len(line) - len(line.lstrip("#"))
            out.append(f"<h{n}>{html.escape(line[n:].strip())}</h{n}>")
        elif line.startswith("!["):
            alt, src = line[2:].split("](")
            out.append(f"<p><img alt='{html.escape(alt)}' src='{html.escape(src.rstrip(')'))}'></p>")
        elif line.startswith("- "):
            out.append(f"<li>{html.escape(line[2:])}</li>")
        elif line.strip():
            out.append(f"<p>{html.escape(line)}</p>")
    flush()
    return "\n".join(out) + "\n"
