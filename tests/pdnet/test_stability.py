"""Stability at the extremes: the sharper time step (von Neumann limit of the linearised bonds),
runs just below and above it, degenerate bodies, and the energy drift of a long run."""
from __future__ import annotations

import numpy as np
import pytest

import pdnet
from pdnet import scenes, stability as S

UM = 1e-6
C = 0.6819e27
RHO = 1250.0


def _lattice(kind):
    dx = 5 * UM
    if kind == "line m=12":
        return scenes.fibre(60 * dx, dx), 12
    if kind == "layer m=3":
        return scenes.plate(12 * dx, 12 * dx, dx, dx), 3
    if kind == "layer m=6":
        return scenes.plate(16 * dx, 16 * dx, dx, dx), 6
    return scenes.block((6 * dx,) * 3, dx), 3            # "cube m=3"


LATTICES = ["line m=12", "layer m=3", "layer m=6", "cube m=3"]


def _assert_bounded(res):
    E = res.series["kinetic_energy"] + res.series["strain_energy"]
    dev = E / E[0] - 1
    third = max(1, (dev.size - 1) // 3)
    assert np.all(np.isfinite(E)) and np.abs(dev).max() < 1.0
    assert abs(E[-third:].mean() / E[1:third + 1].mean() - 1) < 0.25, "energy grows"


def _sim(kind, frac=None, v=0.05, s00=1.0, **kw):
    body, m = _lattice(kind)
    mat = pdnet.PMB(C, m * 5 * UM, s00, alpha=0.0, density=RHO)
    v0 = np.random.default_rng(4).normal(0.0, v, (body.n, 3))
    if frac is None:
        return pdnet.Simulation(body, mat, initial_velocity=v0, **kw)
    crit = S.critical_time_step(pdnet.Simulation(body, mat))
    with pytest.warns(pdnet.PDNetWarning):
        return pdnet.Simulation(body, mat, initial_velocity=v0, dt=frac * crit, **kw)


@pytest.mark.parametrize("kind", LATTICES)
def test_power_limit_is_above_silling_askari(kind):
    """Measured ratios 2/omega_max over the Silling-Askari bound: line 1.28, layers 1.66-1.9, cube 2.05
    (PERI_SEMANTICS.md: 1.3-2x); the power iteration agrees with Lanczos from below."""
    sim = _sim(kind)
    crit = S.critical_time_step(sim)
    ratio = crit / sim.dt_bound
    assert 1.2 < ratio < 2.2
    powr = S.critical_time_step(sim, method="power", tol=1e-10, maxiter=300)
    assert powr >= crit * (1 - 1e-6)                   # power iteration: omega from below, dt from above
    assert powr == pytest.approx(crit, rel=0.05)


def test_dt_power_option():
    body, m = _lattice("layer m=3")
    mat = pdnet.PMB(C, m * 5 * UM, 1.0, density=RHO)
    sim = pdnet.Simulation(body, mat, dt="power")
    assert sim.dt == pytest.approx(0.8 * sim.dt_critical, rel=1e-12)
    assert sim.dt_critical > 1.5 * sim.dt_bound
    assert pdnet.Simulation(body, mat, dt="silling-askari").dt == pdnet.Simulation(body, mat).dt


@pytest.mark.parametrize("kind", LATTICES)
def test_runs_just_below_and_above_the_limit(kind, tmp_path):
    """0.95 x the limit: bounded (white noise excites the top modes, whose Verlet energy error is
    O((omega dt/2)^2) ~ 0.9 here: measured |E/E0 - 1| <= 0.6, flat); 1.1 x: a BlowUpError naming the
    step, and the run file is kept (status failed)."""
    below = _sim(kind, 0.95)
    res = below.run(steps=1500, every=100)
    _assert_bounded(res)
    # the run file needs a driven group (the writer cannot chunk zero reaction columns): a free probe
    body, m = _lattice(kind)
    body.add_group("probe", [0])
    mat = pdnet.PMB(C, m * 5 * UM, 1.0, alpha=0.0, density=RHO)
    crit = S.critical_time_step(pdnet.Simulation(body, mat))
    v0 = np.random.default_rng(4).normal(0.0, 0.05, (body.n, 3))
    with pytest.warns(pdnet.PDNetWarning):
        above = pdnet.Simulation(body, mat, [pdnet.Velocity("probe", (None, None, None))],
                                 initial_velocity=v0, dt=1.1 * crit)
    path = tmp_path / "blowup.h5"
    # the unstable top mode can saturate at an amplitude ~ dx (the bonds' geometric nonlinearity),
    # below the speed limit; the energy audit of Simulation.run catches it then
    with pytest.raises(pdnet.BlowUpError, match="blow-up at step") as e:
        above.run(steps=1500, every=100, output=str(path))
    assert e.value.step < 1500 and path.exists()
    assert pdnet.read_run(str(path))["attrs"]["status"] == "failed"


def test_horizon_smaller_than_spacing_is_an_error():
    body = scenes.block((20 * UM,) * 3, 5 * UM)
    mat = pdnet.PMB(C, 4 * UM, 1e-3, density=RHO)
    for dt in (None, "power"):
        with pytest.raises(ValueError, match="no bonds"):
            pdnet.Simulation(body, mat, dt=dt)


@pytest.mark.parametrize("m", [1, 10])
def test_m_equal_1_and_10_run_stably(m):
    """m = 1: a chain with nearest neighbours only (bonds at exactly the horizon are kept; in 2D/3D
    m = 1 has zero shear stiffness, a mechanism, so it is tested on a line); m = 10 on a layer."""
    dx = 5 * UM
    body = scenes.plate(24 * dx, 24 * dx, dx, dx) if m == 10 else scenes.fibre(50 * dx, dx)
    mat = pdnet.PMB(C, m * dx, 1.0, alpha=0.0, density=RHO)
    v0 = np.zeros((body.n, 3))
    v0[:, 0] = np.random.default_rng(5).normal(0.0, 0.05, body.n)
    sim = pdnet.Simulation(body, mat, initial_velocity=v0, dt="power", volume_correction=False)
    # the bond count of the grid, counted here by brute force over all pairs of points (|xi| <= m dx kept)
    x = body.positions
    d = np.linalg.norm(x[:, None, :] - x[None, :, :], axis=2)
    expected = int(np.count_nonzero((d > 0) & (d <= m * dx * (1 + 1e-9))))
    assert sim.bonds.n_directed == expected and (m != 1 or expected == 2 * 49)
    res = sim.run(steps=500, every=50)
    _assert_bounded(res)


def test_one_point_body():
    body = pdnet.Body(np.zeros((1, 3)), [1e-16])
    mat = pdnet.PMB(C, 15 * UM, 1e-3, density=RHO)
    with pytest.raises(ValueError, match="no bonds"):
        pdnet.Simulation(body, mat)
    sim = pdnet.Simulation(body, mat, dt=1e-9, initial_velocity=[[1.0, 0.0, 0.0]])
    sim.run(steps=10, every=10)
    assert sim.positions[0, 0] == pytest.approx(1e-8, rel=1e-12) and sim.damage()[0] == 0.0


def test_coincident_points_are_an_error():
    with pytest.raises(ValueError, match="coincide"):
        pdnet.Body(np.array([[0.0, 0, 0], [1e-6, 0, 0], [1e-6, 0, 0]]), 1e-18)


def _pulled(s00, speed=2.0, alpha=0.25):
    body = scenes.plate(40 * UM, 40 * UM, 5 * UM, 5 * UM)
    scenes.add_strips(body, 1, 10 * UM)
    mat = pdnet.PMB(C, 15 * UM, s00, alpha=alpha, density=RHO)
    return pdnet.Simulation(body, mat, [pdnet.Velocity("bottom", (0, -speed, 0)), pdnet.Velocity("top", (0, speed, 0))],
                            initial_velocity=scenes.linear_profile(body, 1, speed, 10 * UM))


def test_tiny_s0_breaks_everything_at_once_and_stays_finite():
    """An isotropic expansion stretches every bond: with s00 = 1e-12 all break on step 1."""
    body = scenes.plate(40 * UM, 40 * UM, 5 * UM, 5 * UM)
    mat = pdnet.PMB(C, 15 * UM, 1e-12, alpha=0.25, density=RHO)
    c = body.positions.mean(axis=0)
    sim = pdnet.Simulation(body, mat, initial_velocity=1e4 * (body.positions - c))
    sim.run(steps=1, every=1)
    assert sim.broken_bonds() == sim.bonds.n_directed // 2
    sim.run(steps=50, every=10)
    assert sim.broken_bonds() == sim.bonds.n_directed // 2
    assert np.all(sim.damage() == 1.0) and np.all(np.isfinite(sim.positions))
    assert np.all(np.isinf(sim.critical_stretch))            # no intact bonds: s0 = inf, as LAMMPS


def test_huge_s0_breaks_nothing():
    sim = _pulled(1e6)
    sim.run(steps=300, every=100)
    assert sim.broken_bonds() == 0 and sim.damage().max() == 0.0


def test_huge_prescribed_velocity_breaks_the_body_without_false_blowup():
    """Grips at 1e4 m/s (1e4 um/us): the grips tear off; the speed limit includes the prescribed speed."""
    sim = _pulled(1e-3, speed=1e4)
    sim.run(steps=200, every=50)
    assert np.all(np.isfinite(sim.positions)) and sim.broken_bonds() > 0


@pytest.mark.slow
def test_energy_drift_over_1e5_steps():
    """An undamaged 3 x 3 x 3 cube (27 points, m = 2), white-noise velocities, dt = 0.8 x the power
    limit, 1e5 steps (one thread: 4 s): velocity Verlet has no secular drift. Measured:
    |E/E0 - 1| <= 0.26 (the bounded O((omega dt/2)^2) error of the top modes at 0.8 x the limit),
    mean of the last tenth minus the first tenth -3.4e-4. Bounds: 0.5 and 2e-3."""
    import numba
    dx = 5 * UM
    body = scenes.block((3 * dx,) * 3, dx)
    mat = pdnet.PMB(C, 2 * dx, 1.0, alpha=0.0, density=RHO)
    v0 = np.random.default_rng(6).normal(0.0, 0.05, (body.n, 3))
    sim = pdnet.Simulation(body, mat, initial_velocity=v0, dt="power")
    numba.set_num_threads(1)          # 27 points: thread start-up would dominate
    try:
        res = sim.run(steps=100_000, every=500)
    finally:
        numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    E = res.series["kinetic_energy"] + res.series["strain_energy"]
    dev = E / E[0] - 1
    tenth = dev.size // 10
    assert np.abs(dev).max() < 0.5
    assert abs(dev[-tenth:].mean() - dev[1:tenth + 1].mean()) < 2e-3
