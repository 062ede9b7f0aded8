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


def fields_rows(which=("network", "plate")):
    """Wall time and file size of one run written with series only vs all fields at every output."""
    rows = []
    for scene, make in (("network", network_sim), ("plate", T.plate_sim)):
        if scene not in which:
            continue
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


def plate_time_rows():
    """Re-times the plate's reference and its bitwise-equal knobs after a few steps of every path they
    use (the first plate run of the `--only plate` rerun took 41.5 s against 3.6 s warm; cause not
    found, not the kernel compile: Numba's disk cache held the kernels)."""
    rows = []
    kws = (("reference: dt = 1e-4 us (timed warm)", {}), ("float32 (timed warm)", {"precision": "float32"}),
           ("compact broken bonds (timed warm)", {"compact": True}), ("contact on (timed warm)", {"contact": True}),
           ("contact auto (timed warm)", {"contact": "auto"}), ("no volume factor (timed warm)", {"volume_correction": False}))
    for _, kw in kws:                                   # compile: a few steps of each
        T.plate_sim(dt=1e-4 * US, **kw).run(steps=3, every=1)
    ref = T.run_case("plate", dt=1e-4 * US)
    for lab, kw in kws:
        r = ref if not kw else T.run_case("plate", dt=1e-4 * US, **kw)
        r = T.row(lab, r, ref)
        r["scene_group"] = "plate_times"
        rows.append(r)
    return rows


def thick_plate_sim(layers=3, model="3d", **kw):
    """The plate scene ``layers`` x 5 um thick: 3D PMB (from_bulk, volume factor on) on ``layers`` layers
    of points, or the single-layer 2D plane-stress PMB of the same thickness t = layers x 5 um."""
    import pdnet
    from pdnet import scenes
    dx, size, delta, t = 5 * UM, 200 * UM, 20 * UM, layers * 5 * UM
    if model == "3d":
        body = scenes.block((size, size, t), dx)
        mat = pdnet.PMB.from_bulk(K=1.5424e9, G0=T.G0, horizon=delta, density=RHO)
    else:
        body = scenes.block((size, size, dx), dx)
        body.volumes[:] = t * dx * dx
        mat = pdnet.PMB.plane_stress(E=T.E_PLA, G0=T.G0, thickness=t, horizon=delta, density=RHO)
    body.cracks.append(pdnet.BandCrack((0.5 * size, 0.5 * size), 0.2 * size))
    scenes.add_strips(body, 1, 25 * UM)
    v0 = scenes.linear_profile(body, 1, 1.0, 25 * UM)
    return pdnet.Simulation(body, mat, [pdnet.Velocity("bottom", (0, -1.0, 0)), pdnet.Velocity("top", (0, 1.0, 0))],
                            initial_velocity=v0, **kw)


def thick_rows(dt=1e-3 * US, layer_counts=(1, 2, 3)):
    """Thickness-resolved plate: 2 and 3 layers in 3D vs the 2D plane-stress layer of the same t.
    dt = 1e-3 us for all (the plate's dt = 1e-3 row: peak / K_IC +1.2 % vs 1e-4 us): the comparison
    is between models at the same dt. Errors of the 3D rows are against the 2D row of the same t."""
    rows = []
    for layers in layer_counts:
        t = layers * 5 * UM
        for model in ("2d", "3d"):
            key = f"plate_t{layers}_{model}"
            T.SCENES[key] = (lambda model=model, layers=layers, **kw: thick_plate_sim(layers, model, **kw),
                             0.8 * US, 1, 200 * UM, 200 * UM * t)
        ref = T.run_case(f"plate_t{layers}_2d", dt=dt)
        rows.append(T.row(f"t = {layers * 5} um: 2D plane stress (1 layer)", ref, ref))
        r = T.run_case(f"plate_t{layers}_3d", dt=dt)
        rows.append(T.row(f"t = {layers * 5} um: 3D, {layers} layer(s)", r, ref))
    for r in rows:
        r["scene_group"] = "thick"
    return rows


def network_qs_rows(tol=1e-3, step_time=0.02 * US, cap_s=300.0, max_iter=20000):
    """The network's quasi-static row with a looser tolerance / fewer load steps, one load step per
    call of quasi_static (the state carries over in the Simulation) so that progress is printed and the
    run stops at ``cap_s``. Differences from one call over all steps: the residual's grip floor starts
    from 0 at each step, and the stop-after-separation rule is applied here (grip force < 1 % of peak)."""
    from pdnet.quasistatic import quasi_static
    make, Tend, axis, L, area = T.SCENES["network"]
    qs = make(dt=1e-4 * US)
    steps = int(round(Tend / step_time))
    t0 = time.perf_counter()
    F, its, conv, resid = [], [], True, []
    for k in range(steps):
        q = quasi_static(qs, steps=1, step_time=step_time, tol=tol, max_iter=max_iter, stop_after_failure=False)
        F.append(float(q.reaction[0, 1, axis]))
        its.append(int(q.iterations.sum()))
        resid.append(float(q.residual[-1]) if hasattr(q, "residual") else float("nan"))
        conv &= bool(q.converged)
        el = time.perf_counter() - t0
        print(f"network QS tol {tol:g}: load step {k + 1}/{steps}  F {F[-1] * 1e6:8.3f} uN  {its[-1]:6d} it  "
              f"converged {q.converged}  broken {qs.broken_bonds()}  {el:6.1f} s", flush=True)
        if max(F) > 0 and F[-1] < 0.01 * max(F) and qs.broken_bonds() > 0:
            break
        if el > cap_s:
            print(f"network QS: stopped at the {cap_s:g} s cap after {k + 1} load steps", flush=True)
            break
    wall = time.perf_counter() - t0
    Fq = np.array(F)
    kq = int(np.argmax(Fq))
    travel = step_time / US * UM * np.arange(1, Fq.size + 1)           # grips at +-1 um/us
    sep = 2 * travel
    sel = (Fq[:kq + 1] > 0.2 * Fq[kq]) & (Fq[:kq + 1] < 0.6 * Fq[kq])
    slope = float(np.polyfit(sep[:kq + 1][sel], Fq[:kq + 1][sel], 1)[0]) if sel.sum() >= 3 else float("nan")
    rq = {"scene": "network", "steps": int(sum(its)), "wall_s": wall, "mem_mb": T.memory(qs) / 1e6,
          "peak_N": float(Fq[kq]), "E_Pa": slope * (L - 2 * 25 * UM) / area, "damage": float(qs.damage().mean()),
          "load_steps": int(Fq.size), "load_steps_planned": steps, "converged": bool(conv), "tol": tol,
          "series_t": travel.tolist(), "series_F": Fq.tolist(), "iterations": its}
    ref = next((r for r in _load() if r["scene"] == "network" and r.get("label", "").startswith("reference")), None)
    rq["step_time_s"] = step_time
    if ref is None:   # the network reference of the doc table (dt = 1e-4 us, tradeoffs_network.log)
        ref = {"peak_N": 51.00e-6, "E_Pa": 0.0345e9, "damage": 0.322}
    return [T.row(f"quasi-static ADR tol {tol:g}, load step {step_time / US:g} us ({Fq.size}/{steps} load steps)",
                  rq, ref)]


def _load():
    path = T.OUT / "tradeoffs_network.json"
    return json.loads(path.read_text()) if path.exists() else []


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--only", default="network,plate,fields",
                    help="comma list of network, plate, fields, plate_fields, thick, network_qs")
    ap.add_argument("--layers", default="1,2,3", help="thick: layer counts")
    ap.add_argument("--tol", type=float, default=1e-3, help="network_qs: ADR tolerance")
    ap.add_argument("--step-time", type=float, default=0.02, help="network_qs: load step [us]")
    ap.add_argument("--cap", type=float, default=300.0, help="network_qs: stop after this many s")
    args = ap.parse_args()
    T.OUT.mkdir(parents=True, exist_ok=True)
    T.fibre_sim(dt=1e-4 * US, precision="float32", compact=True, contact="auto").run(steps=3, every=1)
    for model in ("2d", "3d"):     # warm the plate paths too (its first timed run was once 10x slow; cause not found)
        T.plate_sim(dt=1e-4 * US, model=model).run(steps=3, every=1)
    path = T.OUT / "tradeoffs_network.json"
    rows = json.loads(path.read_text()) if path.exists() else []
    for part in args.only.split(","):
        new = {"network": network_rows, "plate": plate_rows, "fields": fields_rows,
               "plate_fields": lambda: fields_rows(("plate",)),
               "thick": lambda: thick_rows(layer_counts=tuple(int(v) for v in args.layers.split(","))),
               "plate_times": plate_time_rows,
               "network_qs": lambda: network_qs_rows(args.tol, args.step_time * US, args.cap)}[part]()
        kind = "fields" if part == "fields" else None
        # replace the rows of this part from an earlier run
        labels = {(n["scene"], n.get("label")) for n in new}
        rows = [r for r in rows if not _part_of(r, part) and (r["scene"], r.get("label")) not in labels] + new
        path.write_text(json.dumps(rows))
    print(f"wrote {path}")


def _part_of(r, part):
    lab = r.get("label", "")
    if part == "fields":
        return lab.startswith("fields:")
    if part == "plate_fields":
        return lab.startswith("fields:") and r["scene"] == "plate"
    if part == "thick":       # rows of the same label are replaced in main(): other layer counts kept
        return False
    if part == "plate_times":
        return r.get("scene_group") == part
    if part == "network_qs":     # several tol / load-step rows are kept: same label replaced in main()
        return False
    if r.get("scene_group") in ("thick", "plate_times") or lab.startswith("quasi-static ADR tol"):
        return False
    return r["scene"] == part and not r.get("label", "").startswith("fields:")


if __name__ == "__main__":
    main()
