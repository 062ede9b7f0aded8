"""Observers and triggers (pdnet.observers) and the fused step loop they stop.

References: the keyword form of Simulation.run (the same observers built for the user), the
unfused step (the separate kernels called one after the other, as the engine did before the loop
was fused), and NumPy's own np.sum for the in-kernel pairwise summation.
"""
from __future__ import annotations

import numpy as np
import pytest

import pdnet
from pdnet import kernels as K
from pdnet import scenes
from pdnet.observers import AnyOf, Observer, Periodic, TimeSeries, WallTime

UM = 1e-6


def _pulled_plate(alpha=0.25, body_force=None, **kw):
    body = scenes.plate(60 * UM, 60 * UM, 5 * UM, 5 * UM)
    body.cracks.append(pdnet.SegmentCrack((15 * UM, 30 * UM), (45 * UM, 30 * UM)))
    scenes.add_strips(body, 1, 10 * UM)
    mat = pdnet.PMB(0.6819e27 * 256, 15 * UM, 0.00296, alpha=alpha, density=1250.0)
    v0 = scenes.linear_profile(body, 1, 2.0, 10 * UM)
    bcs = [pdnet.Velocity("bottom", (0, -2.0, 0)), pdnet.Velocity("top", (0, 2.0, 0))]
    if body_force is not None:
        bcs.append(pdnet.BodyForce(body_force))
    return pdnet.Simulation(body, mat, bcs, initial_velocity=v0, **kw)


class _Steps(Observer):
    def __init__(self, trigger):
        self.trigger = trigger
        self.steps = []
        self.advanced_by = 0

    def advanced(self, sim, nsteps):
        self.advanced_by += nsteps

    def observe(self, sim, run):
        self.steps.append(sim.step)


def test_periodic_and_any_of_name_their_next_step():
    p = Periodic(100)
    assert p.next(0) == 100 and p.next(99) == 100 and p.next(100) == 200
    assert AnyOf(Periodic(100), Periodic(30)).next(50) == 60
    assert AnyOf(Periodic(100), WallTime(1.0)).next(50) == 100      # a wall-clock trigger names no step
    with pytest.raises(ValueError, match="period"):
        Periodic(0)


def test_observer_form_equals_keyword_form_and_stops_where_asked():
    a = _pulled_plate()
    b = _pulled_plate()
    ra = a.run(steps=250, every=100)
    obs = _Steps(Periodic(30))
    series = TimeSeries(Periodic(100))
    rb = b.run(steps=250, observers=[series, obs])
    assert list(ra.series["step"]) == [0, 100, 200, 250]
    for k in ra.series:
        np.testing.assert_array_equal(ra.series[k], rb.series[k])
    assert obs.steps == list(range(30, 250, 30))         # not at the run's first or last step
    assert obs.advanced_by == 250
    # stopping the fused loop every 30 steps as well changes nothing
    np.testing.assert_array_equal(a.x, b.x)
    np.testing.assert_array_equal(a.bonds.code, b.bonds.code)
    with pytest.raises(ValueError, match="either observers"):
        b.run(steps=10, observers=[series], every=5)
    with pytest.raises(TypeError, match="Observer"):
        b.run(steps=10, observers=[object()])


def _unfused_step(sim, work):
    """One step with the separate kernels, in the documented order (the engine before the fusion);
    returns ``work`` plus the step's work of the drivers and body forces."""
    dt = sim.dt_kernel
    K.half_kick_drift(sim.x, sim.v, sim.f, sim.rho, dt, sim.fixed, sim.vfix)
    ct = sim.contact_list
    if sim.contact and K.max_displacement_sq(sim.x, ct.xbuild) > ct.rebuild_sq:
        sim.rebuild_contact()
    sim.compute_forces()
    first = sim.gidx[sim.gptr[:-1]]
    p = -float(np.sum(sim.internal * sim.vfix[first] * sim.fixed[first]))
    if sim.has_body_force:
        p += float(np.sum(sim.vol[:, None] * sim.bforce * sim.v))
    K.half_kick(sim.v, sim.f, sim.rho, dt, sim.fixed, sim.vfix, sim.speed_limit, sim.bad)
    sim.step += 1
    return work + dt * p


@pytest.mark.parametrize("kw", [{}, {"precision": "float32"}, {"compat": "lammps"}, {"compact": True},
                                {"alpha": 0.0, "fast_alpha0": True}, {"body_force": (1e12, -2e12, 0.0)}],
                         ids=["default", "float32", "lammps-contact", "compact", "alpha0", "body-force"])
@pytest.mark.parametrize("bits", [256, 512])
def test_fused_loop_is_bitwise_the_separate_kernels(kw, bits):
    """Positions, velocities, forces, s0, bonds and the work done after 300 steps of crack growth,
    in either vector width (the separate kernels follow the simulation's)."""
    fused = _pulled_plate(**kw)
    ref = _pulled_plate(**kw)
    fused.vector_width = ref.vector_width = bits
    fused.run(steps=300, every=300)
    work = ref.work_done_kernel
    for _ in range(300):
        work = _unfused_step(ref, work)
    assert ref.broken_bonds() > 0
    for name in ("x", "v", "f", "s0", "internal"):
        np.testing.assert_array_equal(getattr(fused, name), getattr(ref, name), err_msg=name)
    np.testing.assert_array_equal(fused.bonds.code, ref.bonds.code)
    assert work != 0.0 and fused.work_done_kernel == work


def test_in_kernel_sum_is_numpys_pairwise_sum():
    """The fused loop sums the drivers' power in NumPy's order: bitwise np.sum."""
    rng = np.random.default_rng(3)
    frames = np.zeros((64, 3), dtype=np.int64)
    vals = np.zeros(64)
    for n in list(range(0, 300)) + [1000, 8193, 100003]:
        a = rng.standard_normal(n) * 10.0 ** rng.integers(-5, 5, n)
        assert 0.0 + K.pairwise_sum(a, 0, n, frames, vals) == np.sum(a), n
