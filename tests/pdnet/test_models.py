"""The 2D plane-stress and 1D bar PMB models: derived constants, closed-form stiffness, wave speed;
and the solver options that must not change results (alpha = 0 path, contact="auto") or change
them only at round-off (compaction) or at float32 level."""
from __future__ import annotations

import math

import numpy as np
import pytest

import pdnet
from pdnet import scenes

UM = 1e-6
E_PLA = 2.3136e9          # 3/2 K of the paper's K = 1.5424 GPa
G0_PLA = 0.365            # paper Table 1 [J/m^2]
RHO = 1250.0


def test_plane_stress_constants_and_inverses():
    """c = 9E/(pi t delta^3), s0 = sqrt(4 pi G0/(9 E delta)) (Ha & Bobaru 2010); nu = 1/3."""
    t, d = 5 * UM, 60 * UM
    m = pdnet.PMB.plane_stress(E=E_PLA, G0=G0_PLA, thickness=t, horizon=d, density=RHO)
    assert m.c == pytest.approx(9 * E_PLA / (math.pi * t * d**3), rel=1e-15)
    assert m.s00 == pytest.approx(math.sqrt(4 * math.pi * G0_PLA / (9 * E_PLA * d)), rel=1e-15)
    assert m.dimension == 2 and m.poisson_ratio == pytest.approx(1 / 3)
    assert m.young_modulus == pytest.approx(E_PLA, rel=1e-14)
    assert m.fracture_energy == pytest.approx(G0_PLA, rel=1e-14)
    assert m.wave_speed == pytest.approx(math.sqrt(E_PLA / (RHO * (1 - 1 / 9))), rel=1e-14)
    with pytest.raises(ValueError, match="thickness"):
        pdnet.PMB(1e27, d, 1e-3, density=RHO, dimension=2)


def test_bar_constants_and_inverses():
    """c = 2E/(A delta^2), s0 = sqrt(3 G0/(E delta)) (Bobaru et al. 2009)."""
    A, d = (5 * UM) ** 2, 60 * UM
    m = pdnet.PMB.bar(E=E_PLA, G0=G0_PLA, area=A, horizon=d, density=RHO)
    assert m.c == pytest.approx(2 * E_PLA / (A * d**2), rel=1e-15)
    assert m.s00 == pytest.approx(math.sqrt(3 * G0_PLA / (E_PLA * d)), rel=1e-15)
    assert m.young_modulus == pytest.approx(E_PLA, rel=1e-14)
    assert m.fracture_energy == pytest.approx(G0_PLA, rel=1e-14)
    assert m.wave_speed == pytest.approx(math.sqrt(E_PLA / RHO), rel=1e-14)
    with pytest.raises(ValueError, match="bulk modulus"):
        _ = m.bulk_modulus
    # 3D stays as it was
    k3 = pdnet.PMB.from_bulk(K=1.5424e9, G0=G0_PLA, horizon=d, density=RHO)
    assert k3.dimension == 3 and k3.young_modulus == pytest.approx(E_PLA, rel=1e-4)
    assert "dimension" not in k3.to_dict()


@pytest.mark.parametrize("m", [3, 12])
def test_bar_section_force_is_EA_eps(m):
    """A line of points under a uniform strain: the force across the middle section is
    c eps V^2 sum_k k nu_k = E A eps exactly with the volume factor (nu_m = 1/2: sum = m^2/2)."""
    dx = 5 * UM
    A = dx * dx
    body = scenes.fibre(100 * dx, dx)
    mat = pdnet.PMB.bar(E=E_PLA, G0=G0_PLA, area=A, horizon=m * dx, density=RHO)
    sim = pdnet.Simulation(body, mat)
    eps = 1e-3
    x = body.positions.copy()
    x[:, 0] *= 1 + eps
    f = sim.force_density_at(x)
    left = body.positions[:, 0] < 50 * dx
    F = (body.volumes[left] * f[left, 0]).sum()
    assert F == pytest.approx(E_PLA * A * eps, rel=1e-9)


def test_bar_wave_speed_is_sqrt_E_over_rho():
    """A smooth displacement pulse (sigma = 10 delta) in a bar splits in two halves that travel
    at sqrt(E/rho); dispersion of the discrete PD bar at this width is below 0.5 %. Bound 1 %."""
    dx, m = 5 * UM, 4
    n = 1200
    body = scenes.fibre(n * dx, dx)
    mat = pdnet.PMB.bar(E=E_PLA, G0=G0_PLA, area=dx * dx, horizon=m * dx, density=RHO, alpha=0.0)
    mat = pdnet.PMB(mat.c, mat.horizon, 1.0, alpha=0.0, density=RHO, dimension=1, area=dx * dx)
    x = body.positions[:, 0]
    xc, sig = 0.5 * n * dx, 10 * m * dx
    u0 = 1e-9 * np.exp(-0.5 * ((x - xc) / sig) ** 2)
    sim = pdnet.Simulation(body, mat)
    sim.x[:, 0] += sim.to_sim_order(u0) / UM      # kernel units (um), the simulation's point order
    sim.compute_forces()
    T = 0.8 * (0.5 * n * dx - 4 * sig) / mat.wave_speed
    sim.run(t_end=T, every=10**9)
    u = sim.displacements[:, 0]
    right = x > xc
    k = np.argmax(np.where(right, u, -np.inf))
    # sub-grid peak: parabola through the three points
    a, b, c = u[k - 1], u[k], u[k + 1]
    peak = x[k] + 0.5 * dx * (a - c) / (a - 2 * b + c)
    speed = (peak - xc) / sim.time
    assert speed == pytest.approx(mat.wave_speed, rel=1e-2)


def _interior_layer(n=25, m=4, dx=5 * UM):
    body = scenes.plate(n * dx, n * dx, dx, dx)
    mat = pdnet.PMB.plane_stress(E=E_PLA, G0=G0_PLA, thickness=dx, horizon=m * dx, density=RHO, alpha=0.0)
    sim = pdnet.Simulation(body, mat, volume_correction=False)
    centre = body.positions.mean(axis=0)
    i = int(np.argmin(np.linalg.norm(body.positions - centre, axis=1)))
    return body, mat, sim, centre, i


def test_plane_stress_dilatation_energy_is_3E_eps2_over_2():
    """In-plane isotropic strain eps: W = E eps^2/(1 - nu) = 3/2 E eps^2 (nu = 1/3). Measured at an
    interior point, m = 4, whole volumes: -3.1 % (grid quadrature of the horizon disc); bound 6 %."""
    body, mat, sim, centre, i = _interior_layer()
    eps = 1e-3
    x = body.positions.copy()
    x[:, :2] = centre[:2] + (1 + eps) * (body.positions[:, :2] - centre[:2])
    w = sim.strain_energy_at(x)[i]
    assert abs(w / (1.5 * E_PLA * eps**2) - 1) < 0.06


def test_plane_stress_long_wave_speed():
    """A long plane wave u_x = a cos(q x), q delta = 0.2: at an interior point
    -f_x/(rho q^2 u_x) = c_L^2 with c_L = sqrt(E/((1 - nu^2) rho)) (the force of the linear
    operator is the dispersion relation). Measured -3.4 % in c_L^2 (grid + dispersion); bound 6 %."""
    body, mat, sim, centre, i = _interior_layer()
    q = 0.2 / mat.horizon
    a = 1e-10
    x = body.positions.copy()
    x[:, 0] += a * np.cos(q * (body.positions[:, 0] - centre[0]))
    f = sim.force_density_at(x)[i, 0]
    c2 = -f / (RHO * q * q * a)
    assert abs(c2 / mat.wave_speed**2 - 1) < 0.06


def _pulled_plate(alpha=0.25, **kw):
    body = scenes.plate(60 * UM, 60 * UM, 5 * UM, 5 * UM)
    body.cracks.append(pdnet.SegmentCrack((15 * UM, 30 * UM), (45 * UM, 30 * UM)))
    scenes.add_strips(body, 1, 10 * UM)
    mat = pdnet.PMB(0.6819e27 * 256, 15 * UM, 0.00296, alpha=alpha, density=RHO)
    v0 = scenes.linear_profile(body, 1, 2.0, 10 * UM)
    return pdnet.Simulation(body, mat, [pdnet.Velocity("bottom", (0, -2.0, 0)), pdnet.Velocity("top", (0, 2.0, 0))],
                            initial_velocity=v0, **kw)


@pytest.mark.slow
def test_alpha_zero_fast_path_equals_the_general_kernel():
    """Same bonds broken, positions to round-off (the force sums are reassociated differently)."""
    a = _pulled_plate(alpha=0.0)
    b = _pulled_plate(alpha=0.0, fast_alpha0=True)
    assert b.integrator.opt and not a.integrator.opt
    a.run(steps=600, every=600)
    b.run(steps=600, every=600)
    assert a.broken_bonds() > 0
    np.testing.assert_array_equal(a.bonds.code, b.bonds.code)
    np.testing.assert_allclose(a.x, b.x, rtol=0, atol=1e-11 * np.abs(a.x - a.x0).max())


@pytest.mark.slow
def test_contact_auto_equals_contact_on():
    """Tension (contact never active) and a compressive impact (contact active): same bits."""
    for v in (2.0, -40.0):
        res = []
        for contact in (True, "auto"):
            body = scenes.plate(60 * UM, 60 * UM, 5 * UM, 5 * UM)
            scenes.add_strips(body, 1, 10 * UM)
            mat = pdnet.PMB(0.6819e27 * 256, 15 * UM, 0.00296, density=RHO)
            sim = pdnet.Simulation(body, mat, [pdnet.Velocity("bottom", (0, -v, 0)),
                                               pdnet.Velocity("top", (0, v, 0))], contact=contact)
            sim.run(steps=400, every=400)
            res.append(sim)
        np.testing.assert_array_equal(res[0].x, res[1].x)
        np.testing.assert_array_equal(res[0].bonds.code, res[1].bonds.code)
        if v < 0:
            assert res[1].contact_list.on, "the impact must switch the contact pass on"


def test_compaction_changes_round_off_only_and_keeps_the_full_family():
    ref = _pulled_plate()
    comp = _pulled_plate(compact=True)
    for _ in range(6):
        ref.run(steps=100, every=100)
        comp.run(steps=100, every=100)
    assert comp.bonds.n_directed == ref.bonds.n_directed            # damage still sees every bond
    assert comp.integrator.rows.n_directed < comp.bonds.n_directed            # the loop runs over fewer
    np.testing.assert_array_equal(ref.damage(), comp.damage())
    u = np.abs(ref.x - ref.x0).max()
    assert np.abs(ref.x - comp.x).max() < 1e-11 * u


@pytest.mark.slow
def test_float32_agrees_to_single_precision():
    ref = _pulled_plate()
    s = _pulled_plate(precision="float32")
    ref.run(steps=600, every=600)
    s.run(steps=600, every=600)
    u = np.abs(ref.x - ref.x0).max()
    assert np.abs(ref.x - s.x).max() < 1e-5 * u
    assert abs(s.broken_bonds() - ref.broken_bonds()) <= 0.02 * ref.broken_bonds()
    np.testing.assert_array_equal(s.bonds.code, s.bonds.code[s.bonds.mirror()])   # still symmetric


def test_option_validation():
    body = scenes.block((15 * UM,) * 3, 5 * UM)
    mat = pdnet.PMB(1e27, 10 * UM, 1e-3, density=RHO)
    with pytest.raises(ValueError, match="precision"):
        pdnet.Simulation(body, mat, precision="float16")
    with pytest.raises(ValueError, match="contact"):
        pdnet.Simulation(body, mat, contact="sometimes")
    with pytest.raises(ValueError, match="dt must be"):
        pdnet.Simulation(body, mat, dt="fast")
