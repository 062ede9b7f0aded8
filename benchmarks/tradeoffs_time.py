"""Time every dynamic row of benchmarks/data/tradeoffs.json on this machine and store the quiet figures.

    python benchmarks/tradeoffs_time.py            # times, prints, writes the data file if quiet
    python benchmarks/tradeoffs_time.py --dry-run  # times and prints only

Each row of the trade table (``trades``) is the scene and setting of ``benchmarks/tradeoffs.py``
(``run_case``: fibre, plate, network of ``tradeoffs_network.py``); this script reruns each dynamic row
on one Numba thread, best of 3 (``run_case``'s rule: repeated while a run takes under 2 s), and
writes its wall time into ``wall_s_quiet`` (two settings in one row: ``a / b``). Quasi-static rows keep
what they have. A time is only written when the machine was quiet: the 1-minute load average below
``--max-load`` (default 0.3) plus 1 (this process, one busy thread) before and after the row.
Otherwise the row keeps its old value and the script says which rows it skipped. The physics of a
row (peak, E, K_IC, damage, steps) is not touched here: those are ``tradeoffs.py``'s; the script
checks that the step count it ran is the row's and stops if not. Then run
``python benchmarks/tradeoffs_doc.py`` to rewrite docs/tradeoffs.md.
"""
from __future__ import annotations

import argparse
import json
import os
import re
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
DATA = HERE / "data" / "tradeoffs.json"


def settings(scene: str, setting: str, T):
    """The run_case keyword sets of one row (a list: 'a / b' rows have two), or None (not dynamic)."""
    from pdnet import stability as S
    US, UM = T.US, T.UM
    s = setting
    if s.startswith("quasi-static"):
        return None
    ref = {"dt": 1e-4 * US}
    if s.startswith("reference"):
        return [ref]
    m = re.match(r"dt = (1e-[0-9]) us", s)
    if m and "window" not in s:
        return [{"dt": float(m.group(1)) * US}]
    if s.startswith("dt = 1e-6 us"):
        w = 2e-3 * US if scene == "fibre" else 1e-3 * US
        return [{"dt": 1e-6 * US, "window": w, "repeat": False}]
    m = re.match(r"dt = ([0-9.]+) x (SA|power limit)", s)
    if m:
        base = T.SCENES[scene][0](dt=1e-4 * US)
        bound = base.dt_bound if m.group(2) == "SA" else S.critical_time_step(base)
        return [{"dt": float(m.group(1)) * bound}]
    if s == "float32":
        return [dict(ref, precision="float32")]
    if s == "no volume factor":
        return [dict(ref, volume_correction=False)]
    if s.startswith("contact on / auto"):
        return [dict(ref, contact=True), dict(ref, contact="auto")]
    if s == "compaction":
        return [dict(ref, compact=True)]
    m = re.match(r"dx = ([0-9.]+) um", s)
    if m:
        return [dict(ref, dx=float(m.group(1)) * UM)]
    m = re.match(r"m = ([0-9]+) at dx = 5 um", s)
    if m:
        return [dict(ref, delta=5 * int(m.group(1)) * UM)]
    m = re.match(r"m = ([0-9]+) / m = ([0-9]+)", s)
    if m:
        return [dict(ref, delta=5 * int(m.group(1)) * UM), dict(ref, delta=5 * int(m.group(2)) * UM)]
    if s.startswith("3D constants"):
        return [dict(ref, model="3d")]
    if s.startswith("1D bar"):
        return [dict(ref, model="1d")]
    m = re.match(r"delta = ([0-9.]+) um", s)
    if m:
        return [dict(ref, delta=float(m.group(1)) * UM)]
    raise SystemExit(f"tradeoffs_time: no settings known for row {scene!r} / {setting!r}")


def fmt(t: float) -> str:
    return f"{t:.3g}"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--dry-run", action="store_true", help="print only, do not write the data file")
    ap.add_argument("--max-load", type=float, default=0.3,
                    help="load average allowed besides this process (before and after each row)")
    ap.add_argument("--only", default="", help="comma-separated scenes (default: all)")
    a = ap.parse_args(argv)
    import numba
    numba.set_num_threads(1)
    import tradeoffs_network  # noqa: F401  (registers the network scene of the table in tradeoffs.SCENES)
    import tradeoffs as T
    from pdnet import BlowUpError
    data = json.loads(DATA.read_text())
    only = set(filter(None, a.only.split(",")))
    print(f"load average before: {os.getloadavg()}", flush=True)
    T.run_case("fibre", dt=1e-3 * T.US, repeat=False)          # compile the kernels outside the timings
    skipped, written = [], 0
    for row in data["trades"]:
        scene, setting = row["scene"], row["setting"]
        if only and scene not in only:
            continue
        kws = settings(scene, setting, T)
        if kws is None or row["note"].startswith("blow-up"):
            continue
        before = os.getloadavg()[0]
        walls = []
        for kw in kws:
            try:
                r = T.run_case(scene, **kw)
            except BlowUpError as e:
                raise SystemExit(f"tradeoffs_time: {scene} / {setting}: the run now blows up ({e}); "
                                 "the row's numbers are not this engine's: remeasure it with tradeoffs.py")
            walls.append(r["wall_s"])
            steps = str(r["steps"])
            if len(kws) == 1 and row["steps"] and row["steps"].replace(" ", "") != steps:
                raise SystemExit(f"tradeoffs_time: {scene} / {setting}: ran {steps} steps, the row says "
                                 f"{row['steps']}: the row's settings are not these")
        after = os.getloadavg()[0]
        quiet = before < a.max_load + 1.0 and after < a.max_load + 1.0
        value = " / ".join(fmt(w) for w in walls)
        print(f"{scene:8s} {setting[:60]:60s} {value:>14s} s  load {before:.2f} -> {after:.2f}"
              f"{'' if quiet else '  (not quiet: not written)'}", flush=True)
        if quiet:
            row["wall_s_quiet"] = value
            written += 1
            # a window row's estimate of the whole run: the window's time per step x the run's steps
            m = re.match(r"full run ([0-9.e+]+) steps, ~[0-9.]+ s est\.", row["note"])
            if m and len(walls) == 1:
                est = walls[0] / int(row["steps"]) * float(m.group(1))
                row["note"] = f"full run {m.group(1)} steps, ~{est:.0f} s est."
        else:
            skipped.append(f"{scene} / {setting}")
    print(f"load average after: {os.getloadavg()}")
    if skipped:
        print(f"{len(skipped)} rows not quiet, kept as they were: " + "; ".join(skipped))
    if not a.dry_run and written:
        data.setdefault("timing", {})["trades"] = (
            f"wall times of the dynamic rows on one Numba thread, best of 3 under 2 s, 1-minute load average "
            f"< {a.max_load} + 1 (this process) before and after each row ({time.strftime('%Y-%m-%d')}, benchmarks/tradeoffs_time.py)")
        tmp = DATA.with_suffix(".json.part")
        tmp.write_text(json.dumps(data, indent=1) + "\n")
        os.replace(tmp, DATA)
        print(f"wrote {written} wall times into {DATA}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
