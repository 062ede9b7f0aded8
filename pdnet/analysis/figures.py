"""Figures written to files: stress-strain curves, damage maps, the crack extension angle.

Each function draws on its own :class:`matplotlib.figure.Figure` (no pyplot, no global backend
switch, so a notebook's backend is left alone) and writes a PNG.

Angles follow :func:`pdnet.analysis.extension_angle`: theta_0 is measured from the pre-crack's
outward direction at each tip to the new crack path, counter-clockwise positive in the x-y plane.
"""
from __future__ import annotations

import numpy as np

__all__ = ["stress_strain_figure", "damage_stages_figure", "crack_angle_figure", "draw_damage_map"]


def _figure(**kw):
    from matplotlib.figure import Figure
    return Figure(**kw)


def stress_strain_figure(curves: dict, path: str, title: str = "stress-strain", note: str | None = None) -> str:
    """One plot of several curves (paper Fig. 13), and their rising part on its own scales.

    ``curves``: label -> (strain [-], stress [Pa]). ``note``: a sentence written on the figure
    (e.g. why the stress rings after the peak), under the plots."""
    import textwrap
    fig = _figure(figsize=(10, 4), layout="constrained")
    ax = fig.subplots(1, 2)
    for label, (e, s) in curves.items():
        for a in ax:
            a.plot(np.asarray(e) * 100, np.asarray(s) / 1e6, label=label)
    emax = max(float(np.asarray(e)[int(np.argmax(s))]) for e, s in curves.values())
    xmax = 0.6 * emax
    ax[1].set_xlim(0, 100 * xmax)
    # the rising part on its own stress scale: the range of the curves inside its strain window
    inside = [np.asarray(s)[np.asarray(e) <= xmax] / 1e6 for e, s in curves.values()]
    lo = min(min(float(v.min()), 0.0) for v in inside if v.size)
    hi = max(float(v.max()) for v in inside if v.size)
    ax[1].set_ylim(lo - 0.05 * (hi - lo), hi + 0.05 * (hi - lo))
    ax[1].set_title("rising part (to 60 % of the largest strain at a peak; own stress scale)", fontsize=9)
    for a in ax:
        a.set_xlabel("strain [%]")
        a.set_ylabel("stress [MPa]")
        a.grid(alpha=0.3)
        a.axhline(0.0, color="0.3", lw=0.6)
        a.legend(fontsize=8, loc="upper left" if a is ax[1] else "upper right")
    ax[0].set_title(title, fontsize=9)
    if note:                                    # under both plots, where it hides no curve
        fig.supxlabel("\n".join(textwrap.wrap(note, 150)), fontsize=8, color="0.15")
    fig.savefig(path, dpi=120)
    return path


def _draw_grips(ax, grips, xlo):
    for lo, hi in grips or []:
        ax.axhspan(lo * 1e6, hi * 1e6, color="0.5", alpha=0.25, lw=0)
        ax.text(xlo, 0.5 * (lo + hi) * 1e6, "grip", fontsize=6, va="center", ha="left", color="0.2")


def draw_damage_map(ax, positions, damage, *, crack=None, grips=None, title: str = "", vmax: float = 1.0):
    """Damage (colour from 0 to ``vmax``, default 1) of every point in x-y [um] on ``ax``; the pre-crack
    (black line) and the grips (grey bands ``[(y_lo, y_hi), ...]`` in m) drawn. Returns the scatter
    (for a colour bar)."""
    x = np.asarray(positions) * 1e6
    dmg = np.asarray(damage)
    order = np.argsort(dmg)
    size = min(3.0, max(0.3, 6000.0 / max(len(dmg), 1)))
    sc = ax.scatter(x[order, 0], x[order, 1], c=dmg[order], s=size, cmap="viridis", vmin=0, vmax=vmax,
                    rasterized=True)
    xlo, xhi = float(x[:, 0].min()), float(x[:, 0].max())
    _draw_grips(ax, grips, xlo)
    if crack is not None:
        p0, p1 = np.asarray(crack.p0) * 1e6, np.asarray(crack.p1) * 1e6
        ax.plot([p0[0], p1[0]], [p0[1], p1[1]], color="k", lw=2, label="pre-crack")
    ax.set_xlim(xlo - 5, xhi + 5)
    ax.set_aspect("equal")
    ax.set_xlabel("x [um]")
    ax.set_ylabel("y (load) [um]")
    ax.set_title(title, fontsize=9)
    return sc


def damage_stages_figure(positions, snapshots, labels, path: str, curve=None, marks=None,
                         title: str = "", crack=None, grips=None, vmax: float | None = None) -> str:
    """Damage maps at the given snapshots (paper Figs. 14-15), and the stress-strain curve with the
    snapshots marked (Fig. 16). ``crack``: the pre-crack to draw; ``grips``: [(y_lo, y_hi), ...] [m].

    The colour scale runs from 0 to ``vmax``, by default the largest damage in these maps (the
    colour bar says so); ``marks``: the (strain, stress) of each snapshot on the curve."""
    n = len(snapshots)
    ncol = n + (curve is not None)
    fig = _figure(figsize=(3.4 * ncol, 3.9), layout="constrained")
    ax = np.atleast_1d(fig.subplots(1, ncol))
    top = float(max(np.max(d) for d in snapshots)) if snapshots else 1.0
    scale = vmax if vmax is not None else (top if top > 0 else 1.0)
    sc = None
    for k, (dmg, lab) in enumerate(zip(snapshots, labels)):
        sc = draw_damage_map(ax[k], positions, dmg, crack=crack, grips=grips, title=lab, vmax=scale)
        if k:
            ax[k].set_ylabel("")
    said = f"0-{scale:.2f}: the maps' largest" if vmax is None else f"0-{scale:.2f}"
    cb = fig.colorbar(sc, ax=list(ax[:n]), fraction=0.03)
    cb.set_label(f"damage (broken fraction of bonds)\nscale {said}", fontsize=8)
    if curve is not None:
        e, s = curve
        a = ax[n]
        a.plot(np.asarray(e) * 100, np.asarray(s) / 1e6, "k-", lw=1, label="stress-strain")
        for k, ((em, sm), lab) in enumerate(zip(marks or [], "abcdefgh")):
            a.plot(em * 100, sm / 1e6, "ro", label="the maps' snapshots" if k == 0 else None)
            a.annotate(lab, (em * 100, sm / 1e6), textcoords="offset points", xytext=(4, 4))
        a.set_xlabel("strain [%]")
        a.set_ylabel("stress [MPa]")
        a.legend(fontsize=7, loc="lower left")
        a.set_box_aspect(1)
    fig.suptitle(title, fontsize=10)
    fig.savefig(path, dpi=120)
    return path


def crack_angle_figure(positions, damage, crack, theta0_deg, mts_deg, path: str, threshold: float = 0.4,
                       title: str = "", grips=None) -> str:
    """The crack-angle sketch (paper Fig. 17): damaged points, the pre-crack, the measured and MTS directions.

    ``theta0_deg`` (measured, or None) and ``mts_deg`` are signed, in the convention of
    :func:`pdnet.analysis.extension_angle` (counter-clockwise from each tip's outward direction);
    each is drawn from both tips (a centre crack's branches are point-symmetric).
    """
    fig = _figure(figsize=(5.2, 5.2), layout="constrained")
    ax = fig.subplots()
    x = np.asarray(positions) * 1e6
    d = np.asarray(damage) > threshold
    ax.scatter(x[~d, 0], x[~d, 1], s=0.1, c="0.85", rasterized=True)
    ax.scatter(x[d, 0], x[d, 1], s=0.6, c="r", label=f"damage > {threshold}", rasterized=True)
    _draw_grips(ax, grips, float(x[:, 0].min()))
    p0, p1 = np.asarray(crack.p0) * 1e6, np.asarray(crack.p1) * 1e6
    ax.plot([p0[0], p1[0]], [p0[1], p1[1]], "k-", lw=2, label="pre-crack")
    u = (p1 - p0) / np.linalg.norm(p1 - p0)
    L = 0.6 * np.linalg.norm(p1 - p0)
    for ang, style, lab in ((theta0_deg, "b-", None if theta0_deg is None else f"measured {theta0_deg:+.0f} deg"),
                            (mts_deg, "g--", f"MTS (homogeneous plate) {mts_deg:+.1f} deg")):
        if ang is None:
            continue
        t = np.radians(ang)
        for tip, out in ((p1, u), (p0, -u)):
            r = np.array([out[0] * np.cos(t) - out[1] * np.sin(t), out[0] * np.sin(t) + out[1] * np.cos(t)])
            ax.plot([tip[0], tip[0] + L * r[0]], [tip[1], tip[1] + L * r[1]], style, lw=1.5,
                    label=lab if tip is p1 else None)
    if theta0_deg is None:
        ax.plot([], [], " ", label="measured: none (the crack did not grow from its tips)")
    ax.set_aspect("equal")
    ax.set_xlabel("x [um]")
    ax.set_ylabel("y (load) [um]")
    ax.legend(fontsize=7, loc="lower left", framealpha=0.9)
    ax.set_title(title + ("\n" if title else "") + "theta0 > 0: counter-clockwise from the pre-crack's direction",
                 fontsize=8)
    fig.savefig(path, dpi=120)
    return path
