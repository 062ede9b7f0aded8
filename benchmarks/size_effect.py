"""Notch sensitivity and size effect of fibre mats, quasi-statically (makes docs/fracture.md's tables).

Mats of the paper's untreated PLA fibre (Table 1: E_f = 2.6 GPa, G0 = 0.365 J/m^2; sigma_f = 53.96 MPa,
the shipped MD fibre's peak stress), d_f = 2.5 um, phi = 0.2, 5 um thick, square (2W = 2L = D), grips
of 0.1 D with end tabs of 0.1 D beyond them (bonds there never break: the failure starts in the
gauge, not at the clamps), for two arrangements: random2d (isotropic in-plane fibres in layers, as electrospun mats
lie) and aligned with a 10 deg normal spread about the load (aligned electrospun mats); each pulled
to failure by the implicit event-driven solver (pdnet.protocols.fracture_mat). For each size D and
seed: the intact mat (sigma_0, E) and a centre crack 2a = 0.4 D (a/W = 0.4, the paper's); at the
notch-sensitivity size also a/W = 0.1 ... 0.5.

    .venv/bin/python benchmarks/size_effect.py --aligned-sizes 3   # the study of docs/fracture.md
    .venv/bin/python benchmarks/size_effect.py --quick             # 50-200 um, 2 seeds

Each row is kept in benchmarks/data/size_effect_rows.jsonl as it is made; a rerun reuses the rows
of the same inputs (--fresh runs them all again).

Writes benchmarks/data/size_effect.json and docs/figures/notch_sensitivity.png,
docs/figures/size_effect.png; prints the tables of docs/fracture.md.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from pdnet.analysis import fit_size_effect, k_q_verdict, notch_sensitivity  # noqa: E402
from pdnet.protocols import fracture_mat  # noqa: E402
from pdnet.scenes import centre_crack  # noqa: E402
from pdnet.scenes.mats import FibreProperties, fibre_mat  # noqa: E402

FIBRE = FibreProperties(E=2.6e9, strength=53.96e6, G0=0.365, density=1250.0,
                        source="Table 1 (E, G0); sigma_f: the shipped MD fibre's peak stress")
DIAMETER, PHI, THICKNESS = 2.5e-6, 0.2, 5e-6
ARRANGEMENTS = {"random2d": {"arrangement": "random2d"}, "aligned10": {"arrangement": "aligned", "spread_deg": 10.0}}
HERE = os.path.dirname(os.path.abspath(__file__))
#: end tabs: bonds within TAB x D of a grip never break, so that failures start in the gauge
TAB = 0.1


def one(D, seed, a_over_W, arrangement, stop_fraction):
    size = (D, D, THICKNESS)
    crack = centre_crack(size, a_over_W * D, 90.0) if a_over_W > 0 else None
    t0 = time.perf_counter()
    kw = dict(diameter=DIAMETER, phi=PHI, rng=seed, grip_width=0.1 * D, **ARRANGEMENTS[arrangement])
    cut_nothing = False
    try:
        m = fibre_mat(size, FIBRE, cracks=[crack] if crack else [], **kw)
    except ValueError as e:
        if "cuts no bond" not in str(e):
            raise
        # a short crack that falls in a pore between fibres: the notched mat is the intact one
        m, cut_nothing = fibre_mat(size, FIBRE, **kw), True
    build = time.perf_counter() - t0
    r = fracture_mat(m, crack=crack, stop_fraction=stop_fraction, protect=TAB * D)
    out = r.summary()
    out.update({"D": D, "seed": seed, "a_over_W": a_over_W, "arrangement": arrangement, "points": m.body.n,
                "pairs": r.run.network.n_pairs, "build_time": build, "fibres": m.info.n_fibres,
                "crack_cut_nothing": cut_nothing})
    return out


def study(arrangement, sizes, seeds, ratios, notch_size, log, cache):
    """Every (size, seed, a/W) of one arrangement; rows already in ``cache`` (a JSON-lines file of
    this script's earlier rows, same inputs) are read instead of run again."""
    done = {}
    if os.path.exists(cache):
        with open(cache) as fh:
            for line in fh:
                r = json.loads(line)
                done[(r["arrangement"], r["D"], r["seed"], r["a_over_W"])] = r
    rows = []
    for D in sizes:
        for seed in seeds:
            for r in ([0.0, 0.4] if D != notch_size else [0.0] + list(ratios)):
                key = (arrangement, D, seed, r)
                if key in done:
                    rows.append(done[key])
                    continue
                row = one(D, seed, r, arrangement, stop_fraction=0.5)
                with open(cache, "a") as fh:
                    fh.write(json.dumps(row, default=float) + "\n")
                rows.append(row)
                log(f"  {arrangement} D {D * 1e6:.0f} um seed {seed} a/W {r:.1f}: sigma {row['peak_stress'] / 1e6:.3f} MPa, "
                    f"{row['points']} points, {row['events']} events, {row['wall_time']:.1f} s")
    return rows


def analyse(rows, sizes, ratios, notch_size):
    rows = [r for r in rows]
    def sel(**kw):
        return [r for r in rows if all(abs(r[k] - v) < 1e-12 if isinstance(v, float) else r[k] == v
                                       for k, v in kw.items())]
    out = {"sizes": {}, "notch": {}}
    for D in sizes:
        s0 = np.array([r["peak_stress"] for r in sel(D=D, a_over_W=0.0)])
        E = np.array([r["E"] for r in sel(D=D, a_over_W=0.0)])
        sN = np.array([r["peak_stress"] for r in sel(D=D, a_over_W=0.4)])
        kq = np.array([r["K_Q"] for r in sel(D=D, a_over_W=0.4)])
        lig = np.array([r["ligament_fibres"] for r in sel(D=D, a_over_W=0.4)])
        init = [r["initiation"] for r in sel(D=D, a_over_W=0.4)]
        out["sizes"][f"{D:.6g}"] = {"D": D, "sigma_0": s0.mean(), "sigma_0_sd": s0.std(ddof=1) if s0.size > 1 else None,
                                    "E": E.mean(), "E_sd": E.std(ddof=1) if E.size > 1 else None,
                                    "sigma_N": sN.mean(), "sigma_N_sd": sN.std(ddof=1) if sN.size > 1 else None,
                                    "K_Q": kq.mean(), "K_Q_sd": kq.std(ddof=1) if kq.size > 1 else None,
                                    "ratio_to_net_section": (sN / s0.mean()).mean() / 0.6,
                                    "ligament_fibres": lig.mean(), "n": int(s0.size),
                                    "at_notch": init.count("notch"), "initiations": init}
    s0_n = np.mean([r["peak_stress"] for r in sel(D=notch_size, a_over_W=0.0)])
    for r_ in ratios:
        v = [r["peak_stress"] for r in sel(D=notch_size, a_over_W=r_)]
        out["notch"][f"{r_:.1f}"] = {"a_over_W": r_, "sigma_N": float(np.mean(v)),
                                     "sigma_N_sd": float(np.std(v, ddof=1)) if len(v) > 1 else None,
                                     "K_Q": float(np.mean([r["K_Q"] for r in sel(D=notch_size, a_over_W=r_)])),
                                     "ratio": float(np.mean(v) / s0_n)}
    out["notch_sigma_0"] = s0_n
    # the verdict over every notched test at a/W 0.4 (sizes) and the notch size's a/W
    tests = [r for r in rows if r["a_over_W"] > 0]
    v = k_q_verdict([r["peak_stress"] for r in tests], [r["a_over_W"] * r["D"] / 2 for r in tests],
                    [r["D"] / 2 for r in tests], s0_n)
    out["verdict"] = {"valid": v.valid, "why": v.why, "crack_ratio": v.crack_ratio, "size_ratio": v.size_ratio,
                      "size_needed": v.size_needed, "K_IC": v.K_IC}
    D = np.array([r["D"] for r in rows if abs(r["a_over_W"] - 0.4) < 1e-9])
    sN = np.array([r["peak_stress"] for r in rows if abs(r["a_over_W"] - 0.4) < 1e-9])
    E_large = out["sizes"][f"{sizes[-1]:.6g}"]["E"]
    fit = fit_size_effect(D, sN, 0.4, E=E_large)
    out["fit"] = {"B_ft": fit.B_ft, "D0": fit.D0, "K_IC": fit.K_IC, "G_f": fit.G_f, "c_f": fit.c_f, "r2": fit.r2,
                  "residual": fit.residual, "slope_ok": fit.slope_ok, "n": fit.n}
    ns = notch_sensitivity([float(k) for k in out["notch"]], [v["sigma_N"] for v in out["notch"].values()], s0_n)
    out["notch_index"] = ns["index"]
    return out


def figures(results, outdir):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from pdnet.analysis.fracture import tada_factor
    fig, ax = plt.subplots(figsize=(5.5, 4.2))
    for name, res in results.items():
        a = results[name]["analysis"]
        r = np.array([v["a_over_W"] for v in a["notch"].values()])
        q = np.array([v["ratio"] for v in a["notch"].values()])
        sd = np.array([(v["sigma_N_sd"] or 0.0) / a["notch_sigma_0"] for v in a["notch"].values()])
        ax.errorbar(r, q, yerr=sd, marker="o", capsize=3, label=f"{name} (D = {results[name]['notch_size'] * 1e6:.0f} um)")
    rr = np.linspace(0.05, 0.55, 50)
    ax.plot(rr, 1 - rr, "k--", label="net section, 1 - a/W")
    name0 = next(iter(results))
    a0 = results[name0]["analysis"]
    # the LEFM line through the a/W = 0.1 point of the first arrangement (K fixed there)
    K01 = a0["notch"]["0.1"]["K_Q"]
    W = results[name0]["notch_size"] / 2
    ax.plot(rr, np.minimum(1, K01 / (a0["notch_sigma_0"] * np.sqrt(np.pi * rr * W) * np.array([tada_factor(x) for x in rr]))),
            "k:", label=f"LEFM, K through {name0}'s a/W = 0.1")
    ax.set_xlabel("a/W (centre crack 2a in a mat of width 2W)")
    ax.set_ylabel("notched strength / unnotched strength")
    ax.set_title("Notch sensitivity of fibre mats (quasi-static)")
    ax.set_ylim(0, 1.1)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(os.path.join(outdir, "notch_sensitivity.png"), dpi=130)
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(5.5, 4.2))
    for name in results:
        a = results[name]["analysis"]
        D = np.array([v["D"] for v in a["sizes"].values()])
        sN = np.array([v["sigma_N"] for v in a["sizes"].values()])
        sd = np.array([v["sigma_N_sd"] or 0.0 for v in a["sizes"].values()])
        l = ax.errorbar(D * 1e6, sN / 1e6, yerr=sd / 1e6, marker="o", capsize=3, ls="none", label=f"{name}, a/W = 0.4")
        f = a["fit"]
        if f["slope_ok"]:
            Dl = np.geomspace(D.min() / 2, D.max() * 4, 60)
            ax.plot(Dl * 1e6, f["B_ft"] / np.sqrt(1 + Dl / f["D0"]) / 1e6, color=l[0].get_color(),
                    label=f"Bazant fit: D0 = {f['D0'] * 1e6:.0f} um, K_IC = {f['K_IC'] / 1e6:.3f} MPa m^0.5")
        s0 = np.array([v["sigma_0"] for v in a["sizes"].values()])
        ax.plot(D * 1e6, 0.6 * s0 / 1e6, ls="--", color=l[0].get_color(), alpha=0.6, label=f"{name}: 0.6 sigma_0 (net section)")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("mat width D = 2W [um]")
    ax.set_ylabel("notched strength sigma_N [MPa]")
    ax.set_title("Size effect of notched fibre mats (a/W = 0.4)")
    ax.legend(fontsize=6)
    fig.tight_layout()
    fig.savefig(os.path.join(outdir, "size_effect.png"), dpi=130)
    plt.close(fig)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--quick", action="store_true")
    p.add_argument("--figures", default=os.path.join(os.path.dirname(HERE), "docs", "figures"))
    p.add_argument("--out", default=os.path.join(HERE, "data", "size_effect.json"))
    p.add_argument("--aligned-sizes", type=int, default=4, help="how many of the sizes the aligned mats take")
    p.add_argument("--fresh", action="store_true", help="run every row again (default: reuse the rows file)")
    a = p.parse_args(argv)
    sizes = [50e-6, 100e-6, 200e-6] if a.quick else [50e-6, 100e-6, 200e-6, 400e-6]
    seeds = [1, 2] if a.quick else [1, 2, 3]
    ratios = [0.1, 0.2, 0.3, 0.4, 0.5]
    notch_size = 100e-6
    t0 = time.perf_counter()
    load0 = os.getloadavg()[0]
    results = {}
    cache = os.path.splitext(a.out)[0] + "_rows.jsonl"
    if a.fresh and os.path.exists(cache):
        os.remove(cache)
    for name in ARRANGEMENTS:
        rows = study(name, sizes if name == "random2d" else sizes[:a.aligned_sizes], seeds, ratios, notch_size,
                     print, cache)
        used = sorted({r["D"] for r in rows})
        results[name] = {"rows": rows, "analysis": analyse(rows, used, ratios, notch_size), "notch_size": notch_size}
    wall = time.perf_counter() - t0
    meta = {"wall_time": wall, "load_before": load0, "load_after": os.getloadavg()[0], "sizes": sizes, "seeds": seeds,
            "fibre": {"E": FIBRE.E, "strength": FIBRE.strength, "G0": FIBRE.G0}, "diameter": DIAMETER, "phi": PHI}
    os.makedirs(os.path.dirname(a.out), exist_ok=True)
    with open(a.out, "w") as fh:
        json.dump({"meta": meta, "results": results}, fh, indent=1, default=float)
    os.makedirs(a.figures, exist_ok=True)
    figures(results, a.figures)
    for name, res in results.items():
        an = res["analysis"]
        print(f"\n{name}: notch sensitivity at D = {notch_size * 1e6:.0f} um (sigma_0 = {an['notch_sigma_0'] / 1e6:.3f} MPa)")
        print("| a/W | sigma_N [MPa] | sigma_N / sigma_0 | net section 1 - a/W | K_Q [MPa m^0.5] |")
        print("|---|---|---|---|---|")
        for v in an["notch"].values():
            print(f"| {v['a_over_W']:.1f} | {v['sigma_N'] / 1e6:.3f} +- {(v['sigma_N_sd'] or 0) / 1e6:.3f} | {v['ratio']:.3f} | "
                  f"{1 - v['a_over_W']:.1f} | {v['K_Q'] / 1e6:.4f} |")
        print(f"\n{name}: size effect, a/W = 0.4")
        print("| D [um] | sigma_0 [MPa] | E [MPa] | sigma_N [MPa] | (sigma_N/sigma_0)/0.6 | K_Q [MPa m^0.5] | fibres across the ligament | failures from the notch |")
        print("|---|---|---|---|---|---|---|---|")
        for v in an["sizes"].values():
            sd = lambda k: f" +- {v[k + '_sd'] / 1e6:.3f}" if v[k + "_sd"] is not None else ""
            print(f"| {v['D'] * 1e6:.0f} | {v['sigma_0'] / 1e6:.3f}{sd('sigma_0')} | {v['E'] / 1e6:.1f}{sd('E')} | "
                  f"{v['sigma_N'] / 1e6:.3f}{sd('sigma_N')} | {v['ratio_to_net_section']:.3f} | "
                  f"{v['K_Q'] / 1e6:.4f}{sd('K_Q')} | {v['ligament_fibres']:.1f} | {v['at_notch']} of {len(v['initiations'])} |")
        f = an["fit"]
        print(f"\n{name}: Bazant fit: slope_ok {f['slope_ok']}, B f_t {f['B_ft'] / 1e6:.3f} MPa, D0 {f['D0'] * 1e6:.1f} um, "
              f"K_IC(inf) {f['K_IC'] / 1e6:.4f} MPa m^0.5, G_f {f['G_f']}, c_f {f['c_f'] * 1e6:.1f} um, r2 {f['r2']:.3f}, "
              f"residual {f['residual']:.3f}")
        print(f"{name}: verdict: {an['verdict']['why']}")
    print(f"\nwall time {wall:.0f} s, load average {load0:.1f} before, {os.getloadavg()[0]:.1f} after")


if __name__ == "__main__":
    main()
