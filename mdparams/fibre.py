"""Per-frame geometry of a periodic nanofibre and its axial force, stress and strain.

The fibre runs along one periodic box direction (its *axis*); the two other directions are the
transverse plane, usually free surfaces in vacuum. Following the paper (section 2.3, Fig. 3b):

* the centroid axis is the mean transverse position of the (selected) atoms;
* ``R_ave`` is the mean transverse distance of the atoms to that axis;
* ``R_eff = 3/2 R_ave``, the radius of the solid cylinder whose mean radial distance is
  ``R_ave`` (for a uniform disc of radius R, the mean distance to the centre is 2R/3);
* the axial force is ``F = -P_aa V / L_a`` (``P_aa`` the box pressure along the axis, V the box
  volume, ``L_a`` the box length along the axis), positive in tension. LAMMPS divides the
  virial by the whole box volume, fibre plus vacuum, so ``-P_aa V`` is the virial sum and
  dividing by ``L_a`` gives a force. (The paper's words, "the virial stress multiplied by the
  length of the box", give a quantity of dimension force x length / area... see docs/mdparams.md.)
* ``sigma = F / (pi R_eff^2)``; engineering strain ``(L_a - L_a0) / L_a0``.

All functions take and return plain arrays; quantities are in the unit system given (SI when
the scales are known, reduced LJ otherwise).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Iterable, Sequence

import numpy as np

from .errors import MDParamsError
from .lammps.dump import Box, Frame
from .lammps.log import LammpsLog, ThermoRun
from .units import UnitSystem

__all__ = [
    "AXES",
    "axis_index",
    "fibre_axis",
    "transverse_centroid",
    "effective_radius",
    "FibreGeometry",
    "frame_geometry",
    "largest_axial_gap",
    "TensionSeries",
    "tension_series",
    "CurveFit",
    "engineering_curve",
    "offset_yield",
]

AXES = ("x", "y", "z")


def axis_index(axis: str | int) -> int:
    """0, 1, 2 for ``x``, ``y``, ``z`` (or the index itself)."""
    if isinstance(axis, (int, np.integer)) and 0 <= axis < 3:
        return int(axis)
    if isinstance(axis, str) and axis.lower() in AXES:
        return AXES.index(axis.lower())
    raise MDParamsError(f"axis must be x, y or z, not {axis!r}")


#: the keyword that names the fibre axis, and the flag of ``mdparams analyze`` for it
_AXIS_FLAG = {"axis=": "--axis"}


def fibre_axis(log: LammpsLog | None, given: str | None = None) -> str:
    """The fibre axis: the box length changed by ``fix deform`` in the log, else ``given``.

    Raises
    ------
    MDParamsError
        If neither the log nor the user names one axis, or they disagree.
    """
    found: set[str] = set()
    if log is not None:
        for run in log.runs:
            for fix in run.deform:
                found.update(fix.axes)
    if given is not None:
        given = AXES[axis_index(given)]
        if found and given not in found:
            raise MDParamsError(
                f"axis {given!r} was given but fix deform in the log changes {', '.join(sorted(found))}",
                log.path if log else None,
            )
        return given
    if len(found) == 1:
        return found.pop()
    where = log.path if log is not None else None
    if not found:
        raise MDParamsError("no 'fix deform' of a box length in the log: give the fibre axis (axis=)", where,
                            flags=_AXIS_FLAG)
    raise MDParamsError(f"fix deform changes several box lengths ({', '.join(sorted(found))}): give axis=", where,
                        flags=_AXIS_FLAG)


def _fractional(positions: np.ndarray, box: Box) -> np.ndarray:
    """Fractional coordinates ``s`` with ``r = lo + H s``, shape [n, 3]."""
    return np.linalg.solve(box.matrix, (positions - box.lo).T).T


def transverse_centroid(positions: np.ndarray, box: Box, axis: str | int) -> np.ndarray:
    """Centroid of the atoms in the plane normal to ``axis``, robust to periodic wrapping.

    For each periodic transverse direction the fractional coordinates are first averaged as
    angles on the circle (so a fibre cut in two by a box face is seen whole), then refined by
    the arithmetic mean of the minimum-image offsets from that estimate; non-periodic
    directions use the plain mean.

    Parameters
    ----------
    positions : numpy.ndarray
        Cartesian positions, shape [n, 3], wrapped or unwrapped.
    box : Box
    axis : str or int

    Returns
    -------
    numpy.ndarray
        Fractional centroid, shape [3]; its ``axis`` component is 0 (meaningless).
    """
    a = axis_index(axis)
    if len(positions) == 0:
        raise MDParamsError("no atoms selected for the fibre geometry")
    s = _fractional(np.asarray(positions, dtype=float), box)
    centre = np.zeros(3)
    for d in range(3):
        if d == a:
            continue
        if box.periodic(d):
            theta = 2.0 * np.pi * s[:, d]
            c = np.arctan2(np.sin(theta).mean(), np.cos(theta).mean()) / (2.0 * np.pi)
            ds = s[:, d] - c
            ds -= np.round(ds)
            centre[d] = c + ds.mean()
        else:
            centre[d] = s[:, d].mean()
    return centre


def _transverse_offsets(positions: np.ndarray, box: Box, axis: int, centre: np.ndarray) -> np.ndarray:
    """Cartesian offsets from the centroid axis, the axial component removed, shape [n, 3]."""
    s = _fractional(positions, box)
    ds = s - centre
    for d in range(3):
        if d != axis and box.periodic(d):
            ds[:, d] -= np.round(ds[:, d])
    ds[:, axis] = 0.0
    dr = ds @ box.matrix.T
    # distance normal to the Cartesian axis
    dr[:, axis] = 0.0
    return dr


def effective_radius(positions: np.ndarray, box: Box, axis: str | int) -> tuple[float, float]:
    """``(R_ave, R_eff)`` of a set of atoms: mean transverse distance to the centroid axis and
    ``3/2`` of it (paper Fig. 3b), in the positions' length unit."""
    a = axis_index(axis)
    positions = np.asarray(positions, dtype=float)
    centre = transverse_centroid(positions, box, a)
    dr = _transverse_offsets(positions, box, a, centre)
    r_ave = float(np.sqrt((dr**2).sum(axis=1)).mean())
    return r_ave, 1.5 * r_ave


def largest_axial_gap(positions: np.ndarray, box: Box, axis: str | int) -> float:
    """Width of the widest atom-free slab normal to ``axis`` (periodic along it), in length
    units. A fibre is fully separated when this exceeds the pair cutoff."""
    a = axis_index(axis)
    s = _fractional(np.asarray(positions, dtype=float), box)[:, a]
    s = np.sort(s - np.floor(s))
    if len(s) == 0:
        raise MDParamsError("no atoms selected for the gap search")
    gaps = np.diff(s, append=s[0] + 1.0)
    return float(gaps.max() * box.lengths[a])


@dataclass(frozen=True)
class FibreGeometry:
    """Geometry of each dump frame (arrays of shape [n_frames], length in the dump's units).

    Attributes
    ----------
    steps : numpy.ndarray
    r_ave, r_eff : numpy.ndarray
        Mean transverse distance to the centroid axis and ``1.5 r_ave``.
    box_length : numpy.ndarray
        Box length along the axis.
    gap : numpy.ndarray
        Widest empty slab across the fibre (:func:`largest_axial_gap`).
    natoms : numpy.ndarray
        Atoms used per frame (after the type filter).
    coordinates : str
        Which coordinates the dump provided (see :meth:`Frame.coordinate_kind`).
    """

    steps: np.ndarray
    r_ave: np.ndarray
    r_eff: np.ndarray
    box_length: np.ndarray
    gap: np.ndarray
    natoms: np.ndarray
    coordinates: str


def frame_geometry(frames: Iterable[Frame], axis: str | int, types: Sequence[int] | None = None) -> FibreGeometry:
    """Stream dump frames into a :class:`FibreGeometry`.

    Parameters
    ----------
    frames : iterable of Frame
        E.g. ``iter_dump(path)``; consumed one at a time.
    axis : str or int
    types : sequence of int, optional
        Use only atoms of these LAMMPS types (e.g. the polymer, not the nanoparticle).
    """
    a = axis_index(axis)
    rows = []
    kind = ""
    path = ""
    for frame in frames:
        path = frame.path
        r = frame.positions("wrapped")
        kind = frame.coordinate_kind("wrapped")
        if types is not None:
            if "type" not in frame:
                raise MDParamsError("a type filter was given but the dump has no 'type' column", frame.path, frame.atoms_line)
            r = r[np.isin(frame["type"], np.asarray(list(types)))]
            if len(r) == 0:
                raise MDParamsError(f"no atoms of types {list(types)} in the frame at step {frame.timestep}", frame.path, frame.line)
        r_ave, r_eff = effective_radius(r, frame.box, a)
        rows.append((frame.timestep, r_ave, r_eff, frame.box.lengths[a], largest_axial_gap(r, frame.box, a), len(r)))
    if not rows:
        raise MDParamsError("the dump has no complete frame", path or None)
    arr = np.array(rows, dtype=float)
    order = np.argsort(arr[:, 0], kind="stable")
    arr = arr[order]
    if np.any(np.diff(arr[:, 0]) == 0):
        raise MDParamsError("the dump has two frames at the same step", path)
    return FibreGeometry(arr[:, 0].astype(np.int64), arr[:, 1], arr[:, 2], arr[:, 3], arr[:, 4], arr[:, 5].astype(np.int64), kind)


@dataclass(frozen=True)
class TensionSeries:
    """The thermo rows of a tensile run, in the analysis unit system (arrays [n_rows]).

    Attributes
    ----------
    steps : numpy.ndarray
    strain : numpy.ndarray
        Engineering strain from the box length, ``(L - L0) / L0``.
    length : numpy.ndarray
        Box length along the axis [length unit].
    force : numpy.ndarray
        Axial force ``-P_aa V / L_a`` [force unit], positive in tension.
    potential : numpy.ndarray
        Extensive potential energy [energy unit] (``PotEng`` times the atom count if the log
        was normalised).
    run : ThermoRun
        The thermo block used (all its columns kept).
    units : UnitSystem
        Conversion of the raw LAMMPS values to the analysis unit system (SI, or reduced LJ).
    """

    steps: np.ndarray
    strain: np.ndarray
    length: np.ndarray
    force: np.ndarray
    potential: np.ndarray
    run: ThermoRun
    units: UnitSystem


def _pick_run(log: LammpsLog, axis: str) -> ThermoRun:
    """The tensile run: the last run with fix deform along ``axis`` and the columns needed;
    else the last run with the columns."""
    need = ("Step", f"P{axis}{axis}", f"L{axis}")
    candidates = [r for r in log.runs if len(r) > 1 and all(n in r for n in need)]
    deformed = [r for r in candidates if any(axis in f.axes for f in r.deform)]
    if deformed:
        return deformed[-1]
    if candidates:
        return candidates[-1]
    longest = max(log.runs, key=len, default=None)
    if longest is None:
        raise MDParamsError("the log has no thermo block", log.path)
    missing = [n for n in need if n not in longest]
    raise MDParamsError(
        f"no thermo block has the columns {', '.join(need)} needed for the axial force; "
        f"the longest block lacks {', '.join(missing)}",
        log.path,
        longest.first_line,
    )


def tension_series(log: LammpsLog, axis: str | int, units: UnitSystem, run: ThermoRun | None = None) -> TensionSeries:
    """Strain, axial force and extensive potential energy of the tensile run of a log.

    The axial force is ``F = -P_aa V / L_a``; V is the ``Volume`` column, or ``Lx Ly Lz``
    when the block has no ``Volume``. A NaN or infinity in any column used is an error that
    names the log line of its row.
    """
    ax = AXES[axis_index(axis)]
    run = run or _pick_run(log, ax)
    path = log.path
    col = run.finite_column
    p = col(f"P{ax}{ax}", path) * units.pressure
    length = col(f"L{ax}", path) * units.length
    if "Volume" in run:
        volume = col("Volume", path) * units.length**3
    else:
        volume = col("Lx", path) * col("Ly", path) * col("Lz", path) * units.length**3
    force = -p * volume / length
    col("PotEng", path)
    pe = run.extensive("PotEng", path) * units.energy
    strain = (length - length[0]) / length[0]
    return TensionSeries(col("Step", path).astype(np.int64), strain, length, force, pe, run, units)


def interpolate_to_rows(steps_rows: np.ndarray, geometry: FibreGeometry, values: np.ndarray) -> np.ndarray:
    """Linear interpolation in step of per-frame ``values`` onto thermo rows; NaN outside the
    frames' step range (no extrapolation)."""
    out = np.interp(steps_rows, geometry.steps, values)
    outside = (steps_rows < geometry.steps[0]) | (steps_rows > geometry.steps[-1])
    out[outside] = np.nan
    return out


@dataclass(frozen=True)
class CurveFit:
    """The smoothed engineering stress-strain curve of :func:`engineering_curve` (arrays [n_grid]).

    Attributes
    ----------
    strain : numpy.ndarray
        Grid of engineering strain, uniform, from 0.
    stress : numpy.ndarray
        Local-linear fit of the row stresses within +-width/2 of each grid strain.
    band : numpy.ndarray
        Standard error of ``stress`` (thermal noise of the rows, AR(1)-corrected): the noise band
        of one run, not a run-to-run spread.
    modulus, modulus_se, intercept : float
        Slope of a straight line through the rows of the elastic window, its standard error, and its
        stress at zero strain (not zero in the shipped runs: the stress jumps within the first 0.002
        strain, an effect of the MD's strain rate).
    noise, rho : float
        Standard deviation of the row stresses about the curve; lag-1 autocorrelation of those residuals.
    """

    strain: np.ndarray
    stress: np.ndarray
    band: np.ndarray
    modulus: float
    modulus_se: float
    intercept: float
    noise: float
    rho: float


def engineering_curve(strain: np.ndarray, stress: np.ndarray, *, width: float, step: float,
                      window: tuple[float, float], end: float | None = None) -> CurveFit:
    """Smooth a noisy stress-strain series into a curve with its noise band.

    At each strain g of a grid of spacing ``step`` from 0 to ``end`` (default: the last row), a
    straight line is fitted by least squares to the rows with ``|strain - g| <= width/2`` and its
    value at g taken (a local-linear smoother: unlike a moving average it has no bias at the
    first rows, where the window is one-sided, and none on a straight part). The band is the
    standard error of that value, ``s sqrt(1/n + (g - mean)^2/Sxx)``, with s the residual standard
    deviation inflated by ``sqrt((1+rho)/(1-rho))`` for the rows' lag-1 autocorrelation rho.
    ``modulus`` is the slope of the rows inside the elastic ``window``.

    Parameters
    ----------
    strain, stress : numpy.ndarray
        Rows, strain increasing; NaN stresses are ignored.
    """
    from .elastic import linear_fit

    e = np.asarray(strain, dtype=float)
    y = np.asarray(stress, dtype=float)
    ok = np.isfinite(e) & np.isfinite(y)
    e, y = e[ok], y[ok]
    if e.size < 3 or not np.all(np.diff(e) >= 0):
        raise MDParamsError("the stress-strain rows must be at least 3, with the strain never decreasing")
    if not (width > 0 and step > 0):
        raise MDParamsError(f"curve width and step must be > 0, got {width!r}, {step!r}")
    top = float(e[-1] if end is None else min(end, e[-1]))
    grid = np.arange(0.0, top + 0.5 * step, step)
    grid = grid[grid <= top]
    cs = [np.concatenate([[0.0], np.cumsum(v)]) for v in (np.ones_like(e), e, y, e * e, e * y)]
    lo = np.searchsorted(e, grid - 0.5 * width, side="left")
    hi = np.searchsorted(e, grid + 0.5 * width, side="right")
    n, sx, sy, sxx, sxy = (c[hi] - c[lo] for c in cs)
    if np.any(n < 3):
        raise MDParamsError(f"fewer than 3 rows within +-{0.5 * width:g} strain of a point of the curve: "
                            "the smoothing width is too small for the row spacing")
    xm, ym = sx / n, sy / n
    vxx = sxx - n * xm * xm
    slope = np.where(vxx > 0, (sxy - n * xm * ym) / np.where(vxx > 0, vxx, 1.0), 0.0)
    value = ym + slope * (grid - xm)
    res = y - np.interp(e, grid, value)
    rho = float(np.clip((res[1:] * res[:-1]).sum() / (res**2).sum(), 0.0, 0.99)) if res.size > 2 else 0.0
    s = float(np.std(res)) * math.sqrt((1 + rho) / (1 - rho))
    band = s * np.sqrt(1.0 / n + np.where(vxx > 0, (grid - xm) ** 2 / np.where(vxx > 0, vxx, 1.0), 0.0))
    m = (e >= window[0]) & (e <= window[1])
    if m.sum() < 3:
        raise MDParamsError(f"fewer than 3 rows in the elastic window {window}")
    fit = linear_fit(e[m], y[m])
    return CurveFit(grid, value, band, fit.slope, fit.slope_se, fit.intercept, float(np.std(res)), rho)


def offset_yield(strain: np.ndarray, stress: np.ndarray, modulus: float, offset: float = 0.002,
                 intercept: float = 0.0) -> tuple[float, float] | None:
    """(yield stress, yield strain) by the offset rule: the first crossing of the curve below the
    elastic line shifted by ``offset`` strain, ``intercept + modulus (strain - offset)``; None if the
    curve never falls below it."""
    e = np.asarray(strain, dtype=float)
    d = np.asarray(stress, dtype=float) - intercept - modulus * (e - offset)
    below = np.nonzero((d[1:] <= 0) & (d[:-1] > 0))[0]
    if below.size == 0:
        return None
    k = int(below[0])
    t = d[k] / (d[k] - d[k + 1])
    eps_y = float(e[k] + t * (e[k + 1] - e[k]))
    return float(np.interp(eps_y, e, stress)), eps_y
