"""A strip-loaded tensile test of a network or plate run to complete failure, damage snapshots kept in memory."""
from __future__ import annotations

import math
import time as _time
from dataclasses import dataclass, field

import numpy as np

from ..analysis.mechanics import StressStrain, stress_strain
from ..scenes.basic import add_strips, linear_profile
from ..solver import Simulation, Velocity
from .pull import StressDrop, check_output, close_output, open_output, pull

__all__ = ["TensileRun", "tensile_test"]


@dataclass
class TensileRun:
    """What :func:`tensile_test` returns (SI).

    Attributes
    ----------
    curve : StressStrain
    series : the run's series (``RunResult.series`` of all chunks joined)
    snapshot_times : (k,) [s]; snapshots : (k, N) float32 damage at those times
    positions : (N, 3) reference positions [m]
    n_bonds : physical bonds at the start; n_directed : directed bonds
    dt : [s]; dt_bound : the Silling-Askari bound [s]; steps : steps run
    wall_time : stepping wall time [s]; setup_time : neighbour list + setup [s]
    stopped : why the run ended ("failure" or "t_end")
    displacements : (k, N, 3) float32 displacement at ``snapshot_times`` [m]
    path : the run file (``output``), or None
    """

    curve: StressStrain
    series: dict
    snapshot_times: np.ndarray
    snapshots: np.ndarray
    positions: np.ndarray
    n_bonds: int
    n_directed: int
    dt: float
    dt_bound: float
    steps: int
    wall_time: float
    setup_time: float
    stopped: str
    extra: dict = field(default_factory=dict)
    displacements: np.ndarray | None = None
    path: str | None = None


def tensile_test(body, material, *, speed: float = 1.0, strip: float = 50e-6, area: float | None = None,
                 t_end: float, dt: float | None = None, safety: float = 0.8, every: int = 20, snapshot_every: int = 10,
                 stop_fraction: float = 0.02, stop_after_peak: float = 0.05, volume_correction=None,
                 progress=None, output=None, overwrite: bool = False) -> TensileRun:
    """Pull the strips ``bottom`` / ``top`` apart at ``speed`` each, until complete failure or ``t_end``.

    Adds the strips (``width = strip`` along y) if the body lacks them, starts from the paper's
    linear velocity profile, records the series every ``every`` steps and a damage snapshot every
    ``snapshot_every`` outputs. Complete failure: after the peak, the stress has stayed below
    ``stop_fraction`` of the peak for ``stop_after_peak`` of the elapsed time (so a transient dip
    does not end the run): the mean stress over each chunk of ``every * snapshot_every`` steps is
    used, so the elastic ringing of the separated halves, which has a zero mean, counts as failed.

    Parameters
    ----------
    body : Body; material : PMB
    speed : strip speed [m/s] (default 1 m/s = 1 um/us, the paper's)
    strip : strip width [m] (default 50 um)
    area : cross-section for the stress [m^2]; default the body's x-extent x z-extent
    t_end : the longest simulated time [s]
    dt : time step [s] (None: ``safety`` x the Silling-Askari stable bound)
    safety : fraction of the bound when dt is None (default 0.8, the engine's)
    output : a run file (as ``Simulation.run(output=...)``): the series, the snapshots
        (displacement and damage) and the curve (``/curve``), written as the run goes;
        ``overwrite`` replaces an existing one when the run is complete
    """
    if not (math.isfinite(t_end) and t_end > 0):
        raise ValueError(f"t_end must be > 0 s, got {t_end!r}")
    check_output(output, overwrite)
    if "bottom" not in body.groups or "top" not in body.groups:
        add_strips(body, 1, strip)
    x = body.positions
    half = 0.5 * (body.lattice_constant or 0.0)
    ext = x.max(axis=0) - x.min(axis=0) + 2 * half
    if area is None:
        area = float(ext[0] * ext[2])
    gauge = float(ext[1] - 2 * strip)
    if volume_correction is None:
        volume_correction = body.lattice_constant is not None
    t0 = _time.perf_counter()
    sim = Simulation(body, material, [Velocity("bottom", (0, -speed, 0)), Velocity("top", (0, speed, 0))],
                     initial_velocity=linear_profile(body, 1, speed, strip), dt=dt, safety=safety,
                     volume_correction=volume_correction)
    setup = _time.perf_counter() - t0
    n_steps = int(round(t_end / sim.dt))
    snaps, stimes = [sim.damage().astype(np.float32)], [sim.time]
    disps = [sim.displacements.astype(np.float32)]
    rule = StressDrop(area, gauge, speed, fraction=stop_fraction, hold=stop_after_peak)
    writer = open_output(output, sim, overwrite, "tensile_test")

    def on_chunk(sim, series, n_new):
        snaps.append(sim.damage().astype(np.float32))
        disps.append(sim.displacements.astype(np.float32))
        stimes.append(sim.time)
        if writer is not None:
            writer.append_fields(sim)
        if progress:
            progress(sim, rule.curve(series))

    try:
        series, failed = pull(sim, end_step=n_steps, chunk=every * snapshot_every, every=every, stop=rule,
                              on_chunk=on_chunk, writer=writer)
    except BaseException as e:
        close_output(writer, sim, None, "", e)
        raise
    stopped = "failure" if failed else "t_end"
    curve = stress_strain(series, area=area, gauge_length=gauge, speed=speed)
    path = close_output(writer, sim, {"time": (curve.time, "s"), "strain": (curve.strain, "1"),
                                      "stress": (curve.stress, "Pa"), "broken": (curve.broken_bonds, "1")},
                        f"tensile test, stopped at {stopped}")
    return TensileRun(curve=curve, series=series, snapshot_times=np.asarray(stimes),
                      snapshots=np.asarray(snaps), positions=body.positions.copy(),
                      n_bonds=sim.bonds.n_directed // 2, n_directed=sim.bonds.n_directed, dt=sim.dt,
                      dt_bound=sim.dt_bound, steps=sim.step, wall_time=sim.wall_time, setup_time=setup,
                      stopped=stopped, displacements=np.asarray(disps), path=path)
