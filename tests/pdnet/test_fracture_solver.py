"""The implicit event-driven fracture solver (pdnet.quasistatic.fracture) against closed forms.

Spring networks whose forces follow from statics and compatibility by hand: a chain of springs in
series (a bar), two bars side by side between the grips, a symmetric three-bar truss; elastic and
at each break. Then the energy balance of every event on a fibre mat, and that removing bonds at
fixed grips never raises the stored energy.
"""
import math

import numpy as np
import pytest

from pdnet.body import Body
from pdnet.bonds import Bonds
from pdnet.law import Tabulated
from pdnet.material import BondFamily, Families
from pdnet.quasistatic import fracture

V = 1e-18          # point volume [m^3]
C = 1e20           # micromodulus [N/m^6]


@pytest.fixture(scope="module")
def small_mat():
    """A 40 x 40 x 5 um random mat of 2.5 um fibres (about 800 points)."""
    from pdnet.scenes.mats import FibreProperties, fibre_mat
    f = FibreProperties(E=2.5e9, strength=55e6, G0=0.365, density=1250.0)
    return fibre_mat((40e-6, 40e-6, 5e-6), f, diameter=2.5e-6, arrangement="random2d", rng=3, grip_width=5e-6)


def network(points, pairs, families, groups):
    """A Body and its Bonds from explicit pairs (i, j, family code)."""
    points = np.asarray(points, dtype=float)
    n = len(points)
    rows = [[] for _ in range(n)]
    for i, j, code in pairs:
        rows[i].append((j, code))
        rows[j].append((i, code))
    indptr, ind, codes = [0], [], []
    for r in rows:
        for j, code in sorted(r):
            ind.append(j)
            codes.append(code)
        indptr.append(len(ind))
    bonds = Bonds(np.array(indptr, dtype=np.int64), np.array(ind, dtype=np.int32), np.array(codes, dtype=np.uint8))
    body = Body(points, np.full(n, V), groups={k: np.asarray(v) for k, v in groups.items()})
    return body, Families(tuple(families), density=1000.0, wave_speed=1000.0), bonds


def spring(c, r0):
    """The axial stiffness of one bond [N/m]: c V_i V_j / r0 (no volume factor on families)."""
    return c * V * V / r0


def test_chain_in_series_breaks_at_its_weakest_spring():
    h, n = 1e-6, 11
    s0 = np.full(n - 1, 0.01)
    s0[6] = 0.009                      # the weakest spring
    pts = [(0.0, k * h, 0.0) for k in range(n)]
    fams = [BondFamily(f"b{k}", C, s0[k]) for k in range(n - 1)]
    body, mat, bonds = network(pts, [(k, k + 1, k + 1) for k in range(n - 1)], fams,
                               {"bottom": [0], "top": [n - 1]})
    r = fracture(body, mat, bonds, area=1e-12)
    k = spring(C, h)
    L = (n - 1) * h
    # elastic: n - 1 equal springs in series, every one at the same stretch lam / L
    assert r.force[1] / r.separation[1] == pytest.approx(k / (n - 1), rel=1e-8, abs=0.0)
    # the peak: the weakest spring reaches s0 at lam = s0 L, force k h s0
    assert r.separation[1] == pytest.approx(0.009 * L, rel=1e-12)
    assert r.force.max() == pytest.approx(k * h * 0.009, rel=1e-8, abs=0.0)
    assert r.stopped == "failure" and r.broken[-1] == 1 and r.force[-1] < 1e-6 * r.force.max()
    # energies: W = 1/2 F lam; the broken spring held 1/2 k (s0 h)^2, the other nine springs' energy
    # is released when it snaps
    W = 0.5 * k * h * 0.009 * 0.009 * L
    assert r.work[-1] == pytest.approx(W, rel=1e-8, abs=0.0)
    assert r.broken_energy[-1] == pytest.approx(0.5 * k * (0.009 * h) ** 2, rel=1e-8, abs=0.0)
    assert r.released[-1] == pytest.approx(W - 0.5 * k * (0.009 * h) ** 2, rel=1e-7, abs=0.0)


def test_two_bars_side_by_side_break_in_turn():
    # bar a (stiff, weak) and bar b (soft, strong) between the grips, each two springs in series
    h = 1e-6
    pts = [(0, 0, 0), (0, h, 0), (0, 2 * h, 0), (5e-6, 0, 0), (5e-6, h, 0), (5e-6, 2 * h, 0)]
    fams = [BondFamily("a", 2 * C, 0.01), BondFamily("b", C, 0.03)]
    body, mat, bonds = network(pts, [(0, 1, 1), (1, 2, 1), (3, 4, 2), (4, 5, 2)], fams,
                               {"bottom": [0, 3], "top": [2, 5]})
    r = fracture(body, mat, bonds, area=1e-12)
    ka, kb = spring(2 * C, h) / 2, spring(C, h) / 2           # each bar: two springs in series
    # bar a breaks at lam = 0.01 * 2h with both bars loaded, then b alone to lam = 0.03 * 2h
    lam_a, lam_b = 0.02 * h, 0.06 * h
    assert r.separation[1] == pytest.approx(lam_a, rel=1e-12)
    assert r.force[1] == pytest.approx((ka + kb) * lam_a, rel=1e-8, abs=0.0)
    assert r.force[2] == pytest.approx(kb * lam_a, rel=1e-8, abs=0.0)              # a is gone: the load drop
    assert r.separation[3] == pytest.approx(lam_b, rel=1e-12)
    assert r.force[3] == pytest.approx(kb * lam_b, rel=1e-8, abs=0.0)
    # the two springs of a bar are at one stretch: they break in one event (the window)
    assert r.broken.tolist()[1:] == [0, 2, 2, 4] and r.stopped == "failure"
    assert r.energy_error < 1e-9


def test_symmetric_three_bar_truss():
    # a vertical bar from the bottom grip to node C, two inclined bars from C to the top grip at
    # +-theta from the axis: C moves along the axis only (symmetry), so the bar forces are
    # T_v = F and T_inclined = F / (2 cos theta), F = lam / (1/k_v + 1/k_V), k_V = 2 k_i cos^2 theta
    L, a = 2e-6, 1e-6
    li = math.hypot(a, L)
    cos = L / li
    pts = [(0, 0, 0), (0, L, 0), (-a, 2 * L, 0), (a, 2 * L, 0)]
    fams = [BondFamily("vertical", C, 0.02), BondFamily("inclined", C, 0.02)]
    body, mat, bonds = network(pts, [(0, 1, 1), (1, 2, 2), (1, 3, 2)], fams, {"bottom": [0], "top": [2, 3]})
    r = fracture(body, mat, bonds, area=1e-12)
    kv, ki = spring(C, L), spring(C, li)
    kV = 2 * ki * cos ** 2
    F_per_lam = 1.0 / (1.0 / kv + 1.0 / kV)
    assert r.force[1] / r.separation[1] == pytest.approx(F_per_lam, rel=1e-8, abs=0.0)
    # which bar breaks first: stretch of the vertical bar T_v/(k_v L), of the inclined T_i/(k_i li)
    s_v = F_per_lam / (kv * L)
    s_i = F_per_lam / (2 * cos) / (ki * li)
    lam1 = 0.02 / max(s_v, s_i)
    assert r.separation[1] == pytest.approx(lam1, rel=1e-8)
    assert r.force.max() == pytest.approx(F_per_lam * lam1, rel=1e-8, abs=0.0)


def test_tabulated_law_follows_its_saw_tooth():
    # one bar of a bilinear law with softening: the teeth touch the envelope at their tips
    law = Tabulated((0.0, 0.02, 0.06, 0.1), (0.0, 0.02, 0.024, 0.0))
    h = 1e-6
    body, mat, bonds = network([(0, 0, 0), (0, h, 0)], [(0, 1, 1)], [BondFamily("f", C, law=law)],
                               {"bottom": [0], "top": [1]})
    r = fracture(body, mat, bonds, area=1e-12, teeth_per_segment=4)
    k = spring(C, h)
    tips, secant = law.teeth(4)
    peaks = r.force[1::2][: tips.size]
    assert np.allclose(r.separation[1::2][: tips.size], tips * h, rtol=1e-12)
    assert np.allclose(peaks, k * h * law.force(tips), rtol=1e-8)          # on the envelope
    assert r.broken[-1] == 1 and r.changed[-1] == tips.size
    # max_teeth: the bar steps through the fewer teeth only, each tip still on the envelope
    few = fracture(body, mat, bonds, area=1e-12, teeth_per_segment=4, max_teeth=5)
    tips5, _ = law.teeth(4, max_teeth=5)
    assert tips5.size == 5 and few.changed[-1] == 5 and few.broken[-1] == 1
    assert np.allclose(few.separation[1::2][:5], tips5 * h, rtol=1e-12)
    assert np.allclose(few.force[1::2][:5], k * h * law.force(tips5), rtol=1e-8)


def test_every_event_keeps_the_energy_balance_on_a_fibre_mat(small_mat):
    r = fracture(small_mat, area=small_mat.info.box[0] * small_mat.info.box[2])
    assert r.stopped == "failure" and r.broken[-1] > 10
    # W = U + E_broken + E_released at every state, to the solves' accuracy
    assert r.energy_error < 1e-6
    # bonds removed at fixed grips never raise the stored energy: the released part grows
    assert np.all(np.diff(r.released) >= -1e-9 * r.work.max())
    # the curve: zero at zero separation, rising linearly to the first break
    E0 = r.force[1] / r.separation[1]
    assert r.force[2] / r.separation[2] <= E0 * (1 + 1e-9)


def test_results_do_not_depend_on_the_refactorisation(small_mat):
    a = fracture(small_mat, refactor_every=1, max_events=60)
    b = fracture(small_mat, refactor_every=40, max_events=60)
    assert np.array_equal(a.order, b.order)
    assert np.allclose(a.force, b.force, rtol=1e-8, atol=1e-12 * a.force.max())


def test_both_factorisations_follow_the_same_fracture(small_mat):
    """QDLDL's L D L^T and SuperLU: the same bonds in the same order, the curve to round-off (the
    solves of one matrix by two factorisations), the energy balance kept by each."""
    a = fracture(small_mat, factor="qdldl")
    b = fracture(small_mat, factor="superlu")
    assert (a.extra["factor"], b.extra["factor"]) == ("qdldl", "superlu")
    assert a.stopped == b.stopped == "failure" and a.broken[-1] > 10
    assert np.array_equal(a.order, b.order)
    assert np.allclose(a.force, b.force, rtol=1e-8, atol=1e-10 * a.force.max())
    assert a.energy_error < 1e-6 and b.energy_error < 1e-6
    assert fracture(small_mat, max_events=5).extra["factor"] == "qdldl"      # the default where installed


@pytest.mark.parametrize("kw, what", [({"axis": 3}, "axis"), ({"window": -1.0}, "window"),
                                      ({"grips": ("bottom", "nope")}, "no group 'nope'"),
                                      ({"refactor_every": 0}, "refactor_every"), ({"factor": "lu"}, "factor")])
def test_bad_arguments_name_the_keyword(small_mat, kw, what):
    with pytest.raises(ValueError, match=what):
        fracture(small_mat, **kw)


def test_sliding_grips_let_the_specimen_contract():
    # a square of four springs with a diagonal pair: clamped grips hold the lateral contraction, sliding
    # grips let it go, so the sliding specimen is softer (the clamp's constraint stiffens it)
    h = 1e-6
    pts = [(0, 0, 0), (h, 0, 0), (0, h, 0), (h, h, 0)]
    fams = [BondFamily("side", C, 0.05), BondFamily("diagonal", C, 0.05)]
    pairs = [(0, 2, 1), (1, 3, 1), (0, 3, 2), (1, 2, 2), (0, 1, 1), (2, 3, 1)]
    body, mat, bonds = network(pts, pairs, fams, {"bottom": [0, 1], "top": [2, 3]})
    clamped = fracture(body, mat, bonds, area=1e-12, max_events=1)
    sliding = fracture(body, mat, bonds, area=1e-12, max_events=1, grip="sliding")
    k_side, k_diag = spring(C, h), spring(C, math.sqrt(2) * h)
    # clamped: two sides in parallel and two diagonals whose axial share is cos^2 45 = 1/2
    assert clamped.force[1] / clamped.separation[1] == pytest.approx(2 * k_side + 2 * 0.5 * k_diag, rel=1e-8)
    assert sliding.force[1] / sliding.separation[1] < clamped.force[1] / clamped.separation[1] * (1 - 1e-3)


def test_protected_tabs_never_break():
    h, n = 1e-6, 9
    pts = [(0.0, k * h, 0.0) for k in range(n)]
    s0 = np.full(n - 1, 0.01)
    s0[0] = 0.005                      # the weakest spring is next to the bottom grip
    fams = [BondFamily(f"b{k}", C, s0[k]) for k in range(n - 1)]
    body, mat, bonds = network(pts, [(k, k + 1, k + 1) for k in range(n - 1)], fams,
                               {"bottom": [0], "top": [n - 1]})
    free = fracture(body, mat, bonds, area=1e-12)
    tabbed = fracture(body, mat, bonds, area=1e-12, protect=1.5 * h)
    assert free.order[0] == 0
    # springs 0, 1 and 6, 7 lie in the tabs: the first break is in the gauge, at the 0.01 springs
    assert tabbed.order[0] not in (0, 1, 6, 7)
    assert tabbed.separation[1] == pytest.approx(0.01 * (n - 1) * h, rel=1e-9)
    with pytest.raises(ValueError, match="protect"):
        fracture(body, mat, bonds, protect=-1.0)


def test_variable_critical_stretch_of_a_pmb_bar():
    # a PMB line of points (nearest neighbours only: horizon 1.5 h) in tension: every bond at the
    # stretch s = lam / L, each point's least stretch is s too, so s0 = s00 - alpha s and the bar
    # breaks at s = s00 / (1 + alpha)
    from pdnet.material import PMB
    h, n = 1e-6, 9
    pts = np.zeros((n, 3))
    pts[:, 1] = np.arange(n) * h
    body = Body(pts, np.full(n, V), groups={"bottom": np.array([0]), "top": np.array([n - 1])})
    pmb = PMB(C, 1.5 * h, 0.01, alpha=0.25, density=1000.0)
    r = fracture(body, pmb, area=1e-12)
    assert r.separation[1] == pytest.approx(0.01 / 1.25 * (n - 1) * h, rel=1e-9)
    assert r.force[1] == pytest.approx(C * V * V / h * h * 0.01 / 1.25, rel=1e-8, abs=0.0)


def test_a_plastic_law_is_said_to_be_followed_along_its_secant():
    from pdnet.errors import PDNetWarning
    law = Tabulated((0.0, 0.02, 0.06, 0.1), (0.0, 0.02, 0.024, 0.0), unloading="plastic")
    h = 1e-6
    body, mat, bonds = network([(0, 0, 0), (0, h, 0)], [(0, 1, 1)], [BondFamily("fibre 0", C, law=law)],
                               {"bottom": [0], "top": [1]})
    with pytest.warns(PDNetWarning, match="unload plastically"):
        fracture(body, mat, bonds, area=1e-12)


def test_adr_refuses_a_tabulated_law():
    from pdnet.quasistatic import relax
    from pdnet.solver import Simulation, Velocity
    law = Tabulated((0.0, 0.02, 0.06, 0.1), (0.0, 0.02, 0.024, 0.0))
    h = 1e-6
    body, mat, bonds = network([(0, 0, 0), (0, h, 0), (0, 2 * h, 0)], [(0, 1, 1), (1, 2, 1)],
                               [BondFamily("fibre 0", C, law=law)], {"bottom": [0], "top": [2]})
    sim = Simulation(body, mat, [Velocity("bottom", (0, -1.0, 0)), Velocity("top", (0, 1.0, 0))], bonds=bonds)
    with pytest.raises(ValueError, match="tabulated law"):
        relax(sim)


def test_the_refactorisations_do_not_depend_on_the_clock(small_mat, monkeypatch):
    """When the solver factorises again is counted in operations, not timed: a run under a clock
    that jumps at random (a busy machine) makes the same factorisations and the same curve, bitwise."""
    import pdnet.quasistatic.implicit as implicit
    a = fracture(small_mat, stop_fraction=0.2)
    rng = np.random.default_rng(0)
    clock = {"t": 0.0}

    def jumpy():
        clock["t"] += float(rng.exponential(5.0))
        return clock["t"]
    monkeypatch.setattr(implicit._time, "perf_counter", jumpy)
    b = fracture(small_mat, stop_fraction=0.2)
    monkeypatch.undo()
    assert a.factorisations == b.factorisations and a.extra["events"] == b.extra["events"]
    np.testing.assert_array_equal(a.stress, b.stress)
    np.testing.assert_array_equal(a.strain, b.strain)
    assert a.energy_error == b.energy_error


def test_the_factorisation_cost_counts_the_elimination():
    """A tridiagonal matrix factorises without fill: column j of L has 2 entries (its pivot and one
    below), row j of U 2, the last 1 each: sum_j |L_j| |U_j| = 4 (n - 1) + 1."""
    import scipy.sparse as sp
    from scipy.sparse.linalg import splu

    from pdnet.quasistatic.implicit import FACTOR_WEIGHT, _factor_cost
    n = 10
    A = sp.diags([-np.ones(n - 1), 4 * np.ones(n), -np.ones(n - 1)], [-1, 0, 1]).tocsc()
    lu = splu(A, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0, options={"SymmetricMode": True})
    assert _factor_cost(lu) == FACTOR_WEIGHT * 2 * (4 * (n - 1) + 1)


def test_the_ldl_cost_counts_the_elimination():
    """QDLDL's factor of a tridiagonal matrix has no fill: one entry below the diagonal in each
    column of L but the last, sum_j |L_j|^2 = n - 1."""
    import scipy.sparse as sp

    from pdnet.quasistatic.implicit import FACTOR_WEIGHT_LDL, _Factor
    n = 10
    A = sp.diags([-np.ones(n - 1), 4 * np.ones(n), -np.ones(n - 1)], [-1, 0, 1]).tocsc()
    f = _Factor(A, "qdldl")
    assert f.cost == FACTOR_WEIGHT_LDL * (n - 1)
    b = np.arange(2.0 * n).reshape(n, 2)
    np.testing.assert_allclose(A @ f.solve(b), b, rtol=0, atol=1e-12)          # several right-hand sides
