"""Speed-up of an ensemble on a Dask LocalCluster over running the same tasks one after another.

The same tasks (seeds x values of s00 on a small pre-cracked plate) are run
(a) serially in this process with 1 Numba thread, (b) serially with all Numba
threads, and (c) as an ensemble on a LocalCluster of `cores` workers x 1 thread.
Prints wall times and the speed-ups; the cluster start-up is included in (c).

Usage: python benchmarks/ensemble_speedup.py [--tasks 8] [--steps 50000]
"""
from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

SCENE = """
[body]
kind = "plate"
width = "100 um"
height = "100 um"
thickness = "5 um"
spacing = "5 um"
[material]
c = "174.5664 pg/(us^2 um^5)"
horizon = "15 um"
s00 = 0.00296
density = "1250 kg/m^3"
[[crack]]
p0 = ["30 um", "50 um"]
p1 = ["70 um", "50 um"]
[loading]
axis = "y"
strip = "15 um"
speed = "2 um/us"
[solver]
steps = %d
[output]
every = 50
"""


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--tasks", type=int, default=8)
    ap.add_argument("--steps", type=int, default=50000)
    args = ap.parse_args()
    import numba
    from pdnet import ensemble
    from pdnet.ensembles import _run_task, _task_scene
    import tomllib
    with tempfile.TemporaryDirectory() as tmp:
        scene = Path(tmp) / "s.toml"
        scene.write_text(SCENE % args.steps)
        data = tomllib.loads(scene.read_text())
        s00s = [0.00296 * (1 + 0.05 * k) for k in range(args.tasks)]
        times = {}
        for label, threads in (("serial, 1 numba thread", 1), (f"serial, {numba.config.NUMBA_NUM_THREADS} numba threads",
                                                               numba.config.NUMBA_NUM_THREADS)):
            d = Path(tmp) / label.replace(" ", "_").replace(",", "")
            d.mkdir()
            _run_task(_task_scene(data, 0, {"material.s00": s00s[0]}), tmp, str(d / "warm.h5"), threads)
            t0 = time.perf_counter()
            for k, s in enumerate(s00s):
                row = _run_task(_task_scene(data, 0, {"material.s00": s}), tmp, str(d / f"t{k}.h5"), threads)
                assert row["status"] == "complete", row["error"]
            times[label] = time.perf_counter() - t0
        t0 = time.perf_counter()
        res = ensemble(scene, [0], {"material.s00": s00s}, out_dir=str(Path(tmp) / "ens"))
        times["dask LocalCluster"] = time.perf_counter() - t0
        assert not res.failed()
    print(f"{args.tasks} tasks of {args.steps} steps, {os.cpu_count()} cores")
    base = times["serial, 1 numba thread"]
    for label, t in times.items():
        print(f"{label:32s} {t:7.2f} s   speed-up vs serial 1 thread {base / t:.2f}x")


if __name__ == "__main__":
    main()
