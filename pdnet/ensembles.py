"""Ensembles and parameter sweeps of a scene on Dask (``dask.distributed``).

Every (seed, parameter combination) is one task: the scene TOML is modified
(``--vary material.horizon="60 um","50 um"``; the seed goes to ``[solver] seed``
and, for scenes with a random microstructure, to ``[body] seed``), run into its
own HDF5 run file, and summarised. A task that fails is reported with its error
and does not stop the others; a task whose run file is complete (and whose
summary was written) is skipped when the ensemble is run again.

Workers and threads: Numba kernels are themselves multi-threaded, so a
``LocalCluster`` gets ``cores // numba_threads`` worker processes with one Dask
thread each, and every task sets Numba to ``numba_threads`` threads (default 1):
the cores are never oversubscribed. A remote scheduler's workers should be
started with ``--nthreads 1`` for the same reason.
"""
from __future__ import annotations

import copy
import csv
import itertools
import json
import logging
import math
import os
import time
import tomllib
from dataclasses import dataclass, field

import numpy as np

__all__ = ["ensemble", "EnsembleResult", "parse_seeds", "parse_vary", "summarise_run"]

#: quantities aggregated over seeds (when a task's summary has them)
QUANTITIES = ("E", "strength", "K_IC", "K_IIC", "crack_angle", "peak_force", "strain_at_peak",
              "final_damage", "broken_bonds")
UNITS = {"E": "Pa", "strength": "Pa", "K_IC": "Pa m^0.5", "K_IIC": "Pa m^0.5", "crack_angle": "deg",
         "peak_force": "N", "strain_at_peak": "1", "final_damage": "1", "broken_bonds": "1"}


def parse_seeds(text: str) -> list[int]:
    """``"0:32"`` -> 0..31, ``"1,5,9"`` -> [1, 5, 9], ``"7"`` -> [7]."""
    try:
        if ":" in text:
            a, b = text.split(":", 1)
            seeds = list(range(int(a), int(b)))
        else:
            seeds = [int(s) for s in text.split(",") if s.strip()]
    except ValueError:
        raise ValueError(f"--seeds: expected 'A:B' or 'a,b,c' of integers, got {text!r}") from None
    if not seeds:
        raise ValueError(f"--seeds {text!r} gives no seed")
    return seeds


def _value(v: str):
    v = v.strip()
    for conv in (int, float):
        try:
            return conv(v)
        except ValueError:
            pass
    if v.lower() in ("true", "false"):
        return v.lower() == "true"
    return v.strip('"').strip("'")


def parse_vary(items) -> dict[str, list]:
    """``["material.horizon=60 um,50 um"]`` -> ``{"material.horizon": ["60 um", "50 um"]}``."""
    out = {}
    for item in items or ():
        if "=" not in item:
            raise ValueError(f"--vary: expected key=v1,v2,..., got {item!r}")
        key, vals = item.split("=", 1)
        key = key.strip()
        if key.count(".") != 1:
            raise ValueError(f"--vary: the key must be table.key (e.g. material.horizon), got {key!r}")
        values = [_value(v) for v in vals.split(",") if v.strip()]
        if not values:
            raise ValueError(f"--vary {key}: no values")
        out[key] = values
    return out


def _task_scene(data: dict, seed: int, combo: dict) -> dict:
    d = copy.deepcopy(data)
    for key, val in combo.items():
        table, k = key.split(".")
        if table == "crack":
            for c in d.get("crack", []):
                c[k] = val
        else:
            d.setdefault(table, {})[k] = val
    d.setdefault("solver", {})["seed"] = seed
    if d.get("body", {}).get("kind", "").endswith("network"):
        d["body"]["seed"] = seed
    return d


def _task_name(seed: int, combo: dict) -> str:
    parts = [f"seed{seed}"] + [f"{k.split('.')[1]}={v}".replace(" ", "").replace("/", "_") for k, v in combo.items()]
    return "__".join(parts)


def summarise_run(run: dict, scene) -> dict:
    """Quantities of one run (SI), from pdnet.analysis' stress-strain curve of its two strips:
    strength (peak stress), peak force, strain at the peak, Young's modulus (when the curve has a
    linear part), final max damage and broken bonds."""
    from .analysis import stress_strain, tensile_strength, young_modulus
    se = run["series"]
    out = {"final_damage": float(se["max_damage"][-1]), "broken_bonds": int(se["broken_bonds"][-1])}
    ld = scene.loading
    if ld and se["reaction"].size:
        curve = stress_strain(se, area=ld["cross_section"], gauge_length=ld["gauge_length"],
                              speed=ld["speed"], axis=ld["axis"])
        out["strength"], out["strain_at_peak"] = tensile_strength(curve)
        out["peak_force"] = out["strength"] * ld["cross_section"]
        out["time_at_peak"] = float(curve.time[int(np.argmax(curve.stress))])
        try:
            out["E"] = float(young_modulus(curve).E)
        except ValueError:          # too few points or no linear part: E is left out, not invented
            pass
    return out


def _run_task(scene_data: dict, base: str, path: str, numba_threads: int) -> dict:
    """One task (runs on a Dask worker): build, run, summarise; never raises."""
    t0 = time.perf_counter()
    row = {"run_file": path, "status": "failed", "error": "", "wall_time": 0.0}
    summary_path = os.path.splitext(path)[0] + ".json"
    try:
        if os.path.exists(summary_path) and os.path.exists(path):
            from .io.hdf5 import read_run
            if read_run(path)["attrs"].get("status") == "complete":
                with open(summary_path) as fh:
                    done = json.load(fh)
                done["skipped"] = True
                return done
        import numba
        numba.set_num_threads(max(1, min(numba_threads, numba.config.NUMBA_NUM_THREADS)))
        from .scene import parse_scene
        from .io.hdf5 import read_run
        scene = parse_scene(scene_data, source=os.path.basename(path), base=base)
        sim, res = scene.run(output=path, progress=False)
        row.update(summarise_run(read_run(path), scene))
        row["status"] = "complete"
        row["points"] = sim.body.n
        row["bonds"] = sim.bonds.n_directed // 2
    except Exception as e:  # a failed task is reported, it never stops the ensemble
        row["error"] = f"{type(e).__name__}: {e}"
    row["wall_time"] = time.perf_counter() - t0
    row["skipped"] = False
    if row["status"] == "complete":
        with open(summary_path, "w") as fh:
            json.dump(row, fh, indent=1)
    return row


@dataclass
class EnsembleResult:
    """The table of an ensemble: one row per task, and the aggregate per case."""

    rows: list
    summary: list = field(default_factory=list)
    wall_time: float = 0.0
    out_dir: str = "."

    def failed(self) -> list:
        return [r for r in self.rows if r["status"] != "complete"]


def _aggregate(rows: list, vary_keys: list) -> list:
    from scipy import stats
    cases = {}
    for r in rows:
        if r["status"] != "complete":
            continue
        key = tuple((k, r[k]) for k in vary_keys)
        cases.setdefault(key, []).append(r)
    out = []
    for key, rs in cases.items():
        for q in QUANTITIES:
            vals = np.array([r[q] for r in rs if isinstance(r.get(q), (int, float)) and math.isfinite(r[q])])
            if vals.size == 0:
                continue
            n = vals.size
            mean = float(vals.mean())
            std = float(vals.std(ddof=1)) if n > 1 else float("nan")
            half = float(stats.t.ppf(0.975, n - 1) * std / math.sqrt(n)) if n > 1 else float("nan")
            out.append({**dict(key), "quantity": q, "unit": UNITS.get(q, ""), "n": n, "mean": mean,
                        "std": std, "ci95_low": mean - half, "ci95_high": mean + half})
    return out


def _write_outputs(res: EnsembleResult, vary_keys: list):
    d = res.out_dir
    cols = ["task", "seed", *vary_keys, "status", "error", "skipped", "wall_time", *QUANTITIES, "run_file"]
    with open(os.path.join(d, "tasks.csv"), "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=cols, extrasaction="ignore")
        w.writeheader()
        for r in res.rows:
            w.writerow(r)
    if res.summary:
        with open(os.path.join(d, "summary.csv"), "w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=list(res.summary[0].keys()))
            w.writeheader()
            for r in res.summary:
                w.writerow(r)
    with open(os.path.join(d, "summary.json"), "w") as fh:
        json.dump({"tasks": res.rows, "summary": res.summary, "wall_time": res.wall_time}, fh, indent=1)
    _plot(res, vary_keys)


def _plot(res: EnsembleResult, vary_keys: list):
    from matplotlib.figure import Figure
    done = [r for r in res.rows if r["status"] == "complete"]
    qs = [q for q in QUANTITIES if any(isinstance(r.get(q), (int, float)) for r in done)]
    if not qs:
        return
    fig = Figure(figsize=(3.2 * len(qs), 3.2))
    axes = fig.subplots(1, len(qs), squeeze=False)
    cases = sorted({tuple(r[k] for k in vary_keys) for r in done}, key=str)
    for ax, q in zip(axes[0], qs):
        data = [[r[q] for r in done if tuple(r[k] for k in vary_keys) == c and isinstance(r.get(q), (int, float))]
                for c in cases]
        ax.boxplot(data, showmeans=True)
        for i, vals in enumerate(data, start=1):
            ax.plot(np.full(len(vals), i) + np.linspace(-0.08, 0.08, len(vals)), vals, "k.", alpha=0.6)
        ax.set_xticks(range(1, len(cases) + 1), [",".join(map(str, c)) or "all" for c in cases],
                      rotation=30, fontsize=7)
        ax.set_title(f"{q} [{UNITS.get(q, '')}]", fontsize=9)
    fig.tight_layout()
    fig.savefig(os.path.join(res.out_dir, "distributions.png"), dpi=120)


def ensemble(scene, seeds, vary=None, out_dir="ensemble", scheduler=None, n_workers=None,
             numba_threads: int = 1, progress: bool = False) -> EnsembleResult:
    """Run every (seed, combination of ``vary``) of a scene as a Dask task.

    Parameters
    ----------
    scene : path of a scene TOML file (or a shipped scene name)
    seeds : iterable of int
    vary : dict "table.key" -> list of values (TOML values or "<number> <unit>" strings)
    out_dir : folder for the run files, ``tasks.csv``, ``summary.csv/json``, ``distributions.png``
    scheduler : address of a running Dask scheduler; None starts a ``LocalCluster``
        of ``n_workers`` (default ``cores // numba_threads``) processes with one thread each.
    numba_threads : Numba threads per task.
    """
    from .scene import builtin_scene_path, parse_scene
    path = os.fspath(scene)
    if not os.path.exists(path) and builtin_scene_path(path):
        path = builtin_scene_path(path)
    with open(path, "rb") as fh:
        data = tomllib.load(fh)
    base = os.path.dirname(os.path.abspath(path))
    parse_scene(copy.deepcopy(data), source=path, base=base)      # fail early on a bad scene
    vary = dict(vary or {})
    keys = list(vary)
    combos = [dict(zip(keys, vals)) for vals in itertools.product(*(vary[k] for k in keys))] or [{}]
    seeds = list(seeds)
    os.makedirs(out_dir, exist_ok=True)
    tasks = []
    for seed in seeds:
        for combo in combos:
            name = _task_name(seed, combo)
            tasks.append((name, seed, combo, _task_scene(data, seed, combo),
                          os.path.abspath(os.path.join(out_dir, name + ".h5"))))

    from dask.distributed import Client, LocalCluster, as_completed
    cluster = None
    t0 = time.perf_counter()
    if scheduler is None:
        workers = n_workers or max(1, (os.cpu_count() or 1) // max(1, numba_threads))
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                               dashboard_address=None, silence_logs=logging.ERROR)
        client = Client(cluster)
    else:
        client = Client(scheduler)
    rows = []
    try:
        futures = {client.submit(_run_task, t[3], base, t[4], numba_threads, pure=False, key=f"pdnet-{t[0]}"): t
                   for t in tasks}
        for fut in as_completed(futures):
            name, seed, combo, _, rpath = futures[fut]
            try:
                row = fut.result()
            except Exception as e:         # e.g. a worker that died
                row = {"run_file": rpath, "status": "failed", "error": f"{type(e).__name__}: {e}",
                       "wall_time": float("nan"), "skipped": False}
            row.update({"task": name, "seed": seed, **combo})
            rows.append(row)
            if progress:
                print(f"  {name}: {row['status']}{' (skipped)' if row.get('skipped') else ''}"
                      f"{' ' + row['error'] if row['error'] else ''}", flush=True)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    order = {t[0]: i for i, t in enumerate(tasks)}
    rows.sort(key=lambda r: order[r["task"]])
    res = EnsembleResult(rows, _aggregate(rows, keys), time.perf_counter() - t0, out_dir)
    _write_outputs(res, keys)
    return res
