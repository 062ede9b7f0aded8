"""Speed and first results of the implicit fracture solver on fibre mats (docs/fracture.md).

1. The quick random mat (random2d, 100 x 100 x 5 um, d_f 2.5 um, phi 0.2, grips of 10 um: the
   pipeline's quick mat, about 5 400 points) with a centre crack a/W = 0.4, to complete failure:
   the implicit solver (pdnet.protocols.fracture_mat), the dynamic pull at the pipeline's rate
   (pdnet.protocols.pull_mat, 20 wave transits to 2 x the failure strain, to 3 x it) and the ADR
   event solver (pdnet.protocols.break_quasi_static, 30 load steps to 3 x the failure strain,
   stopped after --adr-limit seconds): wall times in one run, with the load average.
2. The cost per event against the mat's size (intact and notched mats of 50 ... 400 um; --quick:
   up to 100 um).
3. Notch sensitivity of the quick mat: sigma_N / sigma_0 over (1 - a/W) at a/W = 0.4 and the ratio
   of K_Q at a/W = 0.2 and 0.4 (3 seeds).

    .venv/bin/python benchmarks/mat_fracture.py [--quick]

The last line:
``mat fracture: quasi-static quick mat X s, dynamic Y s, notch sensitivity N, K_Q a/W 0.2 / 0.4 R, size effect K_IC_inf K MPa m^0.5 c_f C um``
(K and C from the last run of benchmarks/size_effect.py, benchmarks/data/size_effect.json, or none).
"""
from __future__ import annotations

import argparse
import json
import math
import multiprocessing as mp
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from pdnet.protocols import break_quasi_static, fracture_mat, pull_mat  # noqa: E402
from pdnet.scenes import centre_crack  # noqa: E402
from pdnet.scenes.mats import FibreProperties, fibre_mat  # noqa: E402

FIBRE = FibreProperties(E=2.6e9, strength=53.96e6, G0=0.365, density=1250.0)
HERE = os.path.dirname(os.path.abspath(__file__))


def mat(D, seed=1, a_over_W=0.0):
    size = (D, D, 5e-6)
    crack = centre_crack(size, a_over_W * D, 90.0) if a_over_W > 0 else None
    return fibre_mat(size, FIBRE, diameter=2.5e-6, phi=0.2, rng=seed, grip_width=0.1 * D,
                     cracks=[crack] if crack else []), crack


def _adr(D, limit, q):
    m, _ = mat(D, 1, 0.4)
    t0 = time.perf_counter()
    r = break_quasi_static(m, max_strain=3 * FIBRE.failure_strain, steps=30, tol=1e-6)
    q.put(time.perf_counter() - t0)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--quick", action="store_true", help="the quick mats only (under 3 minutes)")
    p.add_argument("--adr-limit", type=float, default=120.0, help="seconds given to break_quasi_static")
    a = p.parse_args(argv)
    print(f"load average before: {os.getloadavg()[0]:.2f}")
    D = 100e-6
    # 1. the quick notched mat to complete failure, three ways
    m, crack = mat(D, 1, 0.4)
    t0 = time.perf_counter()
    qs = fracture_mat(m, crack=crack)
    X = time.perf_counter() - t0
    rate = 2 * FIBRE.failure_strain / (20 * D / FIBRE.wave_speed)
    t0 = time.perf_counter()
    dyn = pull_mat(m, strain_rate=rate, max_strain=3 * FIBRE.failure_strain, every=20)
    Y = time.perf_counter() - t0
    q = mp.get_context("fork").Queue()
    proc = mp.get_context("fork").Process(target=_adr, args=(D, a.adr_limit, q))
    t0 = time.perf_counter()
    proc.start()
    proc.join(a.adr_limit)
    if proc.is_alive():
        proc.terminate()
        proc.join()
        adr = f"did not finish in {a.adr_limit:.0f} s"
        adr_ratio = f"> {a.adr_limit / X:.1f}x"
    else:
        t_adr = q.get()
        adr = f"{t_adr:.1f} s"
        adr_ratio = f"{t_adr / X:.1f}x"
    print(f"quick mat a/W 0.4 ({m.body.n} points, {qs.run.network.n_pairs} bonds) to complete failure:")
    print(f"  implicit: {X:.1f} s, {qs.run.extra['events']} events, {qs.run.factorisations} factorisations, "
          f"peak {qs.peak_stress / 1e6:.3f} MPa at strain {qs.peak_strain:.4f}, stopped: {qs.run.stopped}")
    print(f"  dynamic pull: {Y:.1f} s ({dyn.steps} steps), peak {dyn.peak[0] / 1e6:.3f} MPa; "
          f"{Y / X:.1f}x the implicit time")
    print(f"  break_quasi_static (ADR): {adr}; {adr_ratio} the implicit time")
    # 2. cost per event against size
    sizes = [50e-6, 100e-6] if a.quick else [50e-6, 100e-6, 200e-6, 400e-6]
    print("\n| D [um] | points | bonds | events (to 0.5 peak) | factorisations | wall [s] | ms per event |")
    print("|---|---|---|---|---|---|---|")
    for Ds in sizes:
        ms, cr = mat(Ds, 1, 0.4)
        t0 = time.perf_counter()
        r = fracture_mat(ms, crack=cr, stop_fraction=0.5)
        w = time.perf_counter() - t0
        ev = r.run.extra["events"]
        print(f"| {Ds * 1e6:.0f} | {ms.body.n} | {r.run.network.n_pairs} | {ev} | {r.run.factorisations} | {w:.1f} | "
              f"{1e3 * w / max(ev, 1):.1f} |")
    # 3. notch sensitivity of the quick mat (3 seeds)
    s0, s2, s4, k2, k4 = [], [], [], [], []
    for seed in (1, 2, 3):
        s0.append(fracture_mat(mat(D, seed)[0], stop_fraction=0.5).peak_stress)
        for r_, s, k in ((0.2, s2, k2), (0.4, s4, k4)):
            mm, cr = mat(D, seed, r_)
            res = fracture_mat(mm, crack=cr, stop_fraction=0.5)
            s.append(res.peak_stress)
            k.append(res.K_Q)
    N = float(np.mean(s4) / np.mean(s0) / 0.6)
    R = float(np.mean(k2) / np.mean(k4))
    print(f"\nquick mat, 3 seeds: sigma_0 {np.mean(s0) / 1e6:.3f} +- {np.std(s0, ddof=1) / 1e6:.3f} MPa, "
          f"sigma_N(0.2) {np.mean(s2) / 1e6:.3f}, sigma_N(0.4) {np.mean(s4) / 1e6:.3f} MPa; "
          f"K_Q(0.2) {np.mean(k2) / 1e6:.4f}, K_Q(0.4) {np.mean(k4) / 1e6:.4f} MPa m^0.5")
    K = C = "none"
    path = os.path.join(HERE, "data", "size_effect.json")
    if os.path.exists(path):
        with open(path) as fh:
            fit = json.load(fh)["results"]["random2d"]["analysis"]["fit"]
        if fit["slope_ok"] and math.isfinite(fit["K_IC"]):
            K, C = f"{fit['K_IC'] / 1e6:.4f}", f"{fit['c_f'] * 1e6:.0f}"
    print(f"load average after: {os.getloadavg()[0]:.2f}")
    print(f"mat fracture: quasi-static quick mat {X:.1f} s, dynamic {Y:.1f} s, notch sensitivity {N:.3f}, "
          f"K_Q a/W 0.2 / 0.4 {R:.3f}, size effect K_IC_inf {K} MPa m^0.5 c_f {C} um")


if __name__ == "__main__":
    main()
