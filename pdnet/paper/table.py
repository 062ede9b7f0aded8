"""The paper's Table 2 columns from the four network cases: E, strength, K_IC, K_IIC, theta_0.

``python -m pdnet.paper.table --out results/`` (or ``pdnet paper-table``, or
``benchmarks/paper_table.py``) builds, for each case (aligned / random x untreated / Ag-doped,
the PMB constants of the paper's Table 2), the 500 x 500 x 5 um network and runs three strip-loaded
tensile tests to complete failure: intact (E, tensile strength), a mode-I centre crack 2a = 200 um
(K_IC, Eq. 24) and a crack at beta = 60 deg from the load (K_IIC, Eq. 25; theta_0). It prints the
results beside the paper's values with the wall time and bond count of every run, and writes
``table.json``, one ``<case>_<run>.npz`` per run (curve, damage snapshots) and the figures.

See ``docs/networks.md`` for what was run and how long it took.
"""
from __future__ import annotations

import argparse
import glob
import json
import os
import sys
import time

import numpy as np

from .data import BETA, CASES, CRACK_LENGTH, DENSITY, HORIZON, SIZE, SPEED, STRIP
from .data import TABLE2 as PAPER
from .data import TABLE2_CONSTANTS as MATERIALS

__all__ = ["MATERIALS", "CASES", "PAPER", "build_case", "run_case", "main"]



def build_case(orientation: str, run: str, *, fibres: int = 150, seed: int = 1, spacing: float = 5e-6):
    """(body, info) of one case: the network, with the run's pre-crack ("intact", "mode1", "mixed").

    The aligned network takes the point count of the random network of the same seed and
    ``fibres`` (the paper keeps the densities equal). With ``fibres < 150`` the cross-section is
    scaled by 150 / fibres, so the reduced mat keeps the paper-size mat's solid volume (hence its
    density and, to first order, its stiffness): a coarser discretisation of the same mat.
    """
    from ..scenes import random_network, aligned_network, centre_crack
    area = spacing**2 * 150.0 / fibres
    body, info = random_network(SIZE, fibres, spacing, rng=seed, cross_section=area)
    if orientation == "aligned":
        body, info = aligned_network(SIZE, n_points=info.n_points, spacing=spacing, cross_section=area)
    elif orientation != "random":
        raise ValueError(f"orientation must be 'aligned' or 'random', got {orientation!r}")
    if run == "mode1":
        body.cracks.append(centre_crack(SIZE, CRACK_LENGTH, 90.0))
    elif run == "mixed":
        body.cracks.append(centre_crack(SIZE, CRACK_LENGTH, BETA))
    elif run != "intact":
        raise ValueError(f"run must be 'intact', 'mode1' or 'mixed', got {run!r}")
    return body, info


def crack_angle(positions, snapshots, times, crack) -> dict:
    """theta_0 of a mixed-mode run: {"theta0" [deg] or None, "theta0_time" [s], "tips" [m], ...}.

    The snapshot used is the first one at which both crack tips (``track_tips``, damage > 0.4,
    inside the plate minus one horizon at the free edges and the strips, where the paper limits
    its crack analysis) have grown by 1.5 horizons, else the last one; the angle is
    ``extension_angle`` with r_min = delta / 2 and r_max = 1.5 delta.
    """
    from ..analysis import extension_angle, track_tips
    region = ((HORIZON, STRIP + HORIZON), (SIZE[0] - HORIZON, SIZE[1] - STRIP - HORIZON))
    track = track_tips(positions, snapshots, times, crack, region=region)
    ext = track.extension().min(axis=1)
    grown = np.flatnonzero(ext >= 1.5 * HORIZON)
    j = int(grown[0]) if grown.size else len(times) - 1
    out = {"theta0_time": float(times[j]), "tips": track.tips[j].tolist(),
           "tip_extension": track.extension()[j].tolist()}
    try:
        out["theta0"] = extension_angle(positions, snapshots[j], crack, r_min=0.5 * HORIZON,
                                        r_max=1.5 * HORIZON, region=region)
    except ValueError as e:
        out["theta0"] = None
        out["theta0_error"] = str(e)
    return out


def run_case(orientation, material, run, *, fibres=150, seed=1, safety=0.5, t_end=2e-6, every=1,
             snapshot_every=5, out=None, log=print):
    """Run one tensile test of the table; returns a dict of results (SI) and the TensileRun.

    ``material``: a name of :data:`MATERIALS` ("untreated", "doped": the paper's Table 2 constants)
    or a :class:`pdnet.PMB` (e.g. constants calibrated from the user's MD runs).
    """
    from .. import PMB
    from ..analysis import tensile_test, young_modulus, tensile_strength
    body, info = build_case(orientation, run, fibres=fibres, seed=seed)
    if isinstance(material, PMB):
        mat, material = material, "custom"
    elif material in MATERIALS:
        mat = PMB(MATERIALS[material]["c"], HORIZON, MATERIALS[material]["s00"], density=DENSITY)
    else:
        raise ValueError(f"material must be a PMB or one of {sorted(MATERIALS)}, got {material!r}")
    t0 = time.perf_counter()
    res = tensile_test(body, mat, speed=SPEED, strip=STRIP, area=SIZE[0] * SIZE[2], t_end=t_end,
                       safety=safety, every=every, snapshot_every=snapshot_every)
    wall = time.perf_counter() - t0
    peak, strain_pk = tensile_strength(res.curve)
    row = {"orientation": orientation, "material": material, "run": run, "points": body.n,
           "bonds": res.n_bonds, "neighbours_per_point": res.n_directed / body.n, "dt": res.dt,
           "dt_bound": res.dt_bound, "steps": res.steps, "wall_time": wall, "step_time": res.wall_time,
           "setup_time": res.setup_time, "stopped": res.stopped, "peak_stress": peak,
           "strain_at_peak": strain_pk, "network": info.summary(), "fibres": fibres, "seed": seed}
    fit = young_modulus(res.curve)
    row.update(E=fit.E, E_r2=fit.r2, E_window=list(fit.strain_range), E_points=fit.n_points,
               E_criterion=fit.criterion)
    try:
        row["E_peak_fraction"] = young_modulus(res.curve, method="peak-fraction").E
    except ValueError:
        row["E_peak_fraction"] = None
    if run == "mixed":
        row.update(crack_angle(res.positions, res.snapshots, res.snapshot_times, body.cracks[0]))
    if out:
        np.savez_compressed(os.path.join(out, f"{orientation}_{material}_{run}.npz"),
                            time=res.curve.time, strain=res.curve.strain, stress=res.curve.stress,
                            broken=res.curve.broken_bonds, snapshot_times=res.snapshot_times,
                            snapshots=res.snapshots, positions=res.positions,
                            crack=np.array(body.cracks[0].p0 + body.cracks[0].p1) if body.cracks else np.zeros(0))
    log(f"  {orientation:7s} {material:9s} {run:6s}: {body.n} points, {res.n_bonds} bonds "
        f"({res.n_directed / body.n:.0f} neighbours/point), dt {res.dt:.3g} s ({res.dt / res.dt_bound:.2f} x bound), "
        f"{res.steps} steps, {wall:.0f} s wall ({res.setup_time:.0f} s setup), peak {peak / 1e6:.3f} MPa, "
        f"E {fit.E / 1e6:.0f} MPa, {res.stopped}")
    return row, res


def derive(rows: dict, orientation: str, material: str) -> dict:
    """E, strength, K_IC, K_IIC (paper F and Tada closed forms) for one case from its runs."""
    from ..analysis import k_i_centre_crack, k_iic_elliptical, mixed_mode_factors, PAPER_FACTORS
    a, W = 0.5 * CRACK_LENGTH, 0.5 * SIZE[0]
    r = {k: rows.get((orientation, material, k)) for k in ("intact", "mode1", "mixed")}
    d = {}
    if r["intact"]:
        d["E"] = r["intact"]["E"]
        d["strength"] = r["intact"]["peak_stress"]
    if r["mode1"]:
        d["mode1_peak"] = r["mode1"]["peak_stress"]
        d["K_IC"] = k_i_centre_crack(r["mode1"]["peak_stress"], a, W)
    if r["mixed"] and "K_IC" in d:
        s = r["mixed"]["peak_stress"]
        d["mixed_peak"] = s
        for name, (fi, fii) in (("paper_F", (PAPER_FACTORS["F_I"], PAPER_FACTORS["F_II"])),
                                ("tada_F", mixed_mode_factors(BETA, a / W, correction="tada"))):
            try:
                d[f"K_IIC_{name}"] = k_iic_elliptical(s, a, d["K_IC"], fi, fii)
            except ValueError as e:
                d[f"K_IIC_{name}"] = None
                d[f"K_IIC_{name}_error"] = str(e)
        d["theta0"] = r["mixed"].get("theta0")
    return d


def _fmt(v, scale, digits):
    return "-" if v is None else f"{v / scale:.{digits}f}"


def print_table(rows, log=print):
    """The table: each quantity with the paper's value beside it."""
    from ..analysis import mts_angle_for_crack
    log("")
    log(f"{'case':19s} {'E [MPa]':>13s} {'strength [MPa]':>15s} {'K_IC [MPa m^.5]':>17s} "
        f"{'K_IIC [MPa m^.5]':>24s} {'theta0 [deg]':>13s}")
    log(f"{'':19s} {'ours / paper':>13s} {'ours / paper':>15s} {'ours / paper':>17s} "
        f"{'ours(paper F, Tada F) / paper':>24s} {'ours / paper':>13s}")
    for o, m in CASES:
        d = derive(rows, o, m)
        if not d:
            continue
        p = PAPER[(o, m)]
        th = d.get("theta0")
        log(f"{o + ' ' + m:19s} {_fmt(d.get('E'), 1e6, 0):>6s} / {p['E'] / 1e6:4.0f} "
            f"{_fmt(d.get('strength'), 1e6, 2):>7s} / {p['strength'] / 1e6:4.2f} "
            f"{_fmt(d.get('K_IC'), 1e6, 4):>8s} / {p['K_IC'] / 1e6:.4f} "
            f"{_fmt(d.get('K_IIC_paper_F'), 1e6, 4):>6s},{_fmt(d.get('K_IIC_tada_F'), 1e6, 4):>6s} / {p['K_IIC'] / 1e6:.4f} "
            f"{'-' if th is None else f'{abs(th):.0f}':>5s} / {'-' if p['theta0'] is None else int(p['theta0'])}")
    log(f"MTS theta0 for a homogeneous isotropic plate at beta = {BETA:.0f} deg: {abs(mts_angle_for_crack(BETA)):.1f} deg")


def refit(rows: dict, folder: str) -> None:
    """Recompute E of every row from its saved curve (``<case>_<run>.npz``) with the current criterion."""
    from ..analysis import young_modulus
    from ..analysis.mechanics import StressStrain
    from ..body import SegmentCrack
    for (o, m, r), row in rows.items():
        f = os.path.join(folder, f"{o}_{m}_{r}.npz")
        if os.path.exists(f):
            d = np.load(f)
            fit = young_modulus(StressStrain(d["time"], d["strain"], d["stress"], d["broken"],
                                             SIZE[0] * SIZE[2], SIZE[1] - 2 * STRIP))
            row.update(E=fit.E, E_r2=fit.r2, E_window=list(fit.strain_range), E_points=fit.n_points,
                       E_criterion=fit.criterion)
            if r == "mixed" and d["crack"].size == 4:
                c = d["crack"]
                row.update(crack_angle(d["positions"], d["snapshots"], d["snapshot_times"],
                                       SegmentCrack((c[0], c[1]), (c[2], c[3]))))
            try:
                row["E_peak_fraction"] = young_modulus(StressStrain(d["time"], d["strain"], d["stress"], d["broken"],
                                                                    SIZE[0] * SIZE[2], SIZE[1] - 2 * STRIP),
                                                       method="peak-fraction").E
            except ValueError:
                row["E_peak_fraction"] = None


def qualitative_checks(folder: str, log=print, rows: dict | None = None) -> dict:
    """The paper's qualitative findings, checked on the runs in ``folder`` (its npz files).

    - aligned stiffer than random (E of the intact runs, each material);
    - the random network's crack path deviates from straight more than the aligned one's (RMS
      distance of the mode-I damage beyond the tips from the crack line, at the first snapshot
      where both tips have grown by 1.5 horizons, else the last one);
    - doped slightly less stiff, but tougher after initiation: strain at which the mode-I stress
      has fallen to 10 % of its peak, and the work of fracture (area under the mode-I curve after
      the peak), doped vs untreated.
    """
    from ..analysis import path_deviation, track_tips
    from ..body import SegmentCrack
    jp = os.path.join(folder, "table.json")
    if rows is None:
        rows = {}
        if os.path.exists(jp):
            with open(jp) as f:
                for r in json.load(f)["runs"]:
                    rows[(r["orientation"], r["material"], r["run"])] = r
    res = {}

    def npz(o, m, r):
        f = os.path.join(folder, f"{o}_{m}_{r}.npz")
        return np.load(f) if os.path.exists(f) else None

    for m in MATERIALS:
        a, r = rows.get(("aligned", m, "intact")), rows.get(("random", m, "intact"))
        if a and r:
            res[f"E aligned / random, {m}"] = a["E"] / r["E"]
            if a.get("E_peak_fraction") and r.get("E_peak_fraction"):
                res[f"E aligned / random (10-50 % window), {m}"] = a["E_peak_fraction"] / r["E_peak_fraction"]
    for o in ("aligned", "random"):
        for m in MATERIALS:
            d = npz(o, m, "mode1")
            if d is None:
                continue
            s, e = d["stress"], d["strain"]
            k = int(np.argmax(s))
            c = d["crack"]
            crack = SegmentCrack((c[0], c[1]), (c[2], c[3]))
            region = ((HORIZON, STRIP + HORIZON), (SIZE[0] - HORIZON, SIZE[1] - STRIP - HORIZON))
            # the snapshot at which both tips have grown by 1.5 horizons (else the last one)
            ext = track_tips(d["positions"], d["snapshots"], d["snapshot_times"], crack,
                             region=region).extension().min(axis=1)
            grown = np.flatnonzero(ext >= 1.5 * HORIZON)
            j = int(grown[0]) if grown.size else len(ext) - 1
            res[f"mode-I tip growth [um] at t = {d['snapshot_times'][j] * 1e6:.3f} us, {o} {m}"] = 1e6 * ext[j]
            res[f"path RMS deviation [um], {o} {m}"] = 1e6 * path_deviation(
                d["positions"], d["snapshots"][j], crack, region=region)
            low = np.flatnonzero(s[k:] <= 0.1 * s[k])
            res[f"strain at 10% of peak (mode I), {o} {m}"] = float(e[k + low[0]]) if low.size else None
            post = slice(k, None)
            res[f"post-peak work (mode I) [kJ/m^3], {o} {m}"] = float(np.trapezoid(s[post], e[post])) / 1e3
    for o in ("aligned", "random"):
        u, dd = rows.get((o, "untreated", "intact")), rows.get((o, "doped", "intact"))
        if u and dd:
            res[f"E doped / untreated, {o}"] = dd["E"] / u["E"]
            if u.get("E_peak_fraction") and dd.get("E_peak_fraction"):
                res[f"E doped / untreated (10-50 % window), {o}"] = dd["E_peak_fraction"] / u["E_peak_fraction"]
        for r in ("intact", "mode1"):
            u, dd = rows.get((o, "untreated", r)), rows.get((o, "doped", r))
            if u and dd:
                res[f"peak stress doped / untreated ({r}), {o}"] = dd["peak_stress"] / u["peak_stress"]
    for k, v in res.items():
        log(f"  {k:52s} {'-' if v is None else f'{v:.4g}'}")
    return res


def table_figures(folder: str) -> list[str]:
    """The figures of a ``pdnet paper-table`` output folder (its ``*.npz`` run files and table.json)."""
    from ..analysis.figures import stress_strain_figure, damage_stages_figure, crack_angle_figure
    from ..analysis.fracture import mts_angle_for_crack
    from ..body import SegmentCrack
    out = []
    files = sorted(glob.glob(os.path.join(folder, "*_*_*.npz")))
    runs = {os.path.basename(f)[:-4]: f for f in files}
    table = {}
    jp = os.path.join(folder, "table.json")
    if os.path.exists(jp):
        with open(jp) as f:
            for r in json.load(f)["runs"]:
                table[f"{r['orientation']}_{r['material']}_{r['run']}"] = r
    for run in ("intact", "mode1", "mixed"):
        curves = {}
        for name, f in runs.items():
            if name.endswith("_" + run):
                d = np.load(f)
                curves[name.rsplit("_", 1)[0].replace("_", " ")] = (d["strain"], d["stress"])
        if curves:
            out.append(stress_strain_figure(curves, os.path.join(folder, f"fig13_stress_strain_{run}.png"),
                                            title=f"stress-strain, {run}"))
    for name, f in runs.items():
        if not (name.endswith("_mode1") or name.endswith("_mixed")):
            continue
        d = np.load(f)
        s, e, t = d["stress"], d["strain"], d["time"]
        k = int(np.argmax(s))
        lin = int(np.flatnonzero(s[:k + 1] >= 0.5 * s[k])[0])
        aft = np.flatnonzero(s[k:] <= 0.5 * s[k])
        prop = k + int(aft[0]) if aft.size else len(s) - 1
        idx = [lin, k, prop, len(s) - 1]
        snaps = [int(np.argmin(np.abs(d["snapshot_times"] - t[i]))) for i in idx]
        labels = [f"{lab}\nt = {d['snapshot_times'][j] * 1e6:.3f} us" for lab, j in
                  zip(("a) linear", "b) peak", "c) propagation", "d) severe damage"), snaps)]
        out.append(damage_stages_figure(d["positions"], [d["snapshots"][j] for j in snaps], labels,
                                        os.path.join(folder, f"fig14_16_damage_{name}.png"),
                                        curve=(e, s), marks=[(e[i], s[i]) for i in idx], title=name))
        if name.endswith("_mixed") and d["crack"].size == 4:
            c = d["crack"]
            crack = SegmentCrack((c[0], c[1]), (c[2], c[3]))
            th = table.get(name, {}).get("theta0")
            t_th = table.get(name, {}).get("theta0_time")
            j = snaps[2] if t_th is None else int(np.argmin(np.abs(d["snapshot_times"] - t_th)))
            out.append(crack_angle_figure(d["positions"], d["snapshots"][j], crack, th,
                                          mts_angle_for_crack(60.0) if th is None or th < 0 else -mts_angle_for_crack(60.0),
                                          os.path.join(folder, f"fig17_crack_angle_{name}.png"), title=name))
    return out


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="pdnet paper-table", description=__doc__.split("\n\n")[0])
    p.add_argument("--out", default="paper_table_out", help="folder for table.json, run files, figures")
    p.add_argument("--fibres", type=int, default=150, help="fibres per face pair (paper: 150)")
    p.add_argument("--seed", type=int, default=1, help="random network seed")
    p.add_argument("--safety", type=float, default=0.5, help="dt as a fraction of the stable bound")
    p.add_argument("--t-end", type=float, default=2.0, help="longest simulated time [us]")
    p.add_argument("--cases", default="all", help="comma list of orientation-material, e.g. random-doped")
    p.add_argument("--runs", default="intact,mode1,mixed", help="comma list of intact, mode1, mixed")
    p.add_argument("--threads", type=int, default=None, help="Numba threads")
    p.add_argument("--no-figures", action="store_true")
    p.add_argument("--report", action="store_true", help="only print the table and checks of --out's runs")
    args = p.parse_args(argv)
    if args.fibres < 1:
        print(f"pdnet paper-table: error: --fibres must be >= 1, got {args.fibres}", file=sys.stderr)
        return 2
    if not 0 < args.safety <= 1:
        print(f"pdnet paper-table: error: --safety must be in (0, 1], got {args.safety}", file=sys.stderr)
        return 2
    cases = CASES if args.cases == "all" else [tuple(c.split("-")) for c in args.cases.split(",")]
    for c in cases:
        if c not in CASES:
            print(f"pdnet paper-table: error: unknown case {'-'.join(c)!r}; known: "
                  f"{', '.join('-'.join(k) for k in CASES)}", file=sys.stderr)
            return 2
    runs = args.runs.split(",")
    bad = set(runs) - {"intact", "mode1", "mixed"}
    if bad:
        print(f"pdnet paper-table: error: unknown run(s) {sorted(bad)}; known: intact, mode1, mixed", file=sys.stderr)
        return 2
    if args.threads:
        import numba
        numba.set_num_threads(args.threads)
    os.makedirs(args.out, exist_ok=True)
    jpath = os.path.join(args.out, "table.json")
    rows = {}
    if os.path.exists(jpath):
        with open(jpath) as f:
            for r in json.load(f)["runs"]:
                rows[(r["orientation"], r["material"], r["run"])] = r

    def save():
        with open(jpath, "w") as f:
            json.dump({"runs": list(rows.values()),
                       "derived": {f"{o}-{m}": derive(rows, o, m) for o, m in CASES},
                       "paper": {f"{o}-{m}": PAPER[(o, m)] for o, m in CASES}}, f, indent=1)

    if args.report:
        refit(rows, args.out)
        save()
        print_table(rows)
        print("\nqualitative findings of the paper, checked:")
        qualitative_checks(args.out, rows=rows)
        if not args.no_figures:
            for path in table_figures(args.out):
                print(f"wrote {path}")
        return 0
    print(f"pdnet paper-table: {len(cases)} case(s) x {runs}, {args.fibres} fibres per face pair, seed {args.seed}, "
          f"dt = {args.safety} x stable bound", flush=True)
    t0 = time.perf_counter()
    for o, m in cases:
        for r in runs:
            row, _ = run_case(o, m, r, fibres=args.fibres, seed=args.seed, safety=args.safety,
                              t_end=args.t_end * 1e-6, out=args.out, log=lambda s: print(s, flush=True))
            rows[(o, m, r)] = row
            save()
    print_table(rows)
    print("\nqualitative findings of the paper, checked:")
    qualitative_checks(args.out)
    print(f"total wall time {time.perf_counter() - t0:.0f} s; results in {jpath}")
    if not args.no_figures:
        for path in table_figures(args.out):
            print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
