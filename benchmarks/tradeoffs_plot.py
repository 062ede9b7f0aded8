"""Plots for docs/tradeoffs.md from the JSON the trade-off benchmarks write.

Reads benchmarks/out/tradeoffs.json (benchmarks/tradeoffs.py) and tradeoffs_network.json
(benchmarks/tradeoffs_network.py); rows that tradeoffs.py printed to benchmarks/out/tradeoffs.log
but did not reach its JSON (it writes the JSON after each complete scene) are read back from the log
lines (errors, steps, time; no force curves). Writes:

(tradeoffs_network.log is read the same way, for a run stopped before it wrote its JSON.)

* docs/figures/tradeoffs_knobs.png: per scene, |error| of peak force, E, K_IC, damage against the
  wall time of the row relative to the reference (each knob labelled);
* docs/figures/tradeoffs_dt.png: |error| against the number of steps for the time-step sweep;
* docs/figures/tradeoffs_curves.png: grip force against time (dynamic rows) / against grip travel
  (quasi-static, plotted at the time the dynamic run has that travel) for a few rows per scene.

Usage: python benchmarks/tradeoffs_plot.py
"""
from __future__ import annotations

import json
import math
import re
import sys
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
OUT = REPO / "benchmarks" / "out"
FIG = REPO / "docs" / "figures"
QTY = (("peak_N", "peak force"), ("E_Pa", "E"), ("K_IC", "K_IC"), ("damage", "mean damage"))

LINE = re.compile(r"^(?P<scene>fibre|plate|network)\s+(?P<label>.+?)\s+peak\s+(?P<peak>[-+0-9.eE]+) nN \(\s*(?P<ep>[-+0-9.na]+)%\)"
                  r"\s+E\s+(?P<E>[-+0-9.eEna]+) GPa \(\s*(?P<eE>[-+0-9.na]+)%\)"
                  r"(?:\s+K_IC\s+(?P<K>[-+0-9.eE]+) MPa m\^1/2 \(\s*(?P<eK>[-+0-9.na]+)%\))?"
                  r"\s+damage (?P<d>[0-9.]+) \(\s*(?P<ed>[-+0-9.na]+)%\)\s+(?P<steps>\d+) steps\s+(?P<wall>[0-9.]+) s\s+(?P<mem>[0-9.]+) MB")


def _f(s):
    return float(s) if s is not None else float("nan")


def rows_from_log(path):
    rows = []
    if not path.exists():
        return rows
    for line in path.read_text().splitlines():
        m = LINE.match(line)
        if not m:
            continue
        err = {"peak_N": _f(m["ep"]) / 100, "E_Pa": _f(m["eE"]) / 100, "K_IC": _f(m["eK"]) / 100,
               "damage": _f(m["ed"]) / 100}
        rows.append({"scene": m["scene"], "label": m["label"].strip(), "err": err, "steps": int(m["steps"]),
                     "wall_s": float(m["wall"]), "mem_mb": float(m["mem"]), "peak_N": float(m["peak"]) * 1e-9,
                     "from_log": True})
    return rows


def load():
    rows = []
    for name in ("tradeoffs.json", "tradeoffs_network.json"):
        p = OUT / name
        if p.exists():
            rows += [dict(r, src=name) for r in json.loads(p.read_text()) if "err" in r]
    have = {(r["scene"], r["label"]) for r in rows}
    for log in ("tradeoffs.log", "tradeoffs_network.log"):
        new = [r for r in rows_from_log(OUT / log) if (r["scene"], r["label"]) not in have]
        have |= {(r["scene"], r["label"]) for r in new}
        rows += [dict(r, src=log) for r in new]
    # the plate's rerun reference (41.5 s, an unexplained slow first run) is replaced by its warm re-timing
    rows = [r for r in rows if r["label"] != "reference: dt = 1e-4 us (rerun)"]
    return rows


def ref_time(rs, r):
    """Wall time of the reference measured in the same run (file) as row r: the wall-time ratio is only
    meaningful within one run (the loaded log rows vs the quiet tradeoffs_network.json rows)."""
    refs = [q for q in rs if is_ref(q) and q.get("src") == r.get("src")] or [q for q in rs if is_ref(q)]
    return refs[0]["wall_s"] if refs else 1.0


def is_ref(r):
    return r["label"].startswith("reference")


def main():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    rows = load()
    scenes = [s for s in ("fibre", "plate", "network") if any(r["scene"] == s for r in rows)]
    if not scenes:
        print("no rows: run benchmarks/tradeoffs.py first")
        return 1
    FIG.mkdir(parents=True, exist_ok=True)
    floor = 1e-6

    # -------- error vs relative cost, each knob
    fig, axes = plt.subplots(1, len(scenes), figsize=(6.2 * len(scenes), 5.2), squeeze=False)
    for ax, sc in zip(axes[0], scenes):
        rs = [r for r in rows if r["scene"] == sc and "window" not in r["label"]]
        refs = [r for r in rs if is_ref(r)]
        t_ref = refs[0]["wall_s"] if refs else 1.0
        for (q, name), mk in zip(QTY, "osD^"):
            xs, ys = [], []
            for r in rs:
                e = r["err"].get(q, float("nan"))
                if e is None or not math.isfinite(e) or is_ref(r):
                    continue
                xs.append(r["wall_s"] / ref_time(rs, r))
                ys.append(max(abs(e), floor))
            if xs:
                ax.scatter(xs, ys, marker=mk, label=name, alpha=0.75)
        for r in rs:
            if is_ref(r):
                continue
            e = r["err"].get("peak_N", float("nan"))
            if e is not None and math.isfinite(e):
                ax.annotate(r["label"][:26], (r["wall_s"] / ref_time(rs, r), max(abs(e), floor)), fontsize=6,
                            xytext=(3, 2), textcoords="offset points")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.axhline(0.01, color="k", lw=0.6, ls=":")
        ax.set_xlabel("wall time / the same run's reference wall time (one thread)")
        ax.set_ylabel(f"|relative error| (floored at {floor:g})")
        ax.set_title(f"{sc}: error vs cost per knob (reference dt = 1e-4 us)")
        ax.legend(fontsize=7, loc="lower left")
    fig.tight_layout()
    fig.savefig(FIG / "tradeoffs_knobs.png", dpi=110)
    plt.close(fig)

    # -------- dt sweep: error vs steps
    fig, axes = plt.subplots(1, len(scenes), figsize=(5.2 * len(scenes), 4.3), squeeze=False)
    for ax, sc in zip(axes[0], scenes):
        rs = sorted([r for r in rows if r["scene"] == sc and r["label"].startswith("dt") and "window" not in r["label"]],
                    key=lambda r: r["steps"])
        for (q, name), mk in zip(QTY, "osD^"):
            pts = [(r["steps"], abs(r["err"][q])) for r in rs
                   if r["err"].get(q) is not None and math.isfinite(r["err"][q])]
            if pts:
                ax.loglog(*zip(*[(s, max(e, floor)) for s, e in pts]), mk + "-", label=name)
        for r in rs:
            ax.annotate(r["label"].replace("dt = ", ""), (r["steps"], max(abs(r["err"]["peak_N"]), floor)),
                        fontsize=6, xytext=(3, 3), textcoords="offset points")
        ax.axhline(0.01, color="k", lw=0.6, ls=":")
        ax.set_xlabel("steps to the end of the run (cost)")
        ax.set_ylabel("|relative error| vs dt = 1e-4 us")
        ax.set_title(f"{sc}: time step")
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(FIG / "tradeoffs_dt.png", dpi=110)
    plt.close(fig)

    # -------- force curves
    fig, axes = plt.subplots(1, len(scenes), figsize=(5.2 * len(scenes), 4.3), squeeze=False)
    for ax, sc in zip(axes[0], scenes):
        rs = [r for r in rows if r["scene"] == sc and "series_F" in r and "window" not in r["label"]]
        keep = [r for r in rs if is_ref(r) or r["label"].startswith(("dt = 1e-3", "dt = 0.8 x SA", "quasi",
                                                                        "float32", "no volume", "3D", "m = "))]
        for r in keep:
            t = np.asarray(r["series_t"]) * 1e6
            F = np.asarray(r["series_F"]) * 1e9
            if r["label"].startswith("quasi"):
                t = t              # grip travel [m] x 1e6 = um = the time in us at 1 um/us
            ax.plot(t, F, lw=1.8 if is_ref(r) else 0.9, label=r["label"][:30])
        ax.set_xlabel("time [us] (quasi-static: grip travel [um], = time at 1 um/us)")
        ax.set_ylabel("grip force [nN]")
        ax.set_title(sc)
        ax.legend(fontsize=6)
    fig.tight_layout()
    fig.savefig(FIG / "tradeoffs_curves.png", dpi=110)
    plt.close(fig)
    print(f"{len(rows)} rows ({sum(1 for r in rows if r.get('from_log'))} from the log); wrote "
          + ", ".join(str(FIG / n) for n in ("tradeoffs_knobs.png", "tradeoffs_dt.png", "tradeoffs_curves.png")))
    return 0


if __name__ == "__main__":
    sys.exit(main())
