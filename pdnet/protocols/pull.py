"""The one runner of every pull to failure: a simulation advanced in chunks until a stop rule says
the specimen has failed, its series (reaction of each driven group vs time, so vs grip
displacement ``2 * speed * time``) joined over the chunks.

It serves the single PD fibre (:func:`pdnet.protocols.fibre_test`), the strip-loaded tensile test
of networks and plates (:func:`pdnet.protocols.tensile_test`) and the fibre-resolved mats
(:func:`pdnet.protocols.pull_mat`); they differ only in how they set the run up and in their stop
rule (:class:`ForceDrop`, :class:`StressDrop`).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..analysis.mechanics import StressStrain, stress_strain

__all__ = ["pull", "ForceDrop", "StressDrop", "check_output", "open_output", "close_output"]


def pull(sim, *, end_step: int, chunk: int, every: int, stop, on_chunk=None, writer=None) -> tuple[dict, bool]:
    """Run ``sim`` in chunks of ``chunk`` steps up to step ``end_step``, the series every ``every`` steps.

    After each chunk ``on_chunk(sim, series, n_new)`` (snapshots, progress) runs, then
    ``stop(sim, series, n_new)``; a true answer ends the run. ``series`` is the run's series joined
    over the chunks so far (each chunk's first output, the previous chunk's last, counted once);
    ``n_new`` the outputs the last chunk added. ``writer``: a :class:`pdnet.io.hdf5.RunWriter` of
    ``sim`` that gets each chunk's new rows (see :func:`open_output`). Returns (series, True if
    ``stop`` ended the run).
    """
    series = None
    while sim.step < end_step:
        res = sim.run(steps=min(chunk, end_step - sim.step), every=every, progress=False)
        part = {k: v[1:] if series is not None else v for k, v in res.series.items()}
        series = part if series is None else {k: np.concatenate([series[k], part[k]]) for k in series}
        if writer is not None:
            writer.extend_series(part)
        n_new = res.series["time"].shape[0] - 1
        if on_chunk is not None:
            on_chunk(sim, series, n_new)
        if stop(sim, series, n_new):
            return series, True
    return series, False


def check_output(output, overwrite: bool) -> None:
    """Refuse a protocol's ``output`` path before any work (as ``Simulation.run`` does)."""
    if output is not None:
        from ..io.hdf5 import check_output_path
        check_output_path(output, overwrite=overwrite)


def open_output(output, sim, overwrite: bool, protocol: str):
    """The run file of a protocol's run (None without ``output``): the series of every chunk and
    the snapshots (displacement and damage) the protocol takes, written as the run goes."""
    if output is None:
        return None
    from ..io.hdf5 import RunWriter
    w = RunWriter(output, sim, fields=("displacement", "damage"), overwrite=overwrite,
                  run_options={"protocol": protocol})
    w.append_fields(sim)
    return w


def close_output(writer, sim, curve: dict | None, message: str, exc: BaseException | None = None):
    """Close a protocol's run file: ``complete`` with its ``/curve`` group (``{name: (array, unit)}``)
    and ``message``; after ``exc``: ``interrupted`` (Ctrl-C) or ``failed``. Returns its path."""
    if writer is None:
        return None
    if exc is not None:
        writer.__exit__(type(exc), exc, None)
        return writer.location
    if curve:
        writer.write_group("curve", curve)
    writer.close(wall_time=sim.wall_time, complete=True, message=message)
    return writer.location


@dataclass
class ForceDrop:
    """Failed: bonds have broken and the reaction of driven group ``group`` along ``axis`` has fallen
    below ``fraction`` of the peak it reached before (a single fibre: it snaps once)."""

    group: int
    axis: int
    fraction: float = 0.02

    def __call__(self, sim, series, n_new) -> bool:
        force = series["reaction"][:, self.group, self.axis]
        peak = force.max()
        return bool(peak > 0 and force[-1] < self.fraction * peak and sim.broken_bonds() > 0)


@dataclass
class StressDrop:
    """Failed: past the peak, the mean stress of the last chunk is below ``fraction`` of the peak, and
    has stayed so for ``hold`` of the elapsed time (0: at once); with ``need_breaks``, only once bonds
    have broken (the ringing of an intact specimen can dip the stress to zero early on).

    The mean over a chunk counts the elastic ringing of separated halves, which has a zero mean, as
    failed. The stress is that of :func:`pdnet.analysis.stress_strain` with ``area`` [m^2],
    ``gauge`` [m] and the grips' ``speed`` [m/s].
    """

    area: float
    gauge: float
    speed: float
    fraction: float = 0.02
    hold: float = 0.0
    need_breaks: bool = False
    _below_since: float | None = None

    def curve(self, series) -> StressStrain:
        return stress_strain(series, area=self.area, gauge_length=self.gauge, speed=self.speed)

    def __call__(self, sim, series, n_new) -> bool:
        stress = self.curve(series).stress
        peak = float(stress.max())
        last = stress[-n_new:] if n_new > 0 else stress[-1:]
        broken = not self.need_breaks or int(series["broken_bonds"][-1]) > 0
        if peak > 0 and broken and np.argmax(stress) < stress.size - n_new and last.mean() < self.fraction * peak:
            self._below_since = sim.time if self._below_since is None else self._below_since
            return sim.time - self._below_since >= self.hold * sim.time
        self._below_since = None
        return False
