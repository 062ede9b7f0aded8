"""The MD curve -> truss bond law derivation (pdnet.fibre_law) against closed forms of a synthetic curve."""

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


def test_a_curve_above_its_elastic_line_starts_on_the_line_from_the_origin():
    e, s, top = synthetic()
    s2 = s + np.where(e <= 0.1, 5e6, 0.0)        # a stress jump at zero strain, as the MD's rate gives
    m = md_fibre_law(e, s2, E=E, G0=G0, spacing=5e-9, strain_separation=1.0)
    assert m.law.strain[1] == pytest.approx(m.meet_strain) and m.law.phi[1] == pytest.approx(m.meet_strain)
    assert 0.04 < m.meet_strain < 0.1
    with pytest.raises(ValueError, match="spacing"):
        md_fibre_law(e, s, E=E, G0=G0, spacing=-1.0, strain_separation=1.0)
