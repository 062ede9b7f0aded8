"""Each shipped tensile case against values derived independently in this file.

Independent route: the LAMMPS convenience columns ``v_strain`` and ``v_fz`` (= -Pzz Lx Ly,
written by the decks, README) instead of our Pzz/Volume/Lz path; R_eff computed here with plain
numpy from the first dump frame (README: no atom crosses the x/y faces, so no periodic
treatment is needed); straight-line fits with numpy.polyfit in a fixed window stated here.
"""

import json
import math

import numpy as np
import pytest

import mdparams
from mdparams import FibreParameters, MDParamsError, analyze, analyze_run
from mdparams.lammps.dump import iter_dump


def _r_eff_plain(frame, types=None):
    x, y = frame["x"] if "x" in frame else frame["xu"], frame["y"] if "y" in frame else frame["yu"]
    keep = np.ones(len(x), bool) if types is None else np.isin(frame["type"], types)
    x, y = x[keep], y[keep]
    return 1.5 * np.hypot(x - x.mean(), y - y.mean()).mean()


def _stress_plain(dump, run, force, types=None, length=1.0):
    """force / (pi R_eff^2), R_eff computed here per frame and interpolated linearly in step."""
    frames = list(iter_dump(dump))
    steps = np.array([f.timestep for f in frames])
    r = np.array([_r_eff_plain(f, types) for f in frames]) * length
    inside = (run["Step"] >= steps[0]) & (run["Step"] <= steps[-1])
    return np.where(inside, force / (math.pi * np.interp(run["Step"], steps, r) ** 2), np.nan)


@pytest.fixture(scope="module")
def kg(md):
    out = {}
    for case in ("kg_pristine", "kg_doped"):
        d = md / case
        out[case] = analyze_run(d / "log.lammps", d / "dump.fibre.lammpstrj", types=[1])
    return out


@pytest.mark.parametrize("case", ["kg_pristine", "kg_doped"])
def test_force_and_strain_equal_lammps_columns(kg, case):
    a = kg[case]
    run = a.series.run
    assert np.allclose(a.series.strain, run["v_strain"], atol=1e-7)  # v_strain printed to ~8 digits
    assert np.allclose(a.series.force, run["v_fz"], rtol=1e-6, atol=1e-4)


@pytest.mark.parametrize("case", ["kg_pristine", "kg_doped"])
def test_modulus_against_v_fz_fit(kg, md, case):
    a = kg[case]
    run = a.series.run
    frame0 = next(iter_dump(md / case / "dump.fibre.lammpstrj"))
    r0 = _r_eff_plain(frame0, types=[1])
    assert a.poisson.R0 == pytest.approx(r0, rel=0.01)  # fit intercept vs frame 0
    # fixed window [0, 0.02]: E_ref = slope of v_fz / (pi R_eff(t)^2) against v_strain
    sig = _stress_plain(md / case / "dump.fibre.lammpstrj", run, run["v_fz"], types=[1])
    m = run["v_strain"] <= 0.02
    e_ref = np.polyfit(run["v_strain"][m], sig[m], 1)[0]
    e_fixed = mdparams.elastic.youngs_modulus(a.series.strain, a.stress, window=(0.0, 0.02)).E
    assert e_fixed == pytest.approx(e_ref, rel=1e-3)
    # the automatic window's E lies within its own uncertainty of the fixed-window reference
    p = a.parameters
    assert abs(p.E.value - e_ref) <= p.E.uncertainty
    assert p.E.unit == "epsilon/sigma^3" and p.units == "lj"
    # K from the closed form of E and nu
    assert p.K.value == pytest.approx(p.E.value / (3 * (1 - 2 * p.nu.value)))
    assert 0 < p.nu.value < 0.5


@pytest.mark.parametrize("case", ["kg_pristine", "kg_doped"])
def test_g0_against_independent_energy_balance(kg, md, case):
    a = kg[case]
    p = a.parameters
    run = a.series.run
    n = run.natoms
    lz = run["Lz"]
    # W = integral v_fz dLz (trapezoid), U = (PotEng - PotEng0) * N (norm yes: per atom)
    w = np.concatenate([[0], np.cumsum(0.5 * (run["v_fz"][1:] + run["v_fz"][:-1]) * np.diff(lz))])
    d = w - (run["PotEng"] - run["PotEng"][0]) * n
    eps = run["v_strain"]
    ei, es = p.strain_initiation.value, p.strain_separation.value

    def at(x):  # same +-0.01 strain averaging of D as documented
        m = np.abs(eps - x) <= 0.01
        return d[m].mean()

    # A_cr: R_eff from the last dump frame at or before initiation, computed here
    frames = [f for f in iter_dump(md / case / "dump.fibre.lammpstrj") if (f.box.lengths[2] - lz[0]) / lz[0] <= ei + 1e-9]
    r = _r_eff_plain(frames[-1], types=[1])
    g_ref = (at(es) - at(ei)) / (math.pi * r**2)
    assert p.G0.value == pytest.approx(g_ref, rel=0.02)  # R_eff interpolated between frames
    assert p.G0.unit == "epsilon/sigma^2"
    # fix halt stopped the run after separation: our separation is before the halt strain
    halt = {"kg_pristine": 1.20, "kg_doped": 1.28}[case]
    assert 0.5 < es < halt
    assert a.criteria["separation"]["gap"] is not None and abs(a.criteria["separation"]["gap"] - es) < 0.1


def test_doped_versus_pristine(kg):
    p, d = kg["kg_pristine"].parameters, kg["kg_doped"].parameters
    # the nanoparticle (stronger 1-2 and 2-2 attraction) delays separation and raises G0, as in
    # the paper's Table 1 (G0 365 -> 496 mJ/m^2); fix halt: 1.20 vs 1.28 (READMEs)
    assert d.strain_separation.value > p.strain_separation.value
    assert d.G0.value > p.G0.value


def test_real_units_class2(md):
    d = md / "real_class2_pe"
    a = analyze_run(d / "log.lammps", d / "dump.bundle.lammpstrj")
    p = a.parameters
    run = a.series.run
    # README: v_fz is in kcal/mol/A with 1 atm A^2 = 1.4584e-5 kcal/mol/A = 1.01325e-15 N
    f_newton = run["v_fz"] * (1.01325e-15 / 1.4584e-5)
    assert np.allclose(a.series.force, f_newton, rtol=1e-3, atol=1e-12)
    r0 = _r_eff_plain(next(iter_dump(d / "dump.bundle.lammpstrj"))) * 1e-10  # A -> m
    m = run["v_strain"] <= 0.1
    sig = _stress_plain(d / "dump.bundle.lammpstrj", run, f_newton, length=1e-10)
    e_ref_gpa = np.polyfit(run["v_strain"][m], sig[m], 1)[0] * 1e-9
    e_fixed = mdparams.elastic.youngs_modulus(a.series.strain, a.stress, window=(0.0, 0.1)).E * 1e-9
    assert e_fixed == pytest.approx(e_ref_gpa, rel=2e-3)  # v_fz's 1.4584e-5 has 5 digits
    assert abs(p.E.value - e_ref_gpa) <= p.E.uncertainty
    assert p.E.unit == "GPa" and p.R0.unit == "nm" and p.units == "real"
    # R0 is the intercept of the fit over the window; one frame fluctuates thermally by ~2 %
    assert p.R0.value == pytest.approx(r0 * 1e9, rel=0.03)
    # elastic only (README): no separation, so no G0 - and it says so
    assert p.G0.value is None and p.strain_separation.value is None
    assert any("G0 not defined" in n for n in p.details["notes"])


def test_lj_scales_convert_to_si(md):
    d = md / "kg_pristine"
    reduced = analyze(d / "log.lammps", d / "dump.fibre.lammpstrj", types=[1], window=(0.0, 0.02))
    scales = dict(sigma=0.5e-9, epsilon=4.0e-21, mass=1.0e-25)
    si = analyze(d / "log.lammps", d / "dump.fibre.lammpstrj", types=[1], window=(0.0, 0.02), lj_scales=scales)
    assert si.E.unit == "GPa" and si.G0.unit == "mJ/m^2" and si.R0.unit == "nm"
    assert si.E.value == pytest.approx(reduced.E.value * 4.0e-21 / 0.5e-9**3 * 1e-9)
    assert si.G0.value == pytest.approx(reduced.G0.value * 4.0e-21 / 0.5e-9**2 * 1e3)
    assert si.R0.value == pytest.approx(reduced.R0.value * 0.5)
    assert si.nu.value == pytest.approx(reduced.nu.value)


def test_json_round_trip_and_contract(kg, tmp_path):
    p = kg["kg_pristine"].parameters
    path = tmp_path / "fibre.json"
    p.to_json(path)
    data = json.loads(path.read_text())
    for key in ("E", "nu", "K", "G0", "R0", "strain_initiation", "strain_separation"):
        assert set(data[key]) == {"value", "unit", "uncertainty"}
    assert data["units"] == "lj"
    back = FibreParameters.from_json(path)
    assert back == p
    with pytest.raises(MDParamsError, match="lacks nu, K, G0"):
        FibreParameters.from_json('{"units": "lj", "E": {"value": 1, "unit": "GPa", "uncertainty": 0}}')


def test_axis_from_deform_and_bad_axis(md):
    d = md / "kg_pristine"
    with pytest.raises(MDParamsError, match="axis 'x' was given but fix deform in the log changes z"):
        analyze(d / "log.lammps", d / "dump.fibre.lammpstrj", axis="x")


def test_log_without_units_fails_analysis(md, tmp_path):
    d = md / "kg_pristine"
    bad = tmp_path / "log.nounits"
    bad.write_text((d / "log.lammps").read_text().replace("units           lj\n", ""))
    with pytest.raises(MDParamsError, match="log.nounits: no 'units' command"):
        analyze(bad, d / "dump.fibre.lammpstrj")
