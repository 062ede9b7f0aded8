"""The whole analysis of one tensile run: log + dump -> :class:`FibreParameters`.

Steps (each a function of its own module, each tested on its own):

1. read the log (:func:`mdparams.lammps.read_log`), take its unit style, pick the tensile run;
2. fibre axis from ``fix deform`` (:func:`mdparams.fibre.fibre_axis`);
3. stream the dump: R_ave, R_eff and the widest empty axial slab per frame
   (:func:`mdparams.fibre.frame_geometry`);
4. axial force ``F = -P_aa V / L_a``, strain from the box length, stress ``F / (pi R_eff^2)``
   with R_eff interpolated to the thermo rows (:func:`mdparams.fibre.tension_series`);
5. E in the linear window, nu in the same window, K (:mod:`mdparams.elastic`);
6. W_ext, U, D; initiation and separation by two criteria each; G0 (:mod:`mdparams.fracture`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import numpy as np

from .elastic import ElasticFit, PoissonFit, bulk_modulus, poisson_ratio, youngs_modulus
from .errors import MDParamsError
from .fibre import (FibreGeometry, TensionSeries, engineering_curve, fibre_axis, frame_geometry, interpolate_to_rows,
                    offset_yield, tension_series)
from .fracture import (
    FractureResult,
    dissipation,
    energy_release_rate,
    initiation_dissipation,
    initiation_peak,
    separation_force,
    separation_gap,
    work_to_separation,
)
from .lammps.dump import iter_dump
from .lammps.log import LammpsLog, read_log
from .results import FibreParameters, Quantity, StressStrainCurve
from .units import LJScales, UnitSystem, unit_system

__all__ = ["Analysis", "analyze", "analyze_run"]


@dataclass(frozen=True)
class Analysis:
    """Everything an analysis computed (arrays in the analysis unit system, see ``units``).

    Attributes
    ----------
    parameters : FibreParameters
    series : TensionSeries
        Thermo rows of the tensile run: strain, force, extensive PE.
    geometry : FibreGeometry
        Per-frame R_ave, R_eff, box length and gap (lengths in the analysis unit).
    frame_strain : numpy.ndarray
        Strain of each frame, from its box length.
    r_eff_rows, stress, W, U, D : numpy.ndarray
        Per thermo row (``stress`` is ``F / (pi R_eff^2)``).
    curve : CurveFit
        The smoothed nominal curve ``F / (pi R0^2)`` (analysis units).
    elastic : ElasticFit
    poisson : PoissonFit
    fracture : FractureResult or None
    criteria : dict
        Strains given by each initiation / separation criterion.
    units : UnitSystem
    """

    parameters: FibreParameters
    series: TensionSeries
    geometry: FibreGeometry
    frame_strain: np.ndarray
    r_eff_rows: np.ndarray
    stress: np.ndarray
    W: np.ndarray
    U: np.ndarray
    D: np.ndarray
    curve: "CurveFit"
    elastic: ElasticFit
    poisson: PoissonFit
    fracture: FractureResult | None
    criteria: dict
    units: UnitSystem


def _scales(lj_scales) -> LJScales | None:
    if lj_scales is None or isinstance(lj_scales, LJScales):
        return lj_scales
    if isinstance(lj_scales, dict):
        try:
            return LJScales(float(lj_scales["sigma"]), float(lj_scales["epsilon"]), float(lj_scales["mass"]))
        except KeyError as exc:
            raise MDParamsError(f"lj_scales needs sigma [m], epsilon [J] and mass [kg]; missing {exc}") from None
    try:
        sigma, epsilon, mass = lj_scales
    except (TypeError, ValueError):
        raise MDParamsError("lj_scales must be LJScales, a dict or (sigma [m], epsilon [J], mass [kg])") from None
    return LJScales(float(sigma), float(epsilon), float(mass))


def _to_float_or_none(x):
    return None if x is None or not math.isfinite(x) else float(x)


def analyze_run(
    log: str | Path | LammpsLog,
    dump: str | Path,
    axis: str | None = None,
    types: Sequence[int] | None = None,
    lj_scales=None,
    *,
    window: tuple[float, float] | None = None,
    initiation: str | float = "peak",
    separation: str | float = "auto",
    smooth: float = 0.02,
    force_fraction: float = 0.05,
    cutoff: float | None = None,
    on_truncated: str = "error",
    curve_step: float = 0.002,
    _labels: dict | None = None,
) -> Analysis:
    """Analyse a tensile run; see :func:`analyze` for the parameters. Returns the
    :class:`Analysis` with every intermediate series (for plots and checks).

    ``_labels`` maps ``window``, ``initiation``, ``separation`` to the names errors give them
    (the command line's flags); by default the keywords."""
    label = {"window": "window", "initiation": "initiation", "separation": "separation", **(_labels or {})}
    _check_options(window, smooth, force_fraction, cutoff, label)
    for kind, choice, names in (("initiation", initiation, ("peak", "dissipation")),
                                ("separation", separation, ("auto", "force", "gap"))):
        if not (isinstance(choice, (int, float)) and not isinstance(choice, bool)) and choice not in names:
            raise MDParamsError(f"{label[kind]} must be one of {', '.join(names)} or a strain, not {choice!r}")
    lg = log if isinstance(log, LammpsLog) else read_log(log)
    style = lg.unit_style()
    units = unit_system(style, _scales(lj_scales))
    ax = fibre_axis(lg, axis)
    series = tension_series(lg, ax, units)
    # options that name strains are checked against the run's strains before the dump is read
    span = (float(np.nanmin(series.strain)), float(np.nanmax(series.strain)))
    if window is not None:
        lo, hi = float(window[0]), float(window[1])
        if lo < span[0] - 1e-12 or hi > span[1] + 1e-12:
            raise MDParamsError(f"{label['window']} {lo:g} {hi:g} reaches outside the run's strains "
                                f"{span[0]:.4g}..{span[1]:.4g}", lg.path)
    for kind, choice in (("initiation", initiation), ("separation", separation)):
        if isinstance(choice, (int, float)) and not isinstance(choice, bool) and \
                not (math.isfinite(choice) and span[0] <= choice <= span[1]):
            raise MDParamsError(f"{label[kind]} {choice:g}: a strain outside the run's strains "
                                f"{span[0]:.4g}..{span[1]:.4g}", lg.path)

    seen: dict = {"natoms": set(), "units": set()}

    def frames():
        for fr in iter_dump(dump, on_truncated=on_truncated):
            seen["natoms"].add(fr.natoms)
            if fr.units:
                seen["units"].add(fr.units)
            yield fr

    geometry = frame_geometry(frames(), ax, types)
    dump = str(dump)
    notes: list[str] = []
    # dump lengths in the analysis unit
    geometry = FibreGeometry(
        geometry.steps, geometry.r_ave * units.length, geometry.r_eff * units.length,
        geometry.box_length * units.length, geometry.gap * units.length, geometry.natoms, geometry.coordinates,
    )
    _check_same_run(lg, series, geometry, seen, units, dump, notes)
    l0 = series.length[0]
    frame_strain = (geometry.box_length - l0) / l0
    r_rows = interpolate_to_rows(series.steps, geometry, geometry.r_eff)
    if not np.isfinite(r_rows).any():
        raise MDParamsError(
            f"the dump's steps {geometry.steps[0]}..{geometry.steps[-1]} do not overlap the tensile run's "
            f"steps {series.steps[0]}..{series.steps[-1]} in {lg.path}",
            dump,
        )
    stress = series.force / (np.pi * r_rows**2)
    eps = series.strain
    elastic = youngs_modulus(eps, stress, window, smooth=smooth, path=lg.path)
    if not elastic.E > 0:
        f_st, u_st = units.report("stress")
        raise MDParamsError(
            f"Young's modulus {elastic.E * f_st:.4g} {u_st} in the strain window {elastic.window[0]:.4g}.."
            f"{elastic.window[1]:.4g} is not positive: that window is not the linear elastic part of the run"
            + (f" (give another {label['window']})" if window is not None else ""), lg.path)
    poisson = poisson_ratio(frame_strain, geometry.r_eff, elastic.window, path=dump)
    if not poisson.nu < 0.5:
        raise MDParamsError(
            f"Poisson's ratio {poisson.nu:.4g} >= 0.5 in the window {elastic.window}: K is not defined", dump
        )
    if not poisson.nu > -1.0:
        raise MDParamsError(
            f"Poisson's ratio {poisson.nu:.4g} <= -1 in the window {elastic.window}: not a stable elastic solid "
            "(the radius grows faster than the fibre stretches)", dump)
    if not poisson.R0 > 0:
        raise MDParamsError(f"the fit of R_eff in the window {elastic.window} gives R0 = {poisson.R0:.4g} <= 0", dump)
    k, k_unc = bulk_modulus(elastic.E, poisson.nu, elastic.E_uncertainty, poisson.nu_uncertainty)

    W, U, D = dissipation(series.length, series.force, series.potential)
    in_window = (eps >= elastic.window[0]) & (eps <= elastic.window[1])
    d_noise = float(np.std(D[in_window]))
    crit = {
        "initiation": {
            "peak": initiation_peak(eps, series.force, smooth),
            "dissipation": initiation_dissipation(eps, D, elastic.window),
        },
        "separation": {
            "force": separation_force(eps, series.force, force_fraction, smooth),
            "gap": None,
        },
    }
    if cutoff is None:
        cutoff_si = lg.pair_cutoff()
        cutoff_si = None if cutoff_si is None else cutoff_si * units.length
    else:
        cutoff_si = float(cutoff) * units.length
    if cutoff_si is not None:
        crit["separation"]["gap"] = separation_gap(frame_strain, geometry.gap, cutoff_si)
    else:
        notes.append("no pair cutoff known (pair_style without one): gap criterion of separation skipped")

    if separation == "auto":
        # every criterion the inputs allow: the gap (an empty slab wider than the cutoff) when a
        # dump and a cutoff exist, else the force; both are reported
        if crit["separation"]["gap"] is not None:
            separation = "gap"
        else:
            separation = "force"
            if crit["separation"]["force"] is None and cutoff_si is None:
                notes.append("no separation found by the force criterion, and the gap criterion needs a pair cutoff")
        notes.append(f"separation criterion: {separation} (auto); strains by criterion: "
                     + ", ".join(f"{k} {'none' if v is None else format(v, '.4g')}"
                                 for k, v in crit["separation"].items()))

    def choose(kind: str, choice) -> float | None:
        if isinstance(choice, (int, float)) and not isinstance(choice, bool):
            return float(choice)
        if choice not in crit[kind]:
            raise MDParamsError(f"{label[kind]} must be one of {', '.join(crit[kind])}"
                                + (", auto" if kind == "separation" else "") + f" or a strain, not {choice!r}")
        return crit[kind][choice]

    eps_i = choose("initiation", initiation)
    eps_s = choose("separation", separation)
    if eps_i is None:
        notes.append(f"no crack initiation found by the {initiation!r} criterion (the force is still rising at the end)")
    frame_gap = float(np.max(np.diff(frame_strain))) if len(frame_strain) > 1 else 0.0
    for kind, tol in (("initiation", 2 * smooth), ("separation", max(2 * smooth, frame_gap))):
        vals = {k_: v for k_, v in crit[kind].items() if v is not None}
        if len(vals) == 2:
            (n1, v1), (n2, v2) = vals.items()
            if abs(v1 - v2) > tol:
                notes.append(f"{kind} criteria disagree: {n1} gives strain {v1:.4g}, {n2} gives {v2:.4g}")
    alternatives = [
        (a, b)
        for a in crit["initiation"].values()
        for b in crit["separation"].values()
        if a is not None and b is not None
    ]
    fracture = None
    try:
        fracture = energy_release_rate(
            eps, D, r_rows, eps_i, eps_s, smooth=smooth, alternatives=alternatives, noise=d_noise, path=lg.path
        )
    except MDParamsError as exc:
        notes.append(f"G0 not defined: {exc.reason}")

    peak = peak_stress(eps, series.force, stress, smooth)
    f_st, u_st = units.report("stress")
    f_len, u_len = units.report("length")
    f_g, u_g = units.report("energy_per_area")

    # the nominal curve F / A0 (a truss of constant section carries the force over a fixed area)
    area0 = math.pi * poisson.R0**2
    curve = engineering_curve(eps, series.force / area0, width=smooth, step=curve_step, window=elastic.window)
    k_peak = int(np.argmax(curve.stress))
    yields = [offset_yield(curve.strain, curve.stress, m, intercept=curve.intercept)
              for m in (curve.modulus, curve.modulus - curve.modulus_se, curve.modulus + curve.modulus_se)]
    if yields[0] is None:
        notes.append("the nominal curve never falls below its 0.2 % offset line: no yield point")
    y_unc = [max((abs(y[i] - yields[0][i]) for y in yields[1:] if y is not None), default=0.0)
             for i in (0, 1)] if yields[0] is not None else [None, None]
    rate = _strain_rate(series, units)
    work = work_to_separation(eps, W, U, area0, eps_i, eps_s, smooth=smooth,
                              alternatives=list(crit["separation"].values()))
    curve_record = StressStrainCurve(
        tuple(float(x) for x in curve.strain), tuple(float(x) * f_st for x in curve.stress),
        tuple(float(x) * f_st for x in curve.band), u_st, area0 * f_len**2, f"{u_len}^2",
        Quantity(curve.modulus * f_st, u_st, curve.modulus_se * f_st), float(curve.intercept * f_st),
        float(curve.stress[k_peak] * f_st), float(curve.strain[k_peak]),
        Quantity(None if rate is None else rate, "1/tau" if units.reduced else "1/s"),
        float(smooth))
    params = FibreParameters(
        E=Quantity(elastic.E * f_st, u_st, elastic.E_uncertainty * f_st),
        nu=Quantity(poisson.nu, "1", poisson.nu_uncertainty),
        K=Quantity(k * f_st, u_st, k_unc * f_st),
        G0=Quantity(
            None if fracture is None else fracture.G0 * f_g, u_g, None if fracture is None else fracture.G0_uncertainty * f_g
        ),
        R0=Quantity(poisson.R0 * f_len, u_len, poisson.R0_uncertainty * f_len),
        strain_initiation=Quantity(eps_i, "1", None if eps_i is None else _spread(crit["initiation"], eps_i)),
        strain_separation=Quantity(eps_s, "1", None if eps_s is None else max(
            _spread(crit["separation"], eps_s), _frame_spacing(frame_strain, eps_s))),
        peak_stress=Quantity(None if peak is None else peak[0] * f_st, u_st,
                             None if peak is None else peak[1] * f_st),
        strain_at_peak=Quantity(None if peak is None else peak[2], "1", None if peak is None else 0.5 * smooth),
        units=style,
        yield_stress=Quantity(None if yields[0] is None else yields[0][0] * f_st, u_st,
                              None if y_unc[0] is None else y_unc[0] * f_st),
        yield_strain=Quantity(None if yields[0] is None else yields[0][1], "1", y_unc[1]),
        work_to_separation=Quantity(None if work is None else work[0] * f_g, u_g,
                                    None if work is None else work[1] * f_g),
        curve=curve_record,
        details={
            "log": lg.path,
            "dump": dump,
            "axis": ax,
            "types": None if types is None else [int(t) for t in types],
            "run": series.run.command,
            "run_first_line": series.run.first_line,
            "thermo_norm": series.run.norm,
            "natoms": series.run.natoms,
            "frames": int(len(geometry.steps)),
            "coordinates": geometry.coordinates,
            "lj_scales": None if not (style == "lj" and not units.reduced) else
                {"sigma_m": units.length, "epsilon_J": units.energy, "mass_kg": units.mass},
            "force": "F = -P_aa * V / L_a (box virial; V the whole box volume)",
            "elastic_window": list(elastic.window),
            "elastic_criterion": elastic.criterion,
            "E_standard_error": elastic.se * f_st,
            "E_window_sensitivity": elastic.sensitivity * f_st,
            "smooth_strain_width": smooth,
            "initiation_criterion": initiation,
            "separation_criterion": separation,
            "initiation_by_criterion": crit["initiation"],
            "separation_by_criterion": crit["separation"],
            "pair_cutoff": None if cutoff_si is None else cutoff_si * f_len,
            "pair_cutoff_unit": u_len,
            "A_cr": None if fracture is None else fracture.area * f_len**2,
            "A_cr_unit": f"{u_len}^2",
            "curve_stress": "nominal: F / (pi R0^2), R0 the intercept of the nu fit; local-linear smoothing "
                            f"over {smooth:g} strain; band: one standard error of the thermal noise",
            "yield_criterion": "0.2 % offset: the nominal curve crosses its elastic-window line shifted by 0.002 strain",
            "work_to_separation_parts": None if not work or not work[2] else
                {k: v * f_g for k, v in work[2].items()} | {"unit": u_g},
            "G0_convention": "one area: [D(separation) - D(initiation)] / A_cr, A_cr = pi R_eff^2 just before initiation",
            "notes": notes,
        },
    )
    return Analysis(params, series, geometry, frame_strain, r_rows, stress, W, U, D, curve, elastic, poisson, fracture,
                    crit, units)


def _strain_rate(series: TensionSeries, units: UnitSystem) -> float | None:
    """The run's engineering strain rate [1/s, or 1/tau in reduced LJ units]: the slope of the strain
    against the log's ``Time`` column; None when the log has none."""
    t = series.run.columns.get("Time")
    if t is None or len(t) < 2:
        return None
    t = np.asarray(t, dtype=float) * units.time
    ok = np.isfinite(t) & np.isfinite(series.strain)
    if ok.sum() < 2 or np.ptp(t[ok]) == 0:
        return None
    return float(np.polyfit(t[ok], series.strain[ok], 1)[0])


def _check_options(window, smooth, force_fraction, cutoff, label) -> None:
    """Refuse options that cannot be a strain window, a smoothing width, a force fraction or a cutoff."""
    if window is not None:
        try:
            lo, hi = (float(w) for w in window)
        except (TypeError, ValueError):
            raise MDParamsError(f"{label['window']} must be two strains (eps_lo, eps_hi), got {window!r}") from None
        if not (math.isfinite(lo) and math.isfinite(hi) and hi > lo):
            raise MDParamsError(f"{label['window']} must be two finite strains with eps_hi > eps_lo, got {lo:g} {hi:g}")
    for name, v, ok in (("smooth", smooth, lambda x: 0 < x < 1), ("force_fraction", force_fraction, lambda x: 0 < x < 1),
                        ("cutoff", cutoff, lambda x: x is None or x > 0)):
        if v is None and name == "cutoff":
            continue
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or not ok(v):
            raise MDParamsError(f"{name} must be " + ("> 0 (a length)" if name == "cutoff" else
                                                      "a number between 0 and 1") + f", got {v!r}")


def peak_stress(eps, force, stress, smooth):
    """(sigma_f, its standard error, strain at the peak) of a tensile run, or None if it never peaks.

    The force and the stress are averaged over the rows within +-smooth/2 strain of each row; the
    peak is that of the averaged force (after it the fibre necks, so the stress can keep rising
    while the force falls), sigma_f the averaged stress there, its error the standard error of the
    stress in that window.
    """
    eps = np.asarray(eps, dtype=float)
    order = np.argsort(eps, kind="stable")
    e, f, s = eps[order], np.asarray(force, float)[order], np.asarray(stress, float)[order]
    ok = np.isfinite(f) & np.isfinite(s)
    e, f, s = e[ok], f[ok], s[ok]
    if e.size < 3:
        return None
    lo = np.searchsorted(e, e - 0.5 * smooth, side="left")
    hi = np.searchsorted(e, e + 0.5 * smooth, side="right")
    cf = np.concatenate([[0.0], np.cumsum(f)])
    f_avg = (cf[hi] - cf[lo]) / (hi - lo)
    k = int(np.argmax(f_avg))
    if k == e.size - 1 or hi[k] >= e.size:
        return None                      # still rising at the end of the run
    w = s[lo[k]:hi[k]]
    return float(w.mean()), float(w.std(ddof=1) / math.sqrt(w.size)) if w.size > 1 else 0.0, float(e[k])


def _frame_spacing(frame_strain: np.ndarray, eps: float) -> float:
    """Strain between the two dump frames around ``eps``: the resolution of a frame-based strain."""
    fs = np.sort(np.asarray(frame_strain, dtype=float))
    if fs.size < 2:
        return 0.0
    k = int(np.clip(np.searchsorted(fs, eps), 1, fs.size - 1))
    return float(fs[k] - fs[k - 1])


def _check_same_run(lg, series, geometry, seen, units, dump, notes) -> None:
    """Refuse a log and a dump that are not of the same run: unit style, atom count, box length."""
    style = lg.unit_style()
    other = seen["units"] - {style}
    if other:
        raise MDParamsError(f"the dump is written in units {sorted(other)[0]!r} but the log {lg.path} in {style!r}: "
                            "not the same run", dump)
    natoms = series.run.natoms
    if natoms and seen["natoms"]:
        most = max(seen["natoms"])
        if most > natoms:
            raise MDParamsError(f"the dump has {most} atoms per frame but the log's tensile run {natoms} "
                                f"({lg.path}, line {series.run.first_line}): not the same run", dump)
        if most < natoms:
            notes.append(f"the dump holds {most} of the run's {natoms} atoms (a dump of a group)")
    lo, hi = series.steps[0], series.steps[-1]
    inside = (geometry.steps >= lo) & (geometry.steps <= hi)
    if inside.any():
        log_len = np.interp(geometry.steps[inside], series.steps, series.length)
        rel = np.abs(geometry.box_length[inside] - log_len) / np.abs(log_len)
        k = int(np.argmax(rel))
        if rel[k] > 2e-3:
            f_len, u_len = units.report("length")
            raise MDParamsError(
                f"the box length of the dump at step {int(geometry.steps[inside][k])} is "
                f"{geometry.box_length[inside][k] * f_len:.6g} {u_len}, the log's {log_len[k] * f_len:.6g} {u_len} "
                f"({lg.path}): the log and the dump are not of the same run", dump)


def _spread(by_criterion: dict, chosen: float) -> float:
    """Largest distance between the chosen strain and the other criteria's (0 if none)."""
    others = [v for v in by_criterion.values() if v is not None]
    return float(max((abs(v - chosen) for v in others), default=0.0))


def analyze(
    log: str | Path | LammpsLog,
    dump: str | Path,
    axis: str | None = None,
    types: Sequence[int] | None = None,
    lj_scales=None,
    **options,
) -> FibreParameters:
    """E, nu, K, G0 of a nanofibre from its LAMMPS tensile run.

    Parameters
    ----------
    log : str, Path or LammpsLog
        The LAMMPS log of the tensile run (it must echo ``units``).
    dump : str or Path
        Text dump with coordinates (any of x/xs/xu/xsu), plain or gzip.
    axis : {"x", "y", "z"}, optional
        Fibre axis; default: the box length changed by ``fix deform`` in the log.
    types : sequence of int, optional
        Atom types that make up the fibre's cross-section (default: all atoms).
    lj_scales : LJScales, dict or (sigma [m], epsilon [J], mass [kg]), optional
        For ``units lj``: converts results to SI (GPa, nm, mJ/m^2). Without it, LJ results stay
        in reduced units.
    **options
        ``window=(eps_lo, eps_hi)``, ``initiation="peak"|"dissipation"|strain``,
        ``separation="auto"|"force"|"gap"|strain`` (auto: the gap criterion when the log gives a
        pair cutoff, else the force; both are reported in ``details``), ``smooth=0.02`` (strain),
        ``force_fraction=0.05``,
        ``cutoff`` (pair cutoff in the run's length unit, default from ``pair_style``),
        ``on_truncated="error"|"warn"`` for a cut-off dump. See :func:`analyze_run`.

    Returns
    -------
    FibreParameters

    Raises
    ------
    MDParamsError
        For unreadable input, a run with no linear part, nu >= 0.5, and similar; the message
        names the file. A run that never separates is not an error: ``G0.value`` is None and
        ``details["notes"]`` says why.

    Examples
    --------
    >>> p = analyze("log.lammps", "dump.fibre.lammpstrj", types=[1])   # doctest: +SKIP
    >>> p.E.value, p.E.unit                                              # doctest: +SKIP
    (35.7, 'epsilon/sigma^3')
    """
    return analyze_run(log, dump, axis, types, lj_scales, **options).parameters
