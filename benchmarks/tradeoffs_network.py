"""The trade table's network rows, the plate rows that benchmarks/tradeoffs.py did not reach, and what
writing only the requested fields saves. Writes benchmarks/out/tradeoffs_network.json (same row format
as tradeoffs.json: the plot script reads both) and prints one line per row.

Scenes (helpers and row format from benchmarks/tradeoffs.py):
* network: ``pdnet.scenes.random_network((200, 200, 5) um, 40 fibres per face pair, 5 um, rng=1)``
  (3961 points after merging), delta = 20 um (143 neighbours per point: fibre crossings are dense),
  the paper's 3D constants (c = 0.6819 pg/(us^2 um^5), s00 = 0.00148, alpha = 1/4), no volume
  factor (a network has no lattice), grips on 25 um strips at +-1 um/us, to 0.8 us;
  the contact rows give the body ``lattice_constant = 5 um`` (the contact distance needs one);
* plate (the rows tradeoffs.py's run did not reach): m = 6, the paper's 3D constants on the layer,
  quasi-static ADR; with its own reference so that the errors are self-consistent;
* fields: the same run written to an HDF5 run file with ``fields_every = 0`` (series only) and with
  snapshots of all four fields (displacement, velocity, damage, force) at every output.

Usage: python benchmarks/tradeoffs_network.py [--only network,plate,fields]
"""
from __future__ import annotations

import argparse
import json
import math
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / "benchmarks"))
import tradeoffs as T  # noqa: E402

UM, US, RHO = T.UM, T.US, T.RHO


def network_sim(delta=20 * UM, contact=None, **kw):
    import pdnet
    from pdnet import scenes
    body, _ = scenes.random_network((200 * UM, 200 * UM, 5 * UM), 40, 5 * UM, rng=1)
    scenes.add_strips(body, 1, 25 * UM)
    if contact:
        body.lattice_constant = 5 * UM
    mat = pdnet.PMB(0.6819e27, delta, 0.00148, alpha=0.25, density=RHO)
    v0 = scenes.linear_profile(body, 1, 1.0, 25 * UM)
    return pdnet.Simulation(body, mat, [pdnet.Velocity("bottom", (0, -1.0, 0)), pdnet.Velocity("top", (0, 1.0, 0))],
                            initial_velocity=v0, volume_correction=False, contact=contact, **kw)


T.SCENES["network"] = (network_sim, 0.8 * US, 1, 200 * UM, 200 * UM * 5 * UM)


def quasi(scene, ref, step_time, tol=1e-4, max_iter=20000, label=None, **kw):
    from pdnet.quasistatic import quasi_static
    make, Tend, axis, L, area = T.SCENES[scene]
    qs = make(dt=1e-4 * US, **kw)
    t0 = time.perf_counter()
    q = quasi_static(qs, steps=int(round(Tend / step_time)), step_time=step_time, tol=tol, max_iter=max_iter)
    wall = time.perf_counter() - t0
    Fq = q.reaction[:, 1, axis]
    kq = int(np.argmax(Fq))
    sel = (Fq[:kq + 1] > 0.2 * Fq[kq]) & (Fq[:kq + 1] < 0.6 * Fq[kq])
    sep = 2 * q.displacement
    slope = float(np.polyfit(sep[:kq + 1][sel], Fq[:kq + 1][sel], 1)[0]) if sel.sum() >= 3 else float("nan")
    rq = {"scene": scene, "steps": int(q.iterations.sum()), "wall_s": wall, "mem_mb": T.memory(qs) / 1e6,
          "peak_N": float(Fq[kq]), "E_Pa": slope * (L - 2 * 25 * UM) / area,
          "damage": float(qs.damage().mean()), "load_steps": int(Fq.size), "converged": bool(q.converged),
          "series_t": q.displacement.tolist(), "series_F": Fq.tolist(), "points": qs.body.n,
          "bonds": qs.bonds.n_directed}
    rq["K_IC"] = T.k_ic(Fq[kq] / area, 0.2 * L, 0.5 * L)
    return T.row(label or f"quasi-static ADR ({Fq.size} load steps)", rq, ref)


def network_rows():
    import pdnet
    from pdnet import stability as S
    rows = []
    ref = T.run_case("network", dt=1e-4 * US)
    ref.pop("K_IC", None)                       # no crack in this network: no K_IC
    rows.append(T.row("reference: dt = 1e-4 us", ref, ref))
    base = network_sim(dt=1e-4 * US)
    sa, crit = base.dt_bound, S.critical_time_step(base)
    print(f"network: {base.body.n} points, {base.bonds.n_directed} directed bonds; Silling-Askari bound "
          f"{sa / US:.4g} us, von Neumann limit {crit / US:.4g} us (ratio {crit / sa:.3f})", flush=True)
    rows.append({"scene": "network", "label": "_bounds", "sa_s": sa, "crit_s": crit})
    for dt, lab in ((1e-3 * US, "dt = 1e-3 us"), (1e-2 * US, "dt = 1e-2 us"),
                    (0.5 * sa, "dt = 0.5 x Silling-Askari"), (0.8 * sa, "dt = 0.8 x SA (default)"),
                    (0.8 * crit, "dt = 0.8 x power limit"), (0.95 * crit, "dt = 0.95 x power limit")):
        try:
            r = T.run_case("network", dt=dt)
            r.pop("K_IC", None)
            rows.append(T.row(lab, r, ref))
        except pdnet.BlowUpError as e:
            print(f"network {lab}: blow-up ({e})", flush=True)
            rows.append({"scene": "network", "label": lab, "blowup": str(e)})
    for lab, kw in (("float32", {"precision": "float32"}), ("compact broken bonds", {"compact": True}),
                    ("contact on", {"contact": True}), ("contact auto", {"contact": "auto"}),
                    ("delta = 15 um", {"delta": 15 * UM})):
        r = T.run_case("network", dt=1e-4 * US, **kw)
        r.pop("K_IC", None)
        rows.append(T.row(lab, r, ref))
    r = quasi("network", ref, 0.01 * US)
    r.pop("K_IC", None)
    rows.append(r)
    return rows


def plate_rows():
    rows = []
    ref = T.run_case("plate", dt=1e-4 * US)
    rows.append(T.row("reference: dt = 1e-4 us (rerun)", ref, ref))
    rows.append(T.row("m = 6 at dx = 5 um (delta = 30 um)", T.run_case("plate", dt=1e-4 * US, delta=30 * UM), ref))
    rows.append(T.row("3D constants on one layer (paper)", T.run_case("plate", dt=1e-4 * US, model="3d"), ref))
    rows.append(quasi("plate", ref, 0.01 * US))
    return rows


def fields_rows():
    """Wall time and file size of one run written with series only vs all fields at every output."""
    rows = []
    for scene, make in (("network", network_sim), ("plate", T.plate_sim)):
        steps, every = 800, 4                       # dt = 1e-3 us to 0.8 us, 200 outputs
        out = {}
        for lab, fe, fields in (("series only (fields_every = 0)", 0, ()),
                                ("damage snapshots every output", every, ("damage",)),
                                ("all 4 fields every output", every, ("displacement", "velocity", "damage", "force"))):
            best, size = math.inf, 0
            for _ in range(2):
                with tempfile.TemporaryDirectory() as tmp:
                    path = os.path.join(tmp, "run.h5")
                    sim = make(dt=1e-3 * US)
                    t0 = time.perf_counter()
                    sim.run(steps=steps, every=every, output=path, fields_every=fe, fields=fields or ("damage",))
                    best = min(best, time.perf_counter() - t0)
                    size = os.path.getsize(path)
            sim2 = make(dt=1e-3 * US)
            t0 = time.perf_counter()
            sim2.run(steps=steps, every=every)
            nofile = time.perf_counter() - t0
            out[lab] = (best, size)
            r = {"scene": scene, "label": f"fields: {lab}", "wall_s": best, "file_mb": size / 1e6,
                 "no_file_wall_s": nofile, "points": sim.body.n, "steps": steps, "outputs": steps // every + 1}
            rows.append(r)
            print(f"{scene:8s} fields: {lab:34s} {best:7.2f} s  file {size / 1e6:8.2f} MB  "
                  f"(same run without a file {nofile:.2f} s; {sim.body.n} points, {steps // every + 1} outputs)",
                  flush=True)
    return rows


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--only", default="network,plate,fields")
    args = ap.parse_args()
    T.OUT.mkdir(parents=True, exist_ok=True)
    T.fibre_sim(dt=1e-4 * US, precision="float32", compact=True, contact="auto").run(steps=3, every=1)
    path = T.OUT / "tradeoffs_network.json"
    rows = json.loads(path.read_text()) if path.exists() else []
    for part in args.only.split(","):
        new = {"network": network_rows, "plate": plate_rows, "fields": fields_rows}[part]()
        kind = "fields" if part == "fields" else None
        # replace the rows of this part from an earlier run
        rows = [r for r in rows if not _part_of(r, part)] + new
        path.write_text(json.dumps(rows))
    print(f"wrote {path}")


def _part_of(r, part):
    if part == "fields":
        return r.get("label", "").startswith("fields:")
    return r["scene"] == part and not r.get("label", "").startswith("fields:")


if __name__ == "__main__":
    main()
