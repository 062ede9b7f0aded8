"""The MD -> PD bridge: the paper's Table 1 -> Table 2, and the horizon calibration."""
from __future__ import annotations

import warnings

import pytest

from pdnet import bridge
from pdnet.paper.data import FIBRE, TABLE1
from pdnet.units import from_si


def test_paper_table_2_from_table_1():
    """Table 1 (K = 1.542 / 1.503 GPa, G0 = 365 / 496 mJ/m^2), delta = 60 um ->
    Table 2 (c = 0.6819 / 0.6643 pg/(us^2 um^5), s0 = 0.00148 / 0.00175).
    s0 to the printed digits; c within 0.1 % (Table 1's K is rounded: 1.5424 GPa gives 0.6819)."""
    for case, c_paper, s0_paper in (("pristine", 0.6819, 0.00148), ("doped", 0.6643, 0.00175)):
        t = TABLE1[case]
        m = bridge.pmb_constants(K=t["K"], G0=t["G0"], horizon="60 um", density="1250 kg/m^3")
        assert from_si(m.c, "pg/(us^2 um^5)") == pytest.approx(c_paper, rel=1e-3)
        assert round(m.s00, 5) == s0_paper
    m = bridge.pmb_constants(K="1.5424 GPa", G0="365 mJ/m^2", horizon="60 um", density=1250.0)
    assert round(from_si(m.c, "pg/(us^2 um^5)"), 4) == 0.6819


def test_bond_based_poisson_ratio_warning():
    t = TABLE1["pristine"]
    with pytest.warns(UserWarning, match=r"Poisson ratio 1/4, not the MD nu = 0.22.*3K/2 = 2.\d+ GPa"):
        m = bridge.pmb_constants(E=t["E"], nu=t["nu"], G0=t["G0"], horizon="60 um", density=1250.0)
    # K = E / (3 (1 - 2 nu)) = 2.6 / 1.68 GPa
    assert m.bulk_modulus == pytest.approx(2.6e9 / 1.68, rel=1e-12)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        bridge.pmb_constants(E="2.5 GPa", nu=0.25, G0=0.3, horizon=60e-6, density=1250.0)
    with pytest.raises(ValueError, match="nu = 0.5"):
        bridge.pmb_constants(E="2.5 GPa", nu=0.5, G0=0.3, horizon=60e-6, density=1250.0)


def test_from_mdparams_result():
    from mdparams.results import FibreParameters, Quantity
    p = FibreParameters(E=Quantity(2.6, "GPa", 0.1), nu=Quantity(0.22, "1", 0.01), K=Quantity(1.5424, "GPa", 0.05),
                        G0=Quantity(365.0, "mJ/m^2", 10.0), R0=Quantity(2.7, "nm"), strain_initiation=Quantity(0.1, "1"),
                        strain_separation=Quantity(1.0, "1"), peak_stress=Quantity(60.0, "MPa"),
                        strain_at_peak=Quantity(0.1, "1"), units="real")
    with pytest.warns(UserWarning, match="Poisson ratio"):
        m = bridge.pmb_from_md(p, horizon=60e-6, density=1250.0)
    assert round(from_si(m.c, "pg/(us^2 um^5)"), 4) == 0.6819
    reduced = FibreParameters(E=Quantity(35.0, "epsilon/sigma^3"), nu=Quantity(0.3, "1"), K=Quantity(30.0, "epsilon/sigma^3"),
                              G0=Quantity(19.0, "epsilon/sigma^2"), R0=Quantity(4.6, "sigma"),
                              strain_initiation=Quantity(0.1, "1"), strain_separation=Quantity(1.0, "1"),
                              peak_stress=Quantity(1.5, "epsilon/sigma^3"), strain_at_peak=Quantity(0.1, "1"),
                              units="lj")
    with pytest.raises(ValueError, match="LJ scales"):
        bridge.pmb_from_md(reduced, horizon=60e-6, density=1250.0, warn=False)


@pytest.mark.slow
def test_calibration_finds_the_horizon_of_the_lammps_fibre():
    """Target: LAMMPS' peak force of fibre.in (546.09 nN at delta = 60 um, PERI_SEMANTICS.md) over the
    line's cross-section dx^2. The calibration, c and s0 following delta, must land within 2 % of
    60 um and a fresh PD run at its horizon must meet the target to the tolerance."""
    import numba
    numba.set_num_threads(1)       # a 100-point scene runs faster on one thread
    try:
        target = 546.09e-9 / (5e-6) ** 2
        cal = bridge.calibrate_horizon(K="1.5424 GPa", G0="365 mJ/m^2", density=1250.0, target_strength=target,
                                       bracket=("40 um", "90 um"), rtol=1e-3, fibre=FIBRE)
        assert abs(cal.horizon / 60e-6 - 1) < 0.02
        assert len(cal.trials) >= 3 and "trial" in cal.table()
        check = bridge.fibre_test(cal.material, **FIBRE)
    finally:
        numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    assert abs(check["strength"] / target - 1) < 1e-3
    s = [t["strength"] for t in sorted(cal.trials, key=lambda t: t["horizon"])]
    assert s[0] > s[-1]        # strength falls with the horizon
    with pytest.raises(ValueError, match="the target .* MPa lies above them"):
        bridge.calibrate_horizon(K=1.5424e9, G0=0.365, density=1250.0, target_strength=10 * target,
                                 bracket=(55e-6, 90e-6), fibre=FIBRE)


def test_strain_scale_maps_the_pd_peak_onto_the_md_peak():
    """The factor is applied to a PD fibre curve (the paper's fibre at Table 2's constants): the
    scaled curve's peak must sit at the MD strain at the peak, and a zero strain is refused."""
    import numba
    import numpy as np
    numba.set_num_threads(1)
    try:
        pd = bridge.fibre_test(bridge.pmb_constants(K="1.5424 GPa", G0="365 mJ/m^2", horizon="60 um",
                                                    density=1250.0), **FIBRE)
    finally:
        numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    md_strain_at_peak = 0.12
    k = bridge.strain_scale(md_strain_at_peak, pd["strain_at_peak"])
    scaled = k * pd["strain"]
    assert scaled[int(np.argmax(pd["force"]))] == pytest.approx(md_strain_at_peak, rel=1e-12)
    assert 1e-4 < pd["strain_at_peak"] < 1e-2 and k > 10       # PD fails far earlier than MD (paper 3.2)
    with pytest.raises(ValueError, match="must be > 0"):
        bridge.strain_scale(0.1, 0.0)
