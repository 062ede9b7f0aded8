"""The half bond list (each bond once, slab-coloured reduction) against the full list of pdnet.kernels.

Reference: :func:`pdnet.kernels.bond_forces`, which evaluates every bond from both ends with its
own loop; the half list must give the same forces to round-off, the same new critical stretch and
break the same bonds, and be bitwise the same on 1 and 2 threads.
"""
from __future__ import annotations

import numba
import numpy as np
import pytest

import pdnet
from pdnet import kernels as K
from pdnet import scenes
from pdnet.halfbonds import half_bond_forces, half_bonds
from pdnet.scenes.mats import FibreProperties, fibre_mat

UM = 1e-6


def _plate():
    """The plate of benchmarks/throughput.py, smaller: 150 x 150 x 5 um, delta = 15 um, band crack."""
    body = scenes.plate(150 * UM, 150 * UM, 5 * UM, 5 * UM)
    body.cracks.append(pdnet.BandCrack((75 * UM, 75 * UM), 30 * UM))
    scenes.add_strips(body, 1, 15 * UM)
    mat = pdnet.PMB(0.6819e27, 15 * UM, 0.00148, alpha=0.25, density=1250.0)
    return pdnet.Simulation(body, mat, [pdnet.Velocity("bottom", (0, -1.0, 0)), pdnet.Velocity("top", (0, 1.0, 0))],
                            dt=1e-9)


def _mat():
    m = fibre_mat((30e-6, 30e-6, 5e-6), FibreProperties(E=1.14e9, strength=55e6, G0=0.304), diameter=2e-6,
                  arrangement="random2d", rng=5, grip_width=3e-6)
    return pdnet.Simulation(m.body, m.material, [pdnet.Velocity("bottom", (0, -1.0, 0)),
                                                 pdnet.Velocity("top", (0, 1.0, 0))], bonds=m.bonds, dt=1e-10)


SCENES = {"plate": _plate, "mat": _mat}


def _stretched(sim, strain, seed=0):
    """x0 stretched along y by ``strain``, with a random jitter of 0.2 strain x spacing (breaks some bonds)."""
    rng = np.random.default_rng(seed)
    x = sim.x0.copy()
    x[:, 1] *= 1.0 + strain
    spacing = np.cbrt(np.median(sim.vol))
    return x + rng.normal(0.0, 0.2 * strain * spacing, x.shape)


def _full(sim, x, s0, code):
    n = x.shape[0]
    f = np.zeros((n, 3))
    s0_new = np.empty(n)
    nb = K.bond_forces(x, sim.x0, sim.vol, sim.bonds.indptr, sim.bonds.indices, code, sim.ctab, sim.stab, s0,
                       s0_new, f, sim.horizon, sim.half_lc, sim.s00, sim.alpha, np.zeros(n, np.uint8),
                       track_min=sim.alpha != 0.0)
    return f, s0_new, nb


def _half(sim, x, s0, half):
    n = x.shape[0]
    f = np.zeros((n, 3))
    s0_new = np.empty(n)
    nb = half_bond_forces(x, sim.x0, sim.vol, half, sim.ctab, sim.stab, s0, s0_new, f, sim.horizon, sim.half_lc,
                          sim.s00, sim.alpha, np.zeros(n, np.uint8))
    return f, s0_new, nb


def test_half_list_holds_each_bond_once_within_neighbouring_slabs():
    sim = _plate()
    half = half_bonds(sim.bonds, sim.x0)
    assert 2 * half.n_bonds == sim.bonds.n_directed
    rows = np.repeat(np.arange(sim.body.n), np.diff(half.indptr))
    pairs = np.sort(np.stack([rows, half.indices], axis=1), axis=1)
    assert np.unique(pairs, axis=0).shape[0] == half.n_bonds           # no bond twice
    slab = np.empty(sim.body.n, np.int64)
    for s in range(half.n_slabs):
        slab[half.slab_points[half.slab_ptr[s]:half.slab_ptr[s + 1]]] = s
    d = slab[half.indices] - slab[rows]
    assert half.n_slabs >= 4 and d.min() >= 0 and d.max() <= 1         # a row writes its slab and the next
    with pytest.raises(ValueError, match="width"):
        half_bonds(sim.bonds, sim.x0, width=0.5 * sim.horizon)


@pytest.mark.parametrize("scene", sorted(SCENES))
def test_forces_breaks_and_s0_equal_the_full_list(scene):
    sim = SCENES[scene]()
    strain = 1.05 * (sim.s00 if np.isfinite(sim.s00) else float(sim.stab[1:].min()))
    x = _stretched(sim, strain)
    half = half_bonds(sim.bonds, sim.x0)
    code = sim.bonds.code.copy()
    s0 = np.full(sim.body.n, np.inf)
    for call in range(3):          # the first call sets s0 (variable s0), the later ones break bonds
        f_ref, s0_ref, nb_ref = _full(sim, x, s0, code)
        f, s0_new, nb = _half(sim, x, s0, half)
        scale = np.abs(f_ref).max()
        assert scale > 0
        np.testing.assert_allclose(f, f_ref, rtol=0, atol=1e-12 * scale)
        np.testing.assert_allclose(s0_new, s0_ref, rtol=1e-13)
        assert 2 * nb == nb_ref
        mine = sim.bonds.copy()
        half.write_codes(mine)
        np.testing.assert_array_equal(mine.code, code)
        s0 = s0_ref
        x = x + 0.3 * (x - sim.x0)           # stretch further: more bonds break on the next call
    assert np.count_nonzero(code == 0) > 0.01 * code.size       # bonds did break


def _verlet(sim, half, steps):
    """Velocity Verlet with the half-list force (the step order of pdnet.Simulation, no contact)."""
    x, v = sim.x0.copy(), sim.v.copy()
    n = x.shape[0]
    s0_scale = sim.s00 if np.isfinite(sim.s00) else float(sim.stab[1:].min())
    # the two halves part at a speed that stretches the bonds across the middle to 3 s0 within the run
    speed = 1.5 * s0_scale * sim.horizon / (steps * sim.dt_kernel)
    v[:, 1] = np.where(sim.x0[:, 1] > sim.x0[:, 1].mean(), speed, -speed)
    f = np.zeros((n, 3))
    s0, s0_new = np.full(n, np.inf), np.empty(n)
    bad = np.zeros(n, np.uint8)
    dt = sim.dt_kernel
    for _ in range(steps):
        K.half_kick_drift(x, v, f, sim.rho, dt, sim.fixed, sim.vfix)
        f[:] = 0.0
        half_bond_forces(x, sim.x0, sim.vol, half, sim.ctab, sim.stab, s0, s0_new, f, sim.horizon, sim.half_lc,
                         sim.s00, sim.alpha, bad)
        s0, s0_new = s0_new, s0
        K.half_kick(v, f, sim.rho, dt, sim.fixed, sim.vfix, np.inf, bad)
    return x, v, f, half.code.copy()


@pytest.mark.parametrize("scene", sorted(SCENES))
def test_one_and_two_threads_bitwise_equal(scene):
    if numba.config.NUMBA_NUM_THREADS < 2:
        pytest.skip("needs 2 Numba threads")
    sim = SCENES[scene]()
    out = []
    for threads in (1, 2):
        numba.set_num_threads(threads)
        try:
            out.append(_verlet(sim, half_bonds(sim.bonds, sim.x0), 40))
        finally:
            numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    assert np.count_nonzero(out[0][3] == 0) > 0         # bonds broke on the way
    for a, b in zip(out[0], out[1]):
        np.testing.assert_array_equal(a, b)


def _pulled_plate(bond_list, **kw):
    """A cracked plate pulled apart until its crack runs (the strips at +-20 m/s)."""
    body = scenes.plate(150 * UM, 150 * UM, 5 * UM, 5 * UM)
    body.cracks.append(pdnet.BandCrack((75 * UM, 75 * UM), 30 * UM))
    scenes.add_strips(body, 1, 15 * UM)
    mat = pdnet.PMB(0.6819e27 * 16, 15 * UM, 0.00148, alpha=0.25, density=1250.0)
    v0 = scenes.linear_profile(body, 1, 20.0, 15 * UM)
    return pdnet.Simulation(body, mat, [pdnet.Velocity("bottom", (0, -20.0, 0)), pdnet.Velocity("top", (0, 20.0, 0))],
                            initial_velocity=v0, bond_list=bond_list, **kw)


def test_simulation_with_the_half_list_runs_the_full_lists_physics():
    """Simulation(bond_list="half") against the default full list: the same bonds break, positions agree
    to 1e-12 of the largest displacement, the kinetic energy series to 1e-10."""
    full, half = _pulled_plate("full"), _pulled_plate("half")
    rf = full.run(steps=400, every=50)
    rh = half.run(steps=400, every=50)
    assert full.broken_bonds() > 1000
    assert half.broken_bonds() == full.broken_bonds()
    np.testing.assert_array_equal(half.damage(), full.damage())
    u = np.abs(full.displacements).max()
    assert np.abs(half.positions - full.positions).max() < 1e-12 * u
    np.testing.assert_allclose(rh.series["kinetic_energy"], rf.series["kinetic_energy"], rtol=1e-10)


def test_half_list_simulation_resumes_bitwise_and_is_thread_independent():
    """A half-list run stopped, its state taken and restored into a new simulation, continues bit for
    bit as the run that was not stopped; on 2 threads it is bitwise the 1-thread run."""
    ref = _pulled_plate("half")
    ref.run(steps=300, every=50)
    a = _pulled_plate("half")
    a.run(steps=150, every=50)
    b = _pulled_plate("half")
    b.set_state(a.get_state())
    b.run(steps=150, every=50)
    np.testing.assert_array_equal(b.positions, ref.positions)
    np.testing.assert_array_equal(b.damage(), ref.damage())
    if numba.config.NUMBA_NUM_THREADS >= 2:
        numba.set_num_threads(1)
        try:
            one = _pulled_plate("half")
            one.run(steps=300, every=50)
        finally:
            numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
        np.testing.assert_array_equal(one.positions, ref.positions)


def test_half_list_refuses_what_it_does_not_run():
    with pytest.raises(ValueError, match="bond_list='half'"):
        _pulled_plate("half", compact=True)
    with pytest.raises(ValueError, match="bond_list='half'"):
        _pulled_plate("half", precision="float32")


def _pushed_plate(bond_list, **kw):
    """The cracked plate of _pulled_plate pushed together (strips at -+40 m/s) at a quarter of the
    Silling-Askari bound (the contact force is not in the bound; at 0.8 of it the crushing plate
    blows up): its crack faces and its compressed bonds come within contact distance."""
    body = scenes.plate(150 * UM, 150 * UM, 5 * UM, 5 * UM)
    body.cracks.append(pdnet.BandCrack((75 * UM, 75 * UM), 30 * UM))
    scenes.add_strips(body, 1, 15 * UM)
    mat = pdnet.PMB(0.6819e27 * 16, 15 * UM, 0.00148, alpha=0.25, density=1250.0)
    v0 = scenes.linear_profile(body, 1, -40.0, 15 * UM)
    return pdnet.Simulation(body, mat, [pdnet.Velocity("bottom", (0, 40.0, 0)), pdnet.Velocity("top", (0, -40.0, 0))],
                            initial_velocity=v0, bond_list=bond_list, safety=0.25, **kw)


@pytest.mark.parametrize("kw", [{"compat": "lammps"}, {"contact": True}, {"contact": "auto"}])
def test_half_list_with_contact_runs_the_full_lists_physics(kw):
    """The half list with the contact force (its own rebuild of the contact list and the check of
    contact="auto", as the fused loop's) against the full list: over 50 steps of a crushed plate,
    where the contact force moves the points by half the largest displacement, the same bonds break
    and the positions agree to 1e-13 of the largest displacement."""
    full, half, bare = _pushed_plate("full", **kw), _pushed_plate("half", **kw), _pushed_plate("full")
    for sim in (full, half, bare):
        sim.run(steps=50, every=10)
    assert half.bond_list == "half" and full.contact and half.contact
    u = np.abs(full.displacements).max()
    assert np.abs(bare.positions - full.positions).max() > 0.3 * u          # the contact force acts
    assert full.broken_bonds() > 100 and half.broken_bonds() == full.broken_bonds()
    np.testing.assert_array_equal(half.damage(), full.damage())
    assert np.abs(half.positions - full.positions).max() < 1e-13 * u