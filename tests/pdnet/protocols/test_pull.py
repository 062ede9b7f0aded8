"""The one pull-to-failure runner: chunks joined without repeating an output, stop rules on a
prescribed force history (a triangle: up to a peak, down to zero, then flat)."""
from __future__ import annotations

import numpy as np
import pytest

from pdnet.protocols import ForceDrop, StressDrop, pull


class FakeSim:
    """A stand-in for Simulation.run: the force at step n is ``force(n)`` on the top group, along x
    and y; bonds are broken from step ``break_step`` on. It records every ``every`` steps and the
    last step of a run, its first step included (as Simulation.run does)."""

    def __init__(self, force, break_step=10**9, dt=1.0):
        self.force, self.break_step, self.dt, self.step = force, break_step, dt, 0

    @property
    def time(self):
        return self.step * self.dt

    def broken_bonds(self):
        return int(self.step >= self.break_step)

    def run(self, *, steps, every, progress):
        start, end = self.step, self.step + steps
        rec = [start] + [s for s in range(start + 1, end + 1) if s % every == 0 or s == end]
        self.step = end
        r = np.zeros((len(rec), 2, 3))
        for i, s in enumerate(rec):
            r[i, 1, :2] = self.force(s)
            r[i, 0, :2] = -self.force(s)
        out = {"time": np.array(rec, float) * self.dt, "reaction": r,
               "broken_bonds": np.array([int(s >= self.break_step) for s in rec])}
        return type("Res", (), {"series": out})()


def triangle(n):
    return float(min(n, max(0, 200 - n)))          # peak 100 at step 100, zero from step 200


def test_chunks_are_joined_without_repeating_an_output():
    sim = FakeSim(triangle)
    series, failed = pull(sim, end_step=95, chunk=20, every=5, stop=lambda *a: False)
    assert not failed and sim.step == 95
    np.testing.assert_array_equal(series["time"], np.arange(0, 96, 5.0))
    np.testing.assert_array_equal(series["reaction"][:, 1, 0], [triangle(s) for s in range(0, 96, 5)])


def test_force_drop_waits_for_broken_bonds():
    # the force is below 2 % of the peak from step 197 on (200 - n < 2); the rule is checked at chunk ends
    sim = FakeSim(triangle, break_step=150)
    _, failed = pull(sim, end_step=1000, chunk=10, every=1, stop=ForceDrop(group=1, axis=0))
    assert failed and sim.step == 200
    sim = FakeSim(triangle, break_step=400)          # no bond broken: the force dip alone is not failure
    _, failed = pull(sim, end_step=1000, chunk=10, every=1, stop=ForceDrop(group=1, axis=0))
    assert failed and sim.step == 400


@pytest.mark.parametrize("hold,expect", [(0.0, 210), (0.1, 240)])
def test_stress_drop_holds_for_a_fraction_of_the_elapsed_time(hold, expect):
    """The mean stress of a chunk falls below 2 % of the peak first in the chunk ending at step 210
    (steps 201-210 are all zero); with hold = 0.1 it must stay so until t - t_first >= 0.1 t, which
    at chunk ends (multiples of 10) is first true at 240 (240 - 210 = 30 >= 24)."""
    sim = FakeSim(triangle)
    rule = StressDrop(area=1.0, gauge=1.0, speed=1.0, hold=hold)
    _, failed = pull(sim, end_step=1000, chunk=10, every=1, stop=rule)
    assert failed and sim.step == expect
