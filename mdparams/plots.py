"""Figures like the paper's Figs. 4-6 from an :class:`mdparams.Analysis` (matplotlib Figure objects, no pyplot)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

__all__ = ["write_plots"]


#: the figures :func:`write_plots` writes
FIGURES = ("stress_strain.png", "radius_strain.png", "energy_strain.png")


def write_plots(analysis, directory: str | Path) -> list[Path]:
    """Write ``stress_strain.png`` (with the fit window), ``radius_strain.png`` (R_eff and the
    nu fit) and ``energy_strain.png`` (W_ext, U, D with the initiation / separation markers).

    Returns
    -------
    list of Path
        The files written.
    """
    from matplotlib.figure import Figure

    out = Path(directory)
    out.mkdir(parents=True, exist_ok=True)
    u = analysis.units
    f_st, u_st = u.report("stress")
    f_len, u_len = u.report("length")
    f_e, u_e = u.report("energy")
    eps = analysis.series.strain
    fit = analysis.elastic
    files = []

    fig = Figure(figsize=(6, 4))
    ax = fig.subplots()
    ax.plot(eps, analysis.stress * f_st, lw=0.5, color="0.6", label="stress (thermo rows)")
    lo, hi = fit.window
    x = np.linspace(lo, hi, 20)
    ax.plot(x, (fit.intercept + fit.E * x) * f_st, "r-", lw=2, label=f"fit: E = {fit.E * f_st:.4g} {u_st}")
    ax.axvspan(lo, hi, color="r", alpha=0.1, label="linear window")
    ax.set_xlabel("engineering strain [1]")
    ax.set_ylabel(f"axial stress [{u_st}]")
    ax.legend()
    files.append(out / "stress_strain.png")
    fig.tight_layout()
    fig.savefig(files[-1], dpi=120)

    fig = Figure(figsize=(6, 4))
    ax = fig.subplots()
    p = analysis.poisson
    ax.plot(analysis.frame_strain, analysis.geometry.r_eff * f_len, "o", ms=3, label="R_eff per dump frame")
    x = np.linspace(lo, hi, 20)
    ax.plot(x, p.R0 * (1 - p.nu * x) * f_len, "r-", label=f"R0 (1 - nu eps), nu = {p.nu:.3g}")
    ax.set_xlabel("engineering strain [1]")
    ax.set_ylabel(f"effective radius [{u_len}]")
    ax.legend()
    files.append(out / "radius_strain.png")
    fig.tight_layout()
    fig.savefig(files[-1], dpi=120)

    fig = Figure(figsize=(6, 4))
    ax = fig.subplots()
    ax.plot(eps, analysis.W * f_e, label="W_ext")
    ax.plot(eps, analysis.U * f_e, label="U = PE - PE0")
    ax.plot(eps, analysis.D * f_e, label="D = W_ext - U")
    params = analysis.parameters
    for q, name, style in ((params.strain_initiation, "initiation", "--"), (params.strain_separation, "separation", ":")):
        if q.value is not None:
            ax.axvline(q.value, color="k", ls=style, label=f"{name} ({q.value:.3g})")
    ax.set_xlabel("engineering strain [1]")
    ax.set_ylabel(f"energy [{u_e}]")
    ax.legend()
    files.append(out / "energy_strain.png")
    fig.tight_layout()
    fig.savefig(files[-1], dpi=120)
    return files
