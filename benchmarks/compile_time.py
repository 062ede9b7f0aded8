"""What the first run on a fresh install pays for Numba's compilation, and what a warm start costs.

Runs a command of the CLI (default: ``pdnet paper``, the quick report, into a temporary folder)
twice in fresh processes that share a new, empty Numba cache folder (``NUMBA_CACHE_DIR``): the first
compiles every kernel it calls and writes the cache, the second loads it. For each run prints the
wall time, the time spent in Numba's compiler (its ``numba:compile`` events; the time of the
outermost ones, so a nested compilation's time counts once) and the number of compilations (every
one, nested ones included), and names each function compiled for more than one signature in the
process (the step loop's row loops in the two vector widths where a run uses both; any other is a
kernel compiled twice for argument types that could have been one); then the Numba thread count
and the load average before and after.

Usage: python benchmarks/compile_time.py [--job paper|plate]
"""
from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]

# the child: the CLI's own main, with a listener on Numba's compile events
CHILD = """
import sys, time
from numba.core import event
state = {"depth": 0, "seconds": 0.0, "count": 0, "t0": 0.0}
signatures = {}
class Compiles(event.Listener):
    def on_start(self, ev):
        if state["depth"] == 0:
            state["t0"] = time.perf_counter()
        state["depth"] += 1
        state["count"] += 1
    def on_end(self, ev):
        state["depth"] -= 1
        if state["depth"] == 0:
            state["seconds"] += time.perf_counter() - state["t0"]
        d = ev.data["dispatcher"]
        signatures.setdefault(id(d), [d.py_func.__qualname__, 0])[1] += 1
event.register("numba:compile", Compiles())
from pdnet.cli import main
t0 = time.perf_counter()
status = main(sys.argv[1:])
again = ",".join(f"{name}x{n}" for name, n in signatures.values() if n > 1) or "-"
print(f"RESULT {time.perf_counter() - t0:.2f} {state['seconds']:.2f} {state['count']} {again}", file=sys.stderr)
sys.exit(status)
"""

JOBS = {"paper": ["paper", "-o", "{out}/report"],
        "plate": ["run", "plate", "-o", "{out}/plate.h5", "--quiet"]}
LABELS = {"paper": "pdnet paper (quick)", "plate": "pdnet run plate"}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--job", choices=sorted(JOBS), default="paper")
    args = p.parse_args(argv)
    threads = os.environ.get("NUMBA_NUM_THREADS", f"{os.cpu_count()} (all cores)")
    print(f"load before: {os.getloadavg()[0]:.2f}; NUMBA_NUM_THREADS {threads}")
    with tempfile.TemporaryDirectory() as tmp:
        path = os.pathsep.join(p for p in (str(REPO), os.environ.get("PYTHONPATH", "")) if p)
        env = dict(os.environ, NUMBA_CACHE_DIR=os.path.join(tmp, "numba-cache"), PYTHONPATH=path)
        for run in ("cold (empty cache)", "warm (cache written)"):
            out = tempfile.mkdtemp(dir=tmp)
            cmd = [a.format(out=out) for a in JOBS[args.job]]
            res = subprocess.run([sys.executable, "-c", CHILD, *cmd], env=env, capture_output=True, text=True)
            line = next((ln for ln in res.stderr.splitlines() if ln.startswith("RESULT ")), None)
            if res.returncode != 0 or line is None:
                print(res.stderr[-2000:], file=sys.stderr)
                return 1
            wall, seconds, count, again = line.split()[1:]
            print(f"{LABELS[args.job]}, {run}: {float(wall):.1f} s wall, "
                  f"{float(seconds):.1f} s compiling ({count} compilations); "
                  f"compiled for more than one signature: {again.replace(',', ', ')}")
    print(f"load after: {os.getloadavg()[0]:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
