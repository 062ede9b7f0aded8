"""Observers of a run and the triggers that say when they act (HOOMD's writers and triggers).

An observer is attached to one :meth:`pdnet.Simulation.run`; the run calls it at the steps
its trigger fires. The step loop runs fused in Numba between those steps: the run returns to
Python at the next step any step-based trigger names (or the end), and nowhere else (a
progress bar or a wall-clock trigger adds no stop of its own). What a run does at such a step,
in this order:

1. ``advanced(sim, n)`` of every observer (the progress bar moves);
2. a bad point (a non-finite force or a runaway speed) raises :class:`BlowUpError`;
3. ``observe(sim, run)`` of every observer whose trigger fires at this step, or that asks for
   the run's first or last step (``at_start``, ``at_end``), in the order of the list (at the
   run's first step only those with ``at_start``);
4. a SIGINT/SIGTERM received meanwhile stops the run: ``interrupt(sim)`` of every observer
   (a checkpoint is written), then :class:`KeyboardInterrupt`.

When the run ends, ``close(sim, status, message, wall_time)`` of every observer, with status
``complete``, ``failed`` (a blow-up), ``interrupted`` or ``incomplete`` (any other exception).

Example::

    from pdnet.observers import Periodic, TimeSeries, EnergyAudit, Checkpoint
    from pdnet.io.hdf5 import RunWriter

    writer = RunWriter("run.h5", sim, fields=("displacement", "damage"), checkpoints=True)
    series = TimeSeries(Periodic(100), writer=writer, fields_every=1000)
    sim.run(steps=10_000, observers=[series, EnergyAudit(Periodic(100)),
                                     Checkpoint(writer, Periodic(5000))])
    series.result()["kinetic_energy"]        # one value per recorded step [J]

``Simulation.run(output=..., every=..., fields_every=..., checkpoint_every=...)`` builds these
observers itself, and records its options in the file (``RunWriter(run_options=...)``), which
:func:`pdnet.protocols.resume` needs to continue a run.
"""
from __future__ import annotations

import math
import time as _time

import numpy as np
from tqdm import tqdm

from .errors import BlowUpError
from .units import KERNEL_UNITS as KU

__all__ = ["Trigger", "Periodic", "WallTime", "AnyOf", "Observer", "TimeSeries", "EnergyAudit", "Checkpoint",
           "Progress", "SERIES_KEYS"]

#: the observables of the time series (see :class:`pdnet.solver.RunResult`)
SERIES_KEYS = ("step", "time", "reaction", "kinetic_energy", "strain_energy", "broken_bonds", "max_damage")


# ---- triggers ------------------------------------------------------------------------------------

class Trigger:
    """When an observer acts: ``trigger(step, run)`` is True at the steps it fires.

    ``next(step)`` is the first step after ``step`` at which it fires by the step count alone
    (the run stops its fused loop there), or None for a trigger that names no step in advance.
    """

    def __call__(self, step: int, run) -> bool:
        raise NotImplementedError

    def next(self, step: int) -> int | None:
        return None


class Periodic(Trigger):
    """Fires at the steps that are multiples of ``period`` (counted from step 0 of the simulation)."""

    def __init__(self, period: int):
        if isinstance(period, bool) or int(period) != period or period < 1:
            raise ValueError(f"Periodic: period must be a positive integer, got {period!r}")
        self.period = int(period)

    def __call__(self, step, run):
        return step % self.period == 0

    def next(self, step):
        return step + self.period - step % self.period

    def __repr__(self):
        return f"Periodic({self.period})"


class WallTime(Trigger):
    """Fires once ``minutes`` of wall time have passed since it last fired (or the run began).

    It names no step of its own: it is looked at where the run stops anyway, and only at the
    steps where ``gate`` fires and at the run's last step (``gate`` None: wherever the run stops).
    :meth:`reset` restarts the clock (an observer calls it when it acts).
    """

    def __init__(self, minutes: float, gate: Trigger | None = None):
        if not (isinstance(minutes, (int, float)) and math.isfinite(minutes) and minutes > 0):
            raise ValueError(f"WallTime: minutes must be > 0, got {minutes!r}")
        self.seconds = 60.0 * float(minutes)
        self.gate = gate
        self._since = _time.perf_counter()

    def reset(self):
        self._since = _time.perf_counter()

    def __call__(self, step, run):
        if self.gate is not None and not (self.gate(step, run) or step == run.end):
            return False
        return _time.perf_counter() - self._since >= self.seconds

    def __repr__(self):
        return f"WallTime({self.seconds / 60.0!r} min)"


class AnyOf(Trigger):
    """Fires where any of its triggers fires."""

    def __init__(self, *triggers: Trigger):
        self.triggers = tuple(t for t in triggers if t is not None)

    def __call__(self, step, run):
        return any(t(step, run) for t in self.triggers)

    def next(self, step):
        nxt = [s for s in (t.next(step) for t in self.triggers) if s is not None]
        return min(nxt) if nxt else None

    def reset(self):
        for t in self.triggers:
            if hasattr(t, "reset"):
                t.reset()


# ---- observers -----------------------------------------------------------------------------------

class Observer:
    """Base class: override what you need. ``trigger`` None: the observer is never called by step
    (only its hooks run). ``at_start`` / ``at_end``: also called at the run's first / last step."""

    trigger: Trigger | None = None
    at_start: bool = False
    at_end: bool = False

    def attach(self, sim, run):
        """The run begins (``run.start``, ``run.end``: its first and last step)."""

    def advanced(self, sim, nsteps: int):
        """The fused loop came back after ``nsteps`` steps."""

    def observe(self, sim, run):
        """The trigger fired at ``sim.step``."""

    def interrupt(self, sim):
        """The run stops on a signal at ``sim.step`` (before ``close``)."""

    def close(self, sim, status: str, message: str, wall_time: float):
        """The run ended: status ``complete``, ``failed``, ``interrupted`` or ``incomplete``."""

    def fires(self, step: int, run) -> bool:
        """At the run's first step only ``at_start`` counts; later, the trigger or ``at_end``."""
        if step == run.start:
            return self.at_start
        if self.trigger is not None and self.trigger(step, run):
            return True
        return self.at_end and step == run.end


class TimeSeries(Observer):
    """The time series (:data:`SERIES_KEYS`, SI) in memory and, with ``writer``, in the run file.

    ``fields_every``: field snapshots (the writer's fields) at those of its steps that are
    multiples of it. The writer belongs to this observer from now on: it is closed with the run
    (marked failed, interrupted or complete). Records the run's first step unless ``at_start`` is
    False (a resumed run, whose first step is in the file already) and always its last.
    """

    def __init__(self, trigger: Trigger, writer=None, fields_every: int = 0, at_start: bool = True):
        if int(fields_every) != fields_every or fields_every < 0:
            raise ValueError(f"fields_every must be a non-negative integer, got {fields_every!r}")
        self.trigger = trigger
        self.writer = writer
        self.fields_every = int(fields_every)
        self.at_start = bool(at_start)
        self.at_end = True
        self.series = {k: [] for k in SERIES_KEYS}

    @property
    def path(self):
        """Where the run file is: its path, or ``RUN.h5.part`` for a replacement that did not complete."""
        return self.writer.location if self.writer is not None else None

    def observe(self, sim, run):
        obs = run.observables()
        for k in self.series:
            self.series[k].append(obs[k])
        if self.writer is not None:
            self.writer.append_series(obs)
            if self.fields_every and sim.step % self.fields_every == 0:
                self.writer.append_fields(sim, obs["_damage"])

    def close(self, sim, status, message, wall_time):
        if self.writer is None:
            return
        if status == "failed":
            self.writer.mark_failed(message)
        elif status == "interrupted":
            self.writer.mark_interrupted(message)
        self.writer.close(wall_time=wall_time, complete=status == "complete")

    def result(self) -> dict:
        """The series recorded so far, as arrays."""
        return {k: np.asarray(v) for k, v in self.series.items()}


class EnergyAudit(Observer):
    """Blow-up check: the energy KE + U may grow only by the work of the drivers and body forces.

    An instability that saturates below the speed limit (amplitude ~ one spacing) shows as
    energy created from nothing: :class:`BlowUpError` when ``E > factor x (E0 + W)``, with E0
    the energy at its first call and W the work done since. ``at_start`` False (a resumed run):
    the budget starts at its first call after the start.
    """

    def __init__(self, trigger: Trigger, factor: float = 2.0, at_start: bool = True):
        self.trigger = trigger
        self.factor = float(factor)
        self.at_start = bool(at_start)
        self.at_end = True
        self._E0 = None
        self._W0 = 0.0

    def observe(self, sim, run):
        obs = run.observables()
        E = obs["kinetic_energy"] + obs["strain_energy"]
        if self._E0 is None:
            self._E0, self._W0 = E, sim.work_done_kernel
            return
        allowed = self._E0 + max((sim.work_done_kernel - self._W0) * KU.energy, 0.0)
        if E > 0.0 and E > self.factor * allowed:
            point = int(sim.body_index(np.argmax(np.einsum("ij,ij->i", sim.v, sim.v))))
            raise BlowUpError(
                f"blow-up at step {sim.step} (t = {sim.time:.6g} s): the energy {E:.4g} J is "
                f"{E / max(allowed, 1e-300):.3g} x the initial energy plus the work done on the body "
                f"({allowed:.4g} J): an instability (dt = {sim.dt:.4g} s, stable bound {sim.dt_bound:.4g} s)",
                sim.step, sim.time, point)


class Checkpoint(Observer):
    """The full state into the run file (``writer``, opened with ``checkpoints=True``) where its
    trigger fires, and when the run stops on a signal; :func:`pdnet.protocols.resume` continues
    from the last one bit for bit. A :class:`WallTime` in the trigger restarts at every write."""

    def __init__(self, writer, trigger: Trigger):
        if writer is None:
            raise ValueError("checkpoints need an output run file")
        self.writer = writer
        self.trigger = trigger

    def attach(self, sim, run):
        if hasattr(self.trigger, "reset"):
            self.trigger.reset()

    def observe(self, sim, run):
        self.writer.write_checkpoint(sim)
        if hasattr(self.trigger, "reset"):
            self.trigger.reset()

    def interrupt(self, sim):
        self.writer.write_checkpoint(sim)


class Progress(Observer):
    """A tqdm progress bar over the run's steps (moves wherever the fused loop comes back)."""

    def __init__(self):
        self._bar = None

    def attach(self, sim, run):
        self._bar = tqdm(total=run.end - run.start, unit="step", leave=False)

    def advanced(self, sim, nsteps):
        self._bar.update(nsteps)

    def close(self, sim, status, message, wall_time):
        if self._bar is not None:
            self._bar.close()
