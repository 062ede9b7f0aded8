"""The MD curve -> truss bond law derivation (pdnet.fibre_law) against closed forms of a synthetic curve."""

import math

import numpy as np
import pytest

from pdnet.fibre_law import md_fibre_law

E, G0 = 1e9, 0.3


def synthetic():
    """Linear E to 40 MPa at 0.04, flat to 0.1 (the peak at 0.1 by a hair), linear softening to 0 at 1.0."""
    e = np.round(np.arange(0.0, 1.0 + 1e-9, 0.002), 12)
    s = np.where(e <= 0.04, E * e, 40e6 + 1e3 * (e - 0.04))
    top = 40e6 + 1e3 * 0.06
    s = np.where(e > 0.1, top * (1.0 - (e - 0.1) / 0.9), s)
    return e, s, top


def test_rising_part_is_the_curve_and_the_softening_dissipates_G0():
    e, s, top = synthetic()
    m = md_fibre_law(e, s, E=E, G0=G0, spacing=5e-9, strain_separation=1.0)
    law = m.law
    st, ph = np.asarray(law.strain), np.asarray(law.phi)
    assert m.peak_stress == pytest.approx(top) and m.strain_at_peak == pytest.approx(0.1)
    rise = st <= 0.1
    assert np.allclose(ph[rise] * E, np.interp(st[rise], e, s), rtol=1e-12, atol=1e-3)
    # int sigma d eps_in after the peak: eps_in = eps - sigma/E, sigma linear to 0 over 0.9 strain
    J = 0.5 * top * (0.9 + top / E)
    assert m.softening_length == pytest.approx(G0 / J, rel=1e-9)
    assert not m.snapped and m.break_energy == pytest.approx(G0, rel=1e-9)
    # the table's own work to the peak and after it: h [int sigma ds + sigma_p^2/2E] = G0
    post = st >= 0.1
    w = np.sum(0.5 * (ph[post][1:] + ph[post][:-1]) * np.diff(st[post])) * E
    assert 5e-9 * (w + top**2 / (2 * E)) == pytest.approx(G0, rel=1e-9)
    assert law.unloading == "plastic" and ph[-1] == 0.0


def test_a_coarse_spacing_snaps_back_and_says_so():
    e, s, top = synthetic()
    h_limit = 2 * E * G0 / top**2                # the gap stores G0 at the peak
    m = md_fibre_law(e, s, E=E, G0=G0, spacing=1.5 * h_limit, strain_separation=1.0)
    assert m.snapped and m.break_energy > 1.4 * G0
    assert np.all(np.diff(m.law.strain) > 0)


def test_a_prestressed_md_cell_is_measured_from_its_stress_free_length():
    """The MD cell carries sigma(0) at L0 (the shipped fibre: about 9 MPa): the law's stretch is taken
    from the length where E's line through sigma(0) reaches zero, s = (1 + e)(1 + r) - 1, r = sigma(0)/E,
    and its stress is the curve's at the same MD strain."""
    e, s, top = synthetic()
    s2 = s + 5e6                                  # a pre-stress of 5 MPa at zero strain
    m = md_fibre_law(e, s2, E=E, G0=G0, spacing=5e-9, strain_separation=1.0)
    r = 5e6 / E
    assert m.rest_strain == pytest.approx(-r / (1 + r), rel=1e-12)
    assert m.law.strain[1] == pytest.approx(r, rel=1e-12) and m.law.phi[1] == pytest.approx(r, rel=1e-12)
    assert m.law.initial_slope == pytest.approx(1.0, rel=1e-12)
    rise = e <= 0.1
    s_law = (1 + e[rise]) * (1 + r) - 1
    np.testing.assert_allclose(m.law.envelope(s_law) * E, s2[rise], rtol=1e-12)
    np.testing.assert_allclose(m.md_strain(m.law_stretch(e)), e, atol=1e-15)
    assert m.strain_at_peak == pytest.approx(0.1)
    with pytest.raises(ValueError, match="spacing"):
        md_fibre_law(e, s, E=E, G0=G0, spacing=-1.0, strain_separation=1.0)


def test_the_ties_work_is_taken_from_the_strands_softening():
    """others: the strands' softening length becomes (G0 - others)/J and a break still costs G0; the
    ties' law is the rising part, broken at the peak."""
    e, s, top = synthetic()
    J = 0.5 * top * (0.9 + top / E)
    m = md_fibre_law(e, s, E=E, G0=G0, spacing=5e-9, strain_separation=1.0, others=0.1)
    assert m.softening_length == pytest.approx((G0 - 0.1) / J, rel=1e-9)
    assert m.break_energy == pytest.approx(G0, rel=1e-9)
    assert m.rising.break_stretch == pytest.approx(0.1) and m.rising.phi[-1] * E == pytest.approx(top)
    # the work of the rising law: E 0.04^2/2 + (40 MPa + top)/2 x 0.06, over E
    w = (0.5 * 0.04 * 40e6 + 0.5 * (40e6 + top) * 0.06) / E
    assert m.rising.energy(m.rising.break_stretch) == pytest.approx(w, rel=1e-9)
    with pytest.raises(ValueError, match="others"):
        md_fibre_law(e, s, E=E, G0=G0, spacing=5e-9, strain_separation=1.0, others=-1.0)


LJ = (0.5e-9, 4.0e-21, 1.66e-25)        # the README's LJ scales: sigma [m], epsilon [J], mass [kg]


@pytest.fixture(scope="module")
def md_pristine():
    """mdparams' result of the shipped pristine run, the fibre it gives and its nominal curve (SI)."""
    import mdparams
    from pdnet.fibre_law import md_curve_si
    from pdnet.scenes.mats import FibreProperties
    from tests.conftest import shared_path
    md = shared_path("md", "kg_pristine")
    p = mdparams.analyze(str(md / "log.lammps"), str(md / "dump.fibre.lammpstrj"), types=[1], lj_scales=LJ)
    return p, FibreProperties.from_md(p), md_curve_si(p)


def test_the_fibre_from_md_carries_mdparams_E_peak_and_G0_in_si(md_pristine):
    """FibreProperties.from_md: E, the peak stress and G0 of mdparams' result, converted to SI by the
    LJ scales (mdparams reports them in GPa and mJ/m^2 there)."""
    p, fibre, _ = md_pristine
    assert (p.E.unit, p.peak_stress.unit, p.G0.unit) == ("GPa", "GPa", "mJ/m^2")
    assert fibre.E == pytest.approx(p.E.value * 1e9, rel=1e-12)
    assert fibre.strength == pytest.approx(p.peak_stress.value * 1e9, rel=1e-12)
    assert fibre.G0 == pytest.approx(p.G0.value * 1e-3, rel=1e-12)


def test_one_free_fibre_pulled_quasi_statically_follows_the_shipped_md_curve(md_pristine):
    """The issue's check: the truss of one free fibre on the MD law, pulled by the quasi-static solver,
    against mdparams' nominal curve of kg_pristine (the independent reference): RMS error up to the
    peak within 3 % of the MD peak, the peak within 1 %, the strain at the peak within 2 % (the
    fibre's strain mapped to the MD's L0 by the law's rest length)."""
    import warnings
    from pdnet.quasistatic import fracture
    from pdnet.scenes.mats import single_fibre
    p, fibre, (e, s, _) = md_pristine
    d = 0.2e-6
    h = d / 8
    m = single_fibre(4 * d, fibre, diameter=d, spacing=h, grip_width=2.5 * h,
                     curve=(e, s, float(p.strain_separation.value)))
    law = m.lattice.law
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")           # plastic laws followed along their secant (before the peak: none unloads)
        run = fracture(m, area=m.lattice.area, grip="sliding", max_strain=1.2 * law.law_stretch(law.strain_at_peak))
    em = law.md_strain(run.strain)
    k = int(np.argmax(run.stress))
    kp = int(np.argmax(s[e <= float(p.strain_separation.value)]))
    ep, sp = e[kp], s[kp]
    assert run.stress[k] / sp - 1 == pytest.approx(0.0, abs=0.01)
    assert em[k] / ep - 1 == pytest.approx(0.0, abs=0.02)
    upto = e <= min(ep, em[k])
    pd = np.interp(e[upto], em[:k + 1], run.stress[:k + 1])
    assert math.sqrt(float(np.mean((pd - s[upto]) ** 2))) / sp < 0.03
    assert upto.sum() > 30                        # the whole rising curve, not a few points


def test_the_fibre_law_of_the_pipeline_is_md_where_an_md_curve_is_given(tmp_path, md_pristine):
    """pdnet paper --fibre-law: md by default with the MD runs, linear with Table 1 alone; md without
    a curve, or with the point-cloud model, refused naming the keyword (Python) or the flag (CLI)."""
    import json
    import subprocess
    import sys
    from pdnet.fibre_law import choose_fibre_law, mat_curve
    from pdnet.paper.pipeline import Pipeline, PipelineError
    from tests.conftest import REPO, shared_path
    assert choose_fibre_law(None, True) == "md" and choose_fibre_law(None, False) == "linear"
    assert choose_fibre_law("linear", True) == "linear"
    with pytest.raises(ValueError, match="fibre_law must be one of md, linear"):
        choose_fibre_law("plastic", True)
    with pytest.raises(PipelineError, match="fibre_law 'md' needs the MD fibre's stress-strain curve"):
        Pipeline(tmp_path / "a", fibre_law="md", log=lambda s: None)
    with pytest.raises(PipelineError, match="fibre_law belongs to model='fibres'"):
        Pipeline(tmp_path / "b", model="paper", fibre_law="linear", log=lambda s: None)
    assert Pipeline(tmp_path / "c", log=lambda s: None).fibre_law == "linear"
    md = {"pristine": str(shared_path("md", "kg_pristine")), "doped": str(shared_path("md", "kg_doped"))}
    assert Pipeline(tmp_path / "d", md=md, log=lambda s: None).fibre_law == "md"
    env = {"PYTHONPATH": str(REPO), "PATH": "/usr/bin:/bin"}
    out = subprocess.run([sys.executable, "-m", "pdnet.cli", "paper", "-o", str(tmp_path / "e"), "--fibre-law", "md"],
                         capture_output=True, text=True, env=env)
    assert out.returncode == 2 and "--fibre-law md needs the MD fibre's stress-strain curve" in out.stderr
    assert len(out.stderr.strip().splitlines()) == 1
    # the curve the mats get: mdparams' nominal curve of the parameters stage's record, to separation
    p, fibre, (e, s, _) = md_pristine
    assert mat_curve(json.loads(p.to_json()), "linear") is None
    ce, cs, sep = mat_curve(json.loads(p.to_json()), "md")
    np.testing.assert_array_equal(ce, e)
    np.testing.assert_array_equal(cs, s)
    assert sep == p.strain_separation.value


@pytest.mark.slow
def test_a_mat_of_md_fibres_runs_through_the_pipelines_case(tmp_path, md_pristine):
    """run_case with the MD curve: the mat's fibres carry the MD law, the run goes to 3 x the law's
    peak strain, and the row says which law."""
    import json
    from pdnet.fibre_law import mat_curve
    from pdnet.paper.fibres import Geometry, run_case
    p, fibre, _ = md_pristine
    curve = mat_curve(json.loads(p.to_json()), "md")
    row = run_case("random", fibre, "intact", label="pristine", geometry=Geometry(0.1), diameter=4e-6,
                   out=str(tmp_path), log=lambda s: None, curve=curve)
    assert row["fibre_law"] == "md"
    r = curve[1][0] / fibre.E                    # the MD cell's pre-stress over E: the law's rest length
    e_peak = curve[0][int(np.argmax(curve[1]))]
    assert row["max_strain"] == pytest.approx(3 * ((1 + e_peak) * (1 + r) - 1), rel=1e-9)


def test_the_fibre_law_is_in_the_networks_inputs_the_command_and_the_mats_text(tmp_path):
    """The fibre model's networks stage depends on the law (its cache key), the reproduce command
    names it where it is not the default, and the report's mats text says which law the fibres follow."""
    from pdnet.paper.fibre_report import arrangement_text
    from pdnet.paper.pipeline import Pipeline
    from tests.conftest import shared_path
    md = {"pristine": str(shared_path("md", "kg_pristine")), "doped": str(shared_path("md", "kg_doped"))}
    lj = (0.5e-9, 4.0e-21, 1.66e-25)
    table1 = Pipeline(tmp_path / "t", log=lambda s: None)
    by_md = Pipeline(tmp_path / "m", md=md, lj_scales=lj, log=lambda s: None)
    linear = Pipeline(tmp_path / "l", md=md, lj_scales=lj, fibre_law="linear", log=lambda s: None)
    assert (table1.fibre_law, by_md.fibre_law, linear.fibre_law) == ("linear", "md", "linear")
    assert "fibre_law" not in table1.impl.inputs("networks")         # Table 1's key as before the law existed
    assert by_md.impl.inputs("networks")["fibre_law"] == "md"
    assert "fibre_law" not in linear.impl.inputs("networks")
    assert by_md.impl.inputs("networks") != linear.impl.inputs("networks")
    assert "--fibre-law" not in table1.command() and "--fibre-law" not in by_md.command()
    assert "--fibre-law linear" in linear.command()
    dyn = Pipeline(tmp_path / "d", md=md, lj_scales=lj, loading="dynamic", log=lambda s: None)
    assert dyn.impl.inputs("networks")["fibre_law"] == "md"
    assert "fibre law `md`" in arrangement_text({"fibre_law": "md"})
    assert "fibre law `linear`" in arrangement_text({"fibre_law": "linear"})
    assert "fibre law `linear`" in arrangement_text({})               # older reports: the linear law


@pytest.mark.slow
def test_a_quasi_static_mat_of_md_fibres_is_a_bundle_of_md_fibres(md_pristine):
    """The quasi-static case of pdnet paper with the MD law: an aligned grid (spread 0, fibres that never
    touch) is a bundle of parallel fibres, so its initial modulus is phi E_f and its peak phi times the
    MD curve's peak (nominal); the solver follows the plastic law along its secants and says so."""
    import json
    import warnings
    from dataclasses import asdict
    from pdnet.fibre_law import mat_curve
    from pdnet.paper.fracture_cases import run_fracture_case, tasks
    p, fibre, (e, s, _) = md_pristine
    curve = mat_curve(json.loads(p.to_json()), "md")
    task = tasks(fibres={"pristine": asdict(fibre)}, scale=0.1, diameter=4e-6, phi=0.2, seeds=[1],
                 arrangement="random2d", spread=0.0, stop_fraction=0.5, curves={"pristine": curve})[0]
    assert task["orientation"] == "aligned" and task["run"] == "intact" and task["curve"] is not None
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        row = run_fracture_case(task)
    assert any("unload plastically" in str(x.message) and "secant" in str(x.message) for x in w)
    assert row["fibre_law"] == "md"
    assert row["E"] == pytest.approx(row["phi"] * fibre.E, rel=0.01)
    peak = float(s[e <= p.strain_separation.value].max())
    assert row["peak_stress"] == pytest.approx(row["phi"] * peak, rel=0.03)


def test_the_strain_energy_of_md_fibres_is_what_their_bonds_give_back(md_pristine):
    """Simulation.strain_energy of a fibre of the MD law (strands tabulated, plastic; ties brittle)
    loaded past the law's first segment and partly unloaded, against the energy of each bond's
    unloading path summed by hand: phi^2 / (2 k0) from the plastic line, phi = env(s_max) - k0
    (s_max - s) below the largest stretch; s^2 / 2 for a brittle bond; times c nu r0 V_i V_j / 2 per
    directed copy (nu the volume factor of LAMMPS' line, as the force)."""
    import pdnet
    from pdnet.law import Tabulated
    from pdnet.scenes.mats import single_fibre
    from pdnet.units import KERNEL_UNITS as KU
    p, fibre, (e, s, _) = md_pristine
    d = 0.2e-6
    m = single_fibre(4 * d, fibre, diameter=d, spacing=d / 8, grip_width=2.5 * d / 8,
                     curve=(e, s, float(p.strain_separation.value)))
    sim = pdnet.Simulation(m.body, m.material, [], bonds=m.bonds)
    axis = int(np.argmax(np.ptp(sim.x0, axis=0)))
    x0 = sim.x0.copy()
    t = (x0[:, axis] - x0[:, axis].min()) / np.ptp(x0[:, axis])
    # the local stretch 0.02-0.06 along the fibre (past the law's first node, 0.0077, below its peak), then
    # unloaded to 0.008-0.024: every strand bond on its plastic line
    for strain in (0.02 * (1.0 + t), 0.008 * (1.0 + t)):
        x = x0.copy()
        x[:, axis] = x0[:, axis].min() + (x0[:, axis] - x0[:, axis].min()) * (1.0 + strain)
        sim.x[:] = x
        sim.v[:] = 0.0
        sim.run(steps=1)                     # one force pass: the largest stretches kept
    smax = sim.bond_max_stretch
    laws = m.material.laws()
    family = sim.bond_table.family if sim.bond_table is not None else np.arange(len(laws))
    law_of = {r: laws[int(f)] for r, f in enumerate(family) if f > 0 and isinstance(laws[int(f)], Tabulated)}
    assert law_of and {law.unloading for law in law_of.values()} == {"plastic"}
    assert sim.broken_bonds() == 0
    assert np.any(smax > min(law.strain[1] for law in law_of.values()))   # some bonds past their first segment
    b = sim.bonds
    i = b.rows().astype(np.int64)
    j = b.indices.astype(np.int64)
    on = b.code != 0
    code = b.code.astype(np.int64)
    r0 = np.linalg.norm(sim.x0[j] - sim.x0[i], axis=1)
    st = np.linalg.norm(sim.x[j] - sim.x[i], axis=1) / r0 - 1.0
    en = 0.5 * st * st
    assert any(isinstance(law, Tabulated) for law in m.material.laws())
    for r in np.unique(code[on & np.isin(code, list(law_of))]):
        nodes, phis = np.asarray(law_of[r].strain), np.asarray(law_of[r].phi)
        k0 = phis[1] / nodes[1]
        sel = on & (code == r)
        sm = smax[sel]
        env = np.interp(sm, nodes, phis)
        phi = np.where(st[sel] >= sm, np.interp(st[sel], nodes, phis), env - k0 * (sm - st[sel]))
        en[sel] = phi * phi / (2.0 * k0)
    half = sim.half_lc
    nu = (np.where(np.abs(r0 - sim.horizon) <= half, (sim.horizon + half - r0) / (2.0 * half), 1.0) if half > 0
          else np.ones_like(r0))          # (a lattice without LAMMPS' edge correction: nu = 1)
    expected = float(np.sum(np.where(on, 0.5 * sim.ctab[code] * nu * r0 * sim.vol[i] * sim.vol[j] * en, 0.0)))
    assert sim.strain_energy() == pytest.approx(expected * KU.energy, rel=1e-9, abs=0.0)   # (J of a 0.8 um fibre: ~1e-15)
