"""Engine runs against closed forms: E and K_IC of a homogeneous PMB plate, MTS angle, networks.

Small, fast versions of ``benchmarks/validation_fracture.py`` (whose full tables are in
docs/validation.md). Closed forms for a single layer of points (thickness t, in-plane bonds):
``E = pi c t delta^3 / 9`` and ``G0 = c s00^2 t delta^4 / 4`` (derived in that script's docstring).
"""
import math

import pytest

import pdnet
from pdnet import scenes
from pdnet import analysis as A
from pdnet.protocols import tensile_test

E_T, G_T, RHO = 257e6, 0.0242, 1250.0


def slab(delta, t, alpha=0.0):
    c = 9.0 * E_T / (math.pi * t * delta**3)
    return pdnet.PMB(c, delta, math.sqrt(4.0 * G_T / (c * t * delta**4)), alpha=alpha, density=RHO)


def test_slab_constants_match_the_layer_energy_and_ha_bobaru():
    """The slab's c, s00 against two independent references: the strain energy of a uniform
    expansion s of a fine square layer of points, summed over its bonds (continuum:
    pi c t s^2 delta^3 / 6 = E s^2 / (1 - nu) with nu = 1/3), and PMB.plane_stress (Ha & Bobaru)."""
    import numpy as np
    delta, t, s = 20e-6, 5e-6, 1e-4
    m = slab(delta, t)
    dx = delta / 40
    k = np.arange(-40, 41)
    xi = dx * np.hypot(*np.meshgrid(k, k))
    xi = xi[(xi > 0) & (xi <= delta)]
    w = 0.5 * np.sum(0.5 * m.c * s**2 * xi) * t * dx**2          # per unit volume of the point's cell
    assert w == pytest.approx(E_T * s**2 / (1 - 1 / 3), rel=0.02)
    hb = pdnet.PMB.plane_stress(E=E_T, G0=G_T, thickness=t, horizon=delta, density=RHO)
    assert m.c == pytest.approx(hb.c, rel=1e-12) and m.s00 == pytest.approx(hb.s00, rel=1e-12)


def test_intact_plate_modulus_matches_the_closed_form():
    dx, delta = 5e-6, 20e-6
    body = scenes.plate(250e-6, 250e-6, dx, dx)
    run = tensile_test(body, slab(delta, dx), speed=0.05, strip=25e-6, area=250e-6 * dx,
                         t_end=1.5e-6, safety=0.5, every=10, snapshot_every=100, volume_correction=False)
    fit = A.young_modulus(run.curve)
    # measured: -8.7 % here (a short ramp, a small plate: start-up and free-edge surface effect);
    # -1.0 % on the 500 um plate of docs/validation.md (-12 % with LAMMPS' volume factor): the
    # engine, strips and stress definition agree with pi c t delta^3 / 9 to about 10 %
    assert fit.E == pytest.approx(E_T, rel=0.12)
    assert fit.r2 > 0.99
    assert run.curve.broken_bonds[-1] == 0          # t_end is before any failure: linear only


def test_mode_one_toughness_is_close_to_lefm():
    # a/W = 0.4 and delta/a = 0.4: the coarsest 500 um benchmark plate at half size (strain rate kept)
    dx, delta, a = 5e-6, 20e-6, 50e-6
    body = scenes.plate(250e-6, 250e-6, dx, dx)
    body.cracks.append(scenes.centre_crack((250e-6, 250e-6, dx), 2 * a, 90.0))
    run = tensile_test(body, slab(delta, dx), speed=0.025, strip=25e-6, area=250e-6 * dx,
                         t_end=40e-6, safety=0.5, every=10, snapshot_every=20)
    assert run.stopped == "failure"                   # the crack ran: the peak is the failure load
    peak, _ = A.tensile_strength(run.curve)
    ratio = A.k_i_centre_crack(peak, a, 125e-6) / A.lefm_toughness(E_T, G_T)
    # measured 0.81 here; the 500 um benchmark plate at the same delta/a = 0.4 and strain rate
    # gives 0.86 and converges to 1.00 at delta/a = 0.1 (docs/validation.md). At delta/a = 0.4 the
    # nonlocal plate is below LEFM by 10-20 %: the bounds say so
    assert 0.75 < ratio < 1.0, ratio


def test_aligned_network_is_stiffer_than_random():
    # the paper's section 4.2 finding, on a small mat of equal point count
    box = (200e-6, 200e-6, 5e-6)
    mat = pdnet.PMB(0.6819e27, 30e-6, 0.00148, density=1250.0)
    E = {}
    rnd, info = scenes.random_network(box, 12, 5e-6, rng=11)
    aln, _ = scenes.aligned_network(box, n_points=info.n_points)
    for name, body in (("random", rnd), ("aligned", aln)):
        run = tensile_test(body, mat, speed=1.0, strip=25e-6, area=box[0] * box[2], t_end=1.0e-6,
                             safety=0.5, every=1, snapshot_every=50)
        E[name] = A.young_modulus(run.curve).E
    assert E["aligned"] > 1.1 * E["random"], E
