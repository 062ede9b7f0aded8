"""The Table-2 cases of the fibre-resolved mats, pulled quasi-statically (``pdnet paper``'s default).

Each case (orientation x material) is pulled to failure with the implicit event-driven solver
(:func:`pdnet.protocols.mat_fracture.fracture_mat`) in four runs per seed: ``intact``, ``mode1``
(the paper's centre crack, a / W = 0.4), ``mode1_short`` (half that crack, a / W = 0.2: the crack
length check of K_Q) and ``mixed`` (the paper's crack at 60 deg to the load), for ``seeds`` mats.
:func:`case_table` turns the runs into one record per case: every number a mean over the seeds with
its standard deviation and count, K_Q (Eq. 24 at the mode-I peak) with the verdict of
:func:`pdnet.analysis.k_q_verdict` (K_Q a K_IC only where it does not change with a / W, every crack
and ligament is large enough, and the first fibre was cut at the crack's tips), K_IIQ (Eq. 25 with
the paper's F_I, F_II from the same seed's K_Q), theta0 where the inclined crack grew from its tips.

The runs are independent: :func:`run_cases` runs them in worker processes (one thread each), the
result of every run the same whatever the number of workers.
"""
from __future__ import annotations

import math
import os
import signal
import time

import numpy as np

__all__ = ["RUNS", "SHORT_CRACK", "tasks", "sample_fibre", "run_fracture_case", "run_cases", "case_table", "workers_for"]

#: the runs of one case and seed
RUNS = ("intact", "mode1", "mode1_short", "mixed")
#: the short crack of the crack-length check, as a fraction of the paper's crack
SHORT_CRACK = 0.5
#: "quick" stops a run when the force has fallen to this fraction of its peak (the strength, K_Q and
#: the post-peak work to there; the work to complete failure needs the run to its end: "full")
STOP_FRACTION = {"quick": 0.5, "full": 0.01}
#: the MD fibre law's saw-tooth in the quasi-static solver: at most this many teeth (its table has a
#: node, so a tooth, per few MD frames: 551 for the shipped run, and a quick notched mat did not reach
#: half its peak force in 10 minutes; with 32 it does in 80 s; one free fibre's curve is within 2.14 %
#: of the peak of the full saw-tooth's, docs/md_fibre_law.md)
MD_LAW_TEETH = 32
#: and the bonds whose next tooth (or break) is within this relative window of the first change one
#: event (the solver's ``window``, 1e-6 by default): on the quick mats of the MD law 2.5-3x fewer
#: events, the peaks within 0.4 % (docs/md_fibre_law.md)
MD_LAW_WINDOW = 1e-3


def tasks(*, fibres: dict, scale: float, diameter: float, phi: float, seeds, arrangement: str, spread: float,
          stop_fraction: float, mat_options=None, out=None, curves=None, uncertainty=None) -> list[dict]:
    """The runs of the Table-2 cases as plain dicts (``fibres``: material -> FibreProperties fields;
    ``mat_options``: the electrospun options of :func:`pdnet.paper.fibres.build_mat`; ``curves``:
    material -> the MD curve of its fibres' law, :func:`pdnet.fibre_law.mat_curve`, or None: linear;
    ``uncertainty``: material -> the standard uncertainties of its fibre's ``E``, ``strength`` and
    ``G0``, or None: every mat has the fibre's own values. With it, each seed's mats of a material
    have the fibre properties :func:`sample_fibre` draws for that seed (the same for its four runs,
    so that the notched and the intact mat of one seed share one fibre))."""
    out_list = []
    for o in ("aligned", "random"):
        for m, f in fibres.items():
            for seed in seeds:
                fibre, factors = dict(f), None
                if uncertainty is not None:
                    fibre, factors = sample_fibre(f, uncertainty[m], seed=int(seed), material=m)
                for r in RUNS:
                    out_list.append({"orientation": o, "material": m, "run": r, "seed": int(seed), "fibre": fibre,
                                     "scale": scale, "diameter": diameter, "phi": phi, "arrangement": arrangement,
                                     "spread": spread, "mat_options": dict(mat_options or {}),
                                     "stop_fraction": stop_fraction, "out": out, "sampled": factors,
                                     "curve": _plain_curve((curves or {}).get(m))})
    return out_list


#: the fibre properties :func:`sample_fibre` draws
SAMPLED = ("E", "strength", "G0")


def sample_fibre(fibre: dict, uncertainty: dict, *, seed: int, material: str) -> tuple[dict, dict]:
    """The fibre properties of one sample of the MD result: ``E``, ``strength`` and ``G0`` each drawn,
    independently, from a log-normal distribution with the fibre's value as its mean and its standard
    uncertainty as its standard deviation (log-normal: a property stays positive however large its
    uncertainty). The draw depends only on ``seed`` and ``material``, so a case's samples are the same
    in every process and for any number of workers. Returns (the fibre's fields with the drawn values,
    each drawn value over the fibre's own)."""
    import zlib
    rng = np.random.default_rng([int(seed), zlib.crc32(material.encode()), 20])    # 20: the issue of the MD law
    out, factors = dict(fibre), {}
    for k in SAMPLED:
        mean, sd = float(fibre[k]), uncertainty.get(k)
        z = rng.standard_normal()                   # drawn for every property: one property's sd leaves the others' draws
        if sd is None or not sd > 0:
            factors[k] = 1.0
            continue
        s2 = math.log1p((sd / mean) ** 2)           # the log-normal's sigma^2 for mean ``mean``, sd ``sd``
        factors[k] = math.exp(math.sqrt(s2) * z - 0.5 * s2)
        out[k] = mean * factors[k]
    return out, factors


def _plain_curve(curve):
    """A ``(strain, stress, separation strain)`` curve as lists (a task is a plain dict for the worker
    processes); None stays None."""
    if curve is None:
        return None
    e, s, sep = curve
    return [np.asarray(e, dtype=float).tolist(), np.asarray(s, dtype=float).tolist(), float(sep)]


def _post_peak_work(run, k_peak: int, area: float) -> float:
    """The energy dissipated from the peak to the end of the run, per ligament area [J/m^2]."""
    d = run.work - run.strain_energy
    return float(d[-1] - d[k_peak]) / area


def _curve_of(task: dict):
    """The task's MD curve as build_mat takes it (None: the linear law); a sampled fibre's curve has its
    stress scaled by the drawn strength over the fibre's own (the curve's band is the same noise)."""
    c = task.get("curve")
    if c is None:
        return None
    scale = (task.get("sampled") or {}).get("strength", 1.0)
    return np.asarray(c[0], dtype=float), scale * np.asarray(c[1], dtype=float), float(c[2])


def run_fracture_case(task: dict) -> dict:
    """One run of :func:`tasks`: build the mat, pull it to failure, read its fracture; the run file
    goes to ``task["out"]`` (when given). Returns the run's record (SI)."""
    from ..scenes import centre_crack
    from ..scenes.mats import FibreProperties
    from ..protocols.mat_fracture import fracture_mat
    from ..quasistatic.runfile import damage_at_states, snapshot_states, write_fracture_run
    from .data import BETA
    from .fibres import (DAMAGE_THRESHOLD, MAX_BREAKS_PER_FIBRE, Geometry, breaks_per_fibre, build_mat,
                         mat_length_fields)
    from .table import crack_growth
    o, run, seed = task["orientation"], task["run"], task["seed"]
    f = FibreProperties(**task["fibre"])
    geo = Geometry(task["scale"])
    t0 = time.perf_counter()
    crack = None
    if run == "mode1_short":
        crack = centre_crack(geo.size, SHORT_CRACK * geo.crack_length, 90.0)
    mat = build_mat(o, "intact" if run == "mode1_short" else run, f, geometry=geo, diameter=task["diameter"],
                    phi=task["phi"], seed=seed, random_arrangement=task["arrangement"], spread_deg=task["spread"],
                    extra_cracks=[crack] if crack is not None else (), mat_options=task.get("mat_options"),
                    curve=_curve_of(task))
    build_time = time.perf_counter() - t0
    crack = mat.body.cracks[0] if mat.body.cracks else None
    md_law = task.get("curve") is not None
    teeth, window = (MD_LAW_TEETH, MD_LAW_WINDOW) if md_law else (None, 1e-6)
    res = fracture_mat(mat, crack=crack, stop_fraction=task["stop_fraction"], max_teeth=teeth, window=window)
    r = res.run
    info = mat.info
    k_peak = int(np.argmax(r.stress))
    W2 = geo.size[0]
    a = 0.0 if crack is None else 0.5 * float(np.hypot(crack.p1[0] - crack.p0[0], crack.p1[1] - crack.p0[1]))
    lig_area = (W2 - 2.0 * a) * geo.size[2]
    row = {"model": "fibres", "loading": "quasi-static", "orientation": o, "arrangement": info.arrangement,
           "spread_deg": task["spread"] if o == "aligned" else None, "material": task["material"], "run": run,
           "seed": seed, "points": int(mat.body.positions.shape[0]), "bonds": int(r.network.n_pairs),
           "n_fibres": info.n_fibres, "phi_target": task["phi"], "phi": info.phi, "phi_error": info.phi_error,
           "crossings_per_fibre": info.crossings_per_fibre, "mean_free_segment": info.mean_free_segment,
           "junctions_per_fibre": info.junctions_per_fibre, "tortuosity": info.tortuosity,
           "diameter_cov": info.diameter_cov, "bonded_fraction": info.bonded_fraction, **mat_length_fields(info),
           "G_break_over_G0": info.G_break_over_G0, "diameter": task["diameter"], "spacing": info.spacing,
           "fibre_E": f.E, "fibre_strength": f.strength, "fibre_G0": f.G0, "density": f.density,
           "junction_stiffness": 1.0, "junction_strength": 1.0, "unbreakable_grips": True,
           "fibre_law": "linear" if task.get("curve") is None else "md", "fibre_sampled": task.get("sampled"),
           "size": list(geo.size), "crack_half_length": a, "a_over_W": res.a_over_W,
           "stop_fraction": task["stop_fraction"], "max_teeth": teeth, "window": window, "stopped": r.stopped,
           "events": int(r.extra["events"]),
           "largest_avalanche": int(r.avalanche_size.max(initial=0)), "energy_error": r.energy_error,
           "factorisations": int(r.factorisations), "factor": r.extra.get("factor"), "wall_time": r.wall_time,
           "build_time": build_time,
           "peak_stress": res.peak_stress, "strain_at_peak": res.peak_strain, "E": res.E,
           "E_affine": mat.affine_modulus(lateral="clamped"), "K_Q": res.K_Q,
           "work_of_fracture": res.work_of_fracture,
           "post_peak_work": _post_peak_work(r, k_peak, lig_area),
           "cut_fibres": res.cut_fibres, "cuts_per_cut_fibre": res.cuts_per_cut_fibre,
           "first_cut_from_tip": res.first_cut_from_tip, "ligament_fibres": res.ligament_fibres,
           "ties_broken": res.ties_broken, "junctions_broken": res.junctions_broken,
           "initiation": res.initiation}
    if res.r_curve is not None:
        rc = res.r_curve
        row.update(crack_extension=float(rc.extension[-1]) if rc.extension.size else 0.0,
                   R_mean=rc.G_mean if rc.grew else None)
    if run == "mixed" or run.startswith("mode1"):
        states = snapshot_states(r, 48)
        snaps = damage_at_states(r, row["points"], states)
        g = crack_growth(mat.body.positions, snaps, r.strain[states], crack, angle=run == "mixed",
                         horizon=geo.length_scale, size=geo.size, strip=geo.strip, threshold=DAMAGE_THRESHOLD)
        g["growth_strain"] = g.pop("growth_time")
        if "theta0_time" in g:
            g["theta0_strain"] = g.pop("theta0_time")
        row.update(g)
        j = int(np.argmin(np.abs(r.strain[states] - row["growth_strain"])))
        row["breaks_per_broken_fibre"] = b = breaks_per_fibre(mat, snaps[j])
        row["growth_criterion"] += f" and the damage a crack (<= {MAX_BREAKS_PER_FIBRE:g} breaks per broken fibre)"
        if row["crack_grew"] and b > MAX_BREAKS_PER_FIBRE:
            row["crack_grew"] = False
            if run == "mixed":
                row["theta0"], row["theta0_error"] = None, (f"the damage is not one crack ({b:.1f} breaks per "
                                                            "broken fibre)")
        if run == "mixed":
            row["beta_deg"] = BETA
        else:
            from ..analysis import path_deviation
            L = geo.length_scale
            region = ((L, geo.strip + L), (geo.size[0] - L, geo.size[1] - geo.strip - L))
            dev = path_deviation(mat.body.positions, snaps[j], crack, threshold=DAMAGE_THRESHOLD, region=region)
            row["path_deviation"] = None if not math.isfinite(dev) else float(dev)
    if task.get("out"):
        path = os.path.join(task["out"], f"{o}_{task['material']}_{run}_seed{seed}.h5")
        write_fracture_run(path, mat.body, mat.material, r, row, seed=seed)
        row["run_file"] = os.path.basename(path)
    return row


def workers_for(n_tasks: int, workers: int | None = None) -> int:
    """Worker processes: ``workers``, or the CPUs this process may use, at most one per task."""
    if workers is None:
        try:
            workers = len(os.sched_getaffinity(0))
        except AttributeError:                      # not on Linux
            workers = os.cpu_count() or 1
    return max(1, min(int(workers), n_tasks))


def _init_worker():
    signal.signal(signal.SIGINT, signal.SIG_IGN)       # the parent stops the pool


def run_cases(task_list: list[dict], *, workers: int | None = None, log=print) -> list[dict]:
    """Run every task (:func:`run_fracture_case`), in ``workers`` processes (one thread each; 1: here);
    the records in the order of ``task_list``. A signal or an error in the parent stops every worker."""
    n = workers_for(len(task_list), workers)

    def say(row):
        log(f"  {row['orientation']:7s} {row['material']:9s} {row['run']:11s} seed {row['seed']}: "
            f"{row['points']} points, {row['events']} events, {row['wall_time']:.2f} s, peak "
            f"{row['peak_stress'] / 1e6:.3f} MPa at strain {row['strain_at_peak']:.4f}, stopped at {row['stopped']}")

    if n == 1:
        out = []
        for t in task_list:
            out.append(run_fracture_case(t))
            say(out[-1])
        return out
    import multiprocessing as mp
    saved = {k: os.environ.get(k) for k in ("NUMBA_NUM_THREADS", "OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS")}
    os.environ.update({k: "1" for k in saved})        # the workers' environment: one thread each
    try:
        pool = mp.get_context("spawn").Pool(n, initializer=_init_worker)
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v
    try:
        pending = [pool.apply_async(run_fracture_case, (t,)) for t in task_list]
        out = []
        for p in pending:
            out.append(p.get())
            say(out[-1])
        pool.close()
        pool.join()
        return out
    except BaseException:
        pool.terminate()
        pool.join()
        raise


def _stats(values) -> dict:
    """mean, standard deviation (n - 1; None for one value) and count of the values that are numbers."""
    v = np.array([x for x in values if x is not None and math.isfinite(x)], dtype=float)
    if v.size == 0:
        return {"mean": None, "std": None, "n": 0}
    return {"mean": float(v.mean()), "std": float(v.std(ddof=1)) if v.size > 1 else None, "n": int(v.size)}


def case_table(rows: list[dict]) -> list[dict]:
    """One record per case (orientation x material) from the runs of :func:`tasks` (see the module
    docstring): ``E``, ``strength`` (mode-I peak), ``intact_strength``, ``K_Q``, ``K_IIQ``, ``theta0``
    (means; each with ``stats``: mean, std, n), ``K_Q_valid``, ``K_Q_why``, ``K_IC`` / ``K_IIC`` (the
    means where K_Q is valid, else None), the notch sensitivity and the verdict's numbers."""
    from ..analysis import PAPER_FACTORS, k_iic_elliptical, k_q_verdict
    from .data import TABLE2, TABLE2_MATERIAL
    by = {}
    for r in rows:
        by.setdefault((r["orientation"], r["material"]), {}).setdefault(r["run"], {})[r["seed"]] = r
    table = []
    for (o, m), runs in by.items():
        intact, m1, m1s, mx = (runs.get(k, {}) for k in RUNS)
        seeds = sorted(intact)
        st = {"E": _stats([intact[s]["E"] for s in seeds]),
              "intact_strength": _stats([intact[s]["peak_stress"] for s in seeds]),
              "strength": _stats([m1[s]["peak_stress"] for s in sorted(m1)]),
              "strength_short": _stats([m1s[s]["peak_stress"] for s in sorted(m1s)]),
              "K_Q": _stats([m1[s]["K_Q"] for s in sorted(m1)]),
              "K_Q_short": _stats([m1s[s]["K_Q"] for s in sorted(m1s)]),
              "mixed_peak": _stats([mx[s]["peak_stress"] for s in sorted(mx)]),
              "post_peak_work": _stats([m1[s]["post_peak_work"] for s in sorted(m1)]),
              "work_of_fracture": _stats([m1[s]["work_of_fracture"] for s in sorted(m1)]),
              "R_mean": _stats([m1[s].get("R_mean") for s in sorted(m1)])}
        sigma_0 = st["intact_strength"]["mean"]
        notched = [m1[s] for s in sorted(m1)] + [m1s[s] for s in sorted(m1s)]
        rec = {"case": f"{o} {m}", "model": "fibres", "loading": "quasi-static", "orientation": o, "material": m,
               "seeds": seeds, "stats": st}
        verdict = None
        if notched and sigma_0:
            half_w = 0.5 * notched[0]["size"][0]
            verdict = k_q_verdict([r["peak_stress"] for r in notched], [r["crack_half_length"] for r in notched],
                                  half_w, sigma_0)
            why = verdict.why
            at_tip = sum(r["initiation"] == "notch" for r in notched)
            valid = verdict.valid and at_tip == len(notched)
            if at_tip < len(notched):
                why = (why if not verdict.valid else "not a K_IC") + (
                    f"; the first fibre was cut at a crack tip in {at_tip} of {len(notched)} notched mats "
                    f"(elsewhere: {', '.join(sorted({r['initiation'] for r in notched if r['initiation'] != 'notch'}))})")
            rec.update(K_Q_valid=bool(valid), K_Q_why=why, K_Q_crack_ratio=verdict.crack_ratio,
                       K_Q_size_needed=verdict.size_needed,
                       notch_index=float(np.mean([r["peak_stress"] / sigma_0 / (1 - r["a_over_W"]) for r in notched])))
        else:
            rec.update(K_Q_valid=False, K_Q_why="no notched run or no intact strength", K_Q_crack_ratio=None,
                       K_Q_size_needed=None, notch_index=None)
        # K_IIQ per seed from that seed's mode-I K_Q (Eq. 25, the paper's F_I, F_II)
        k2, k2_why = [], []
        for s in sorted(mx):
            if s in m1 and m1[s]["K_Q"]:
                try:
                    k2.append(k_iic_elliptical(mx[s]["peak_stress"], mx[s]["crack_half_length"], m1[s]["K_Q"],
                                               PAPER_FACTORS["F_I"], PAPER_FACTORS["F_II"]))
                except ValueError as e:
                    k2_why.append(str(e))
        st["K_IIQ"] = _stats(k2)
        grew = [mx[s] for s in sorted(mx) if mx[s].get("crack_grew") and mx[s].get("theta0") is not None]
        st["theta0"] = _stats([r["theta0"] for r in grew])
        rec.update(E=st["E"]["mean"], strength=st["strength"]["mean"], intact_strength=sigma_0,
                   K_Q=st["K_Q"]["mean"], K_IIQ=st["K_IIQ"]["mean"], mode1_peak=st["strength"]["mean"],
                   mixed_peak=st["mixed_peak"]["mean"])
        rec["K_IC"] = st["K_Q"]["mean"] if rec["K_Q_valid"] else None
        rec["K_IIC"] = st["K_IIQ"]["mean"] if rec["K_Q_valid"] else None
        rec["theta0"] = st["theta0"]["mean"] if mx and len(grew) == len(mx) else None
        rec["withheld"] = {}
        if not rec["K_Q_valid"]:
            rec["withheld"]["K_IC"] = rec["K_Q_why"]
            rec["withheld"]["K_IIC"] = "withheld with K_IC (Eq. 25 needs the mode-I toughness)"
        if k2_why:
            rec["withheld"]["K_IIQ"] = "; ".join(sorted(set(k2_why)))
        if rec["theta0"] is None and mx:
            errs = sorted({r.get("theta0_error") or "the inclined crack did not grow from its tips"
                           for r in mx.values() if not r.get("crack_grew") or r.get("theta0") is None})
            rec["withheld"]["theta0"] = (f"measured in {len(grew)} of {len(mx)} seeds (the others: "
                                         + "; ".join(errs) + ")")
        paper = TABLE2[(o, TABLE2_MATERIAL[m])]
        rec["paper"] = paper
        rec["ratio"] = {k: abs(rec[k]) / paper[k] for k in ("E", "strength", "K_IC", "K_IIC", "theta0")
                        if rec.get(k) is not None and paper.get(k)}
        rec["ratio_K_Q"] = rec["K_Q"] / paper["K_IC"] if rec["K_Q"] and paper.get("K_IC") else None
        rec["runs"] = {f"{r['run']} seed {r['seed']}": {k: r.get(k) for k in
                                                        ("points", "bonds", "n_fibres", "events", "stopped",
                                                         "wall_time", "run_file", "initiation", "crack_grew",
                                                         "peak_stress", "seed")}
                       for rr in runs.values() for r in rr.values()}
        table.append(rec)
    order = {("aligned", "pristine"): 0, ("aligned", "doped"): 1, ("random", "pristine"): 2, ("random", "doped"): 3}
    table.sort(key=lambda d: order.get((d["orientation"], d["material"]), 9))
    return table
