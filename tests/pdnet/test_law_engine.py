"""The explicit engine applies a tabulated bond law (pdnet.law.Tabulated) as its closed form says:
one bond between two driven points pulled, unloaded and reloaded along the stated path, broken at
the table's end; thread count does not change the result; PMB bodies carry no history."""

import numpy as np
import pytest

import pdnet
from pdnet.bonds import Bonds
from pdnet.boundary import Velocity
from pdnet.law import Tabulated
from pdnet.material import BondFamily, Families

# nodes: rise to 0.01 with slope 1, harden to 0.014 at 0.02, soften to 0 at 0.04
NODES = ((0.0, 0.01, 0.02, 0.03, 0.04), (0.0, 0.01, 0.014, 0.006, 0.0))
L, V, C = 10e-6, 1e-18, 1e20


def envelope(s):
    """The envelope by hand, segment by segment (not pdnet.law)."""
    if s <= 0.01:
        return s
    if s <= 0.02:
        return 0.01 + 0.4 * (s - 0.01)
    if s <= 0.03:
        return 0.014 - 0.8 * (s - 0.02)
    if s <= 0.04:
        return 0.006 - 0.6 * (s - 0.03)
    return 0.0


def closed_form(s, smax, unloading):
    if s >= smax:
        return envelope(s)
    if unloading == "damage":                    # back along the secant; compression along the initial slope
        return envelope(smax) * s / smax if s >= 0 else s
    return envelope(smax) - (smax - s)          # the initial slope is 1


def _bar(unloading):
    body = pdnet.Body(np.array([[0.0, 0.0, 0.0], [L, 0.0, 0.0]]), np.full(2, V), groups={"a": [0], "b": [1]})
    fams = Families((BondFamily("fibre", C, law=Tabulated(*NODES, unloading=unloading)),), density=1250.0,
                    wave_speed=1000.0)
    bonds = Bonds(np.array([0, 1, 2]), np.array([1, 0], dtype=np.uint32), np.array([1, 1], dtype=np.uint8))
    return pdnet.Simulation(body, fams, [Velocity("a", (0.0, 0.0, 0.0)), Velocity("b", (1.0, 0.0, 0.0))],
                            bonds=bonds, dt=1e-10)       # a stretch of 1e-5 per step at 1 m/s


@pytest.mark.parametrize("unloading", ["damage", "plastic"])
def test_bar_of_a_tabulated_law_loaded_unloaded_reloaded(unloading):
    sim = _bar(unloading)
    ds = 1.0 * sim.dt / L                        # stretch per step at 1 m/s
    path = [(0.025, 1.0), (-0.003, -1.0), (0.035, 1.0)]   # (target stretch, direction): into compression and back
    smax, checked = 0.0, 0
    b = sim.to_sim_order(np.array([False, True]))
    for target, sign in path:
        sim.vfix[b, 0] = sign                    # 1 m/s (kernel units um/us) out or in
        while True:
            sim.run(steps=max(1, int(0.001 / ds)))
            s = (sim.positions[1, 0] - sim.positions[0, 0]) / L - 1.0
            smax = max(smax, s)
            force = sim.reactions()[1, 0]          # the driver holds point b against the bond: F = c phi V V
            expected = C * closed_form(s, smax, unloading) * V * V
            assert force == pytest.approx(expected, rel=1e-9, abs=1e-12 * C * V * V)
            # the energy the bond would give back: phi^2 / 2 along the plastic line of slope 1, phi s / 2
            # along the damage secant (s^2 / 2 in compression), times c r0 V V
            phi = closed_form(s, smax, unloading)
            e = phi * phi / 2.0 if unloading == "plastic" else (phi * s / 2.0 if s >= 0 else s * s / 2.0)
            assert sim.strain_energy() == pytest.approx(C * L * V * V * e, rel=1e-9, abs=1e-15 * C * L * V * V)
            checked += 1
            if (s - target) * sign >= 0:
                break
    assert checked > 50
    assert sim.broken_bonds() == 0
    sim.run(steps=int(0.01 / ds))                # past the table's end (0.04): broken, no force
    assert sim.broken_bonds() == 1 and sim.reactions()[1, 0] == 0.0
    # what the broken bond took away: c r0 V V int phi ds (trapezoid of the nodes by hand)
    work = 0.5 * 0.01 * 0.01 + 0.5 * (0.01 + 0.014) * 0.01 + 0.5 * (0.014 + 0.006) * 0.01 + 0.5 * 0.006 * 0.01
    assert sim.broken_bond_energy() == pytest.approx(C * work * L * V * V, rel=1e-12, abs=0.0)


def test_pmb_families_carry_no_history_and_tabulated_ones_refuse_the_half_list():
    body = pdnet.Body(np.array([[0.0, 0.0, 0.0], [L, 0.0, 0.0]]), np.full(2, V), groups={"a": [0], "b": [1]})
    bonds = Bonds(np.array([0, 1, 2]), np.array([1, 0], dtype=np.uint32), np.array([1, 1], dtype=np.uint8))
    pmb = Families((BondFamily("fibre", C, 0.04),), density=1250.0, wave_speed=1000.0)
    assert pdnet.Simulation(body, pmb, bonds=bonds).bond_max_stretch is None
    tab = Families((BondFamily("fibre", C, law=Tabulated(*NODES)),), density=1250.0, wave_speed=1000.0)
    with pytest.raises(ValueError, match="bond_list='full'"):
        pdnet.Simulation(body, tab, bonds=bonds, bond_list="half")
    sim = pdnet.Simulation(body, tab, bonds=bonds)
    st = sim.get_state()
    assert st["smax"].shape == (2,) and st["hist"].shape == (2,)
    with pytest.raises(ValueError, match="no tabulated law"):        # a PMB body refuses a law's history
        pdnet.Simulation(body, pmb, bonds=bonds).set_state(st)
    with pytest.raises(ValueError, match="no bond history"):         # and a law body a state without one
        sim.set_state({k: v for k, v in st.items() if k not in ("smax", "sseg", "hist")})


def _softening_fibre():
    from pdnet.scenes.mats import FibreProperties, single_fibre
    e = np.linspace(0.0, 1.0, 501)
    s = np.where(e <= 0.05, 1e9 * e, np.maximum(5e7 * (1.0 - (e - 0.05) / 0.95), 0.0))
    fibre = FibreProperties(E=1e9, strength=5e7, G0=0.3)
    return single_fibre(2e-6, fibre, diameter=0.2e-6, spacing=0.025e-6, grip_width=0.06e-6, curve=(e, s, 1.0))


def _pulled(m):
    return pdnet.Simulation(m.body, m.material, [Velocity("bottom", (0, -20.0, 0)), Velocity("top", (0, 20.0, 0))],
                            bonds=m.bonds)


def test_a_tabulated_body_resumes_bitwise_from_its_state_and_its_run_file(tmp_path):
    """The bonds' history (largest stretch, its segment, the rows' flags) is in the state and in the
    run file's checkpoints: a pull into softening stopped half way and resumed in a new simulation
    ends bitwise where the pull without a stop ends (positions, largest stretches, broken bonds)."""
    from pdnet.io.hdf5 import last_checkpoint
    m = _softening_fibre()
    whole = _pulled(m)
    whole.run(steps=3000)
    assert whole.bond_max_stretch.max() > 0.05 and whole.point_order is not None
    half = _pulled(m)
    half.run(steps=1500, output=str(tmp_path / "a.h5"), every=500, checkpoint_every=1500)
    assert half.bond_max_stretch.max() > 0.0                 # some history to carry
    for st in (half.get_state(), last_checkpoint(str(tmp_path / "a.h5"))[0]):
        again = _pulled(m)
        again.set_state(st)
        again.run(steps=1500)
        np.testing.assert_array_equal(again.positions, whole.positions)
        np.testing.assert_array_equal(again.bond_max_stretch, whole.bond_max_stretch)
        assert again.broken_bonds() == whole.broken_bonds()


def test_a_fibre_of_the_tabulated_law_is_the_same_on_one_and_two_threads():
    """Positions, largest stretches and broken bonds after a pull into softening: bitwise equal."""
    import numba
    from pdnet.scenes.mats import FibreProperties, single_fibre
    e = np.linspace(0.0, 1.0, 501)
    s = np.where(e <= 0.05, 1e9 * e, np.maximum(5e7 * (1.0 - (e - 0.05) / 0.95), 0.0))
    fibre = FibreProperties(E=1e9, strength=5e7, G0=0.3)
    m = single_fibre(2e-6, fibre, diameter=0.2e-6, spacing=0.025e-6, grip_width=0.06e-6, curve=(e, s, 1.0))
    out = []
    for threads in (1, 2):
        pdnet.set_threads(min(threads, numba.config.NUMBA_NUM_THREADS))
        try:
            sim = pdnet.Simulation(m.body, m.material, [Velocity("bottom", (0, -20.0, 0)), Velocity("top", (0, 20.0, 0))],
                                   bonds=m.bonds)
            sim.run(steps=3000)
        finally:
            pdnet.set_threads(None)
        out.append((sim.positions.copy(), sim.bond_max_stretch.copy(), sim.broken_bonds()))
    assert out[0][1].max() > 0.05                     # into the softening branch
    np.testing.assert_array_equal(out[0][0], out[1][0])
    np.testing.assert_array_equal(out[0][1], out[1][1])
    assert out[0][2] == out[1][2]


def test_the_table_search_from_a_hint_finds_the_segment_bisection_finds():
    """pdnet.kernels.law_phi starts its search at a hint (the segment of the bond's largest stretch):
    from any hint, right, off by a few or out of range, the segment and phi are those of the last
    node at or below the stretch (short of the last node), the interpolation written by hand."""
    from pdnet import kernels as K
    rng = np.random.default_rng(7)
    xs = np.concatenate([[0.0], np.cumsum(rng.uniform(1e-6, 3e-3, 300))])
    ys = np.concatenate([[0.0], rng.uniform(0.0, 0.05, 300)])
    ys[1] = 0.5 * xs[1]
    n = xs.size
    checked = 0
    for t in np.concatenate([rng.uniform(0.0, xs[-1], 3000), xs[1:], [xs[-1]]]):
        lo = min(int(np.searchsorted(xs, t, side="right")) - 1, n - 2)
        expected = ys[lo] + (t - xs[lo]) / (xs[lo + 1] - xs[lo]) * (ys[lo + 1] - ys[lo])
        for hint in (0, lo, lo - 1, lo + 1, lo - 2, lo + 3, n + 5, -4, int(rng.integers(0, n))):
            phi, seg = K.law_phi(K.LAW_PLASTIC, 0, n, xs, ys, t, 0.0, hint)
            assert seg == lo and phi == expected
            checked += 1
    assert checked > 25000
    # unloading: the envelope at the largest stretch, from its segment; the hint is returned
    sm = 0.5 * xs[-1]
    lo = int(np.searchsorted(xs, sm, side="right")) - 1
    env = ys[lo] + (sm - xs[lo]) / (xs[lo + 1] - xs[lo]) * (ys[lo + 1] - ys[lo])
    for hint in (lo, 0, lo + 7):
        phi, seg = K.law_phi(K.LAW_PLASTIC, 0, n, xs, ys, 0.25 * xs[-1], sm, hint)
        assert seg == hint and phi == pytest.approx(env - 0.5 * (sm - 0.25 * xs[-1]), rel=1e-13, abs=0.0)
    # off the table: 0 past the last node (segment -1); in compression the plastic line of the first
    # slope from the largest stretch (the hint kept)
    assert K.law_phi(K.LAW_PLASTIC, 0, n, xs, ys, 1.01 * xs[-1], 0.0, 3) == (0.0, -1)
    assert K.law_phi(K.LAW_PLASTIC, 0, n, xs, ys, -1e-3, 0.0, 3) == (-0.5 * 1e-3, 3)
