"""pdnet.analysis on closed forms and synthetic data (no simulation runs)."""
import math

import numpy as np
import pytest

from pdnet import analysis as A
from pdnet.body import SegmentCrack
from pdnet.paper.table import PAPER, CASES


# ---------------------------------------------------------------- fracture mechanics
def test_tada_factor_limits_and_the_paper_geometry():
    assert A.tada_factor(0.0) == 1.0
    # Eq. 24 at a/W = 0.4, written out: sqrt(sec(0.2 pi)) (1 - 0.025 * 0.16 + 0.06 * 0.0256)
    assert A.tada_factor(0.4) == pytest.approx(math.sqrt(1 / math.cos(0.2 * math.pi)) * 0.997536, rel=1e-12)
    assert A.tada_factor(0.9) > A.tada_factor(0.4) > 1.0
    with pytest.raises(ValueError, match="a_over_W"):
        A.tada_factor(1.0)


@pytest.mark.parametrize("case", CASES)
def test_eq24_reproduces_the_papers_K_IC_from_its_strength(case):
    # The paper's Table 2 is self-consistent with Eq. 24 (2a = 200 um, W = 250 um) applied to its
    # tensile-strength column: K_IC = K_I(strength). An independent check of our Eq. 24.
    p = PAPER[case]
    assert A.k_i_centre_crack(p["strength"], 100e-6, 250e-6) == pytest.approx(p["K_IC"], rel=2e-3)


def test_mixed_mode_factors_closed_forms_and_the_papers_values():
    fi, fii = A.mixed_mode_factors(60.0, 0.0, correction="none")
    assert fi == pytest.approx(0.75) and fii == pytest.approx(math.sqrt(3) / 4)
    assert A.mixed_mode_factors(90.0, 0.0, correction="none") == pytest.approx((1.0, 0.0), abs=1e-15)
    # Tada's factor on both: -1.6 % and +6.8 % from the paper's 0.8456 and 0.4497 (documented)
    fi, fii = A.mixed_mode_factors(60.0, 0.4)
    assert fi / 0.8456 - 1 == pytest.approx(-0.0163, abs=1e-3)
    assert fii / 0.4497 - 1 == pytest.approx(0.0678, abs=1e-3)
    fi, fii = A.mixed_mode_factors(60.0, 0.4, correction="projected")
    assert fi / 0.8456 - 1 == pytest.approx(-0.0431, abs=1e-3)
    assert fii / 0.4497 - 1 == pytest.approx(0.0390, abs=1e-3)
    assert A.mixed_mode_factors(60.0, 0.4, F_I=0.8456, F_II=0.4497) == (0.8456, 0.4497)
    with pytest.raises(ValueError, match="beta_deg"):
        A.mixed_mode_factors(0.0)
    with pytest.raises(ValueError, match="correction"):
        A.mixed_mode_factors(60.0, 0.4, correction="bogus")


def test_k_iic_satisfies_the_elliptical_criterion():
    a, kic, sig = 100e-6, 0.09e6, 3.0e6
    fi, fii = 0.8456, 0.4497
    kiic = A.k_iic_elliptical(sig, a, kic, fi, fii)
    ki, kii = fi * sig * math.sqrt(math.pi * a), fii * sig * math.sqrt(math.pi * a)
    assert (ki / kic) ** 2 + (kii / kiic) ** 2 == pytest.approx(1.0, rel=1e-12)
    with pytest.raises(ValueError, match="K_IC"):
        A.k_iic_elliptical(10e6, a, kic, fi, fii)          # K_I above K_IC: no solution


def test_mts_angle_known_values_and_maximum():
    assert A.mts_angle(1.0, 0.0) == 0.0
    # pure mode II: theta_0 = -2 atan(1/sqrt 2) = -70.53 deg (Erdogan & Sih)
    assert A.mts_angle(0.0, 1.0) == pytest.approx(-math.degrees(2 * math.atan(1 / math.sqrt(2))), rel=1e-12)
    assert A.mts_angle_for_crack(60.0) == pytest.approx(-43.2, abs=0.05)
    # it maximises the tangential stress sigma_tt ~ cos(t/2) [K_I cos^2(t/2) - 3/2 K_II sin t]
    for ki, kii in ((0.75, 0.433), (0.8456, 0.4497), (0.3, 1.0)):
        t = np.radians(np.linspace(-89.9, 89.9, 179801))
        stt = np.cos(t / 2) * (ki * np.cos(t / 2) ** 2 - 1.5 * kii * np.sin(t))
        assert A.mts_angle(ki, kii) == pytest.approx(np.degrees(t[np.argmax(stt)]), abs=2e-3)


def test_lefm_toughness():
    assert A.lefm_toughness(4.0, 9.0) == 6.0
    assert A.lefm_toughness(3.0, 4.0, nu=0.5, plane="strain") == pytest.approx(4.0)
    with pytest.raises(ValueError, match="nu"):
        A.lefm_toughness(1.0, 1.0, plane="strain")


# ---------------------------------------------------------------- stress-strain
def _series(strain, stress, area=2.5e-9, gauge=400e-6, speed=1.0):
    t = strain * gauge / (2 * speed)
    f = stress * area
    r = np.zeros((t.size, 2, 3))
    r[:, 0, 1] = -f          # the bottom driver pulls in -y
    r[:, 1, 1] = f
    return {"time": t, "reaction": r, "broken_bonds": np.zeros(t.size, np.int64)}


def _synthetic(E=400e6, peak_strain=0.01, n=200, noise=0.0, seed=0):
    e = np.linspace(0, 2 * peak_strain, n)
    s = np.where(e <= 0.7 * peak_strain, E * e,
                 E * 0.7 * peak_strain + E * (e - 0.7 * peak_strain) * np.exp(-(e - 0.7 * peak_strain) / (0.1 * peak_strain)))
    s = np.where(e > peak_strain, s[np.argmin(np.abs(e - peak_strain))] * np.exp(-(e - peak_strain) / (0.2 * peak_strain)), s)
    return e, s + noise * E * peak_strain * np.random.default_rng(seed).standard_normal(n)


def test_stress_strain_from_reactions():
    e, s = _synthetic()
    c = A.stress_strain(_series(e, s), area=2.5e-9, gauge_length=400e-6, speed=1.0)
    assert np.allclose(c.strain, e) and np.allclose(c.stress, s)
    with pytest.raises(ValueError, match="area"):
        A.stress_strain(_series(e, s), area=0.0, gauge_length=400e-6, speed=1.0)


def test_young_modulus_automatic_window_and_overrides():
    e, s = _synthetic(E=400e6, noise=0.002)
    c = A.stress_strain(_series(e, s), area=2.5e-9, gauge_length=400e-6, speed=1.0)
    fit = A.young_modulus(c, method="peak-fraction")
    assert fit.E == pytest.approx(400e6, rel=0.01)
    assert "10%" in fit.criterion and fit.r2 > 0.99
    peak = A.tensile_strength(c)[0]
    assert fit.strain_range[1] * 400e6 <= 0.5 * peak * 1.02
    # a window reaching into the softening part gives a lower, wrong slope: the default avoids it
    assert A.young_modulus(c, method="peak-fraction", window=(0.1, 1.0)).E < 0.985 * 400e6
    assert A.young_modulus(c).E == pytest.approx(400e6, rel=0.01)
    with pytest.raises(ValueError, match="method"):
        A.young_modulus(c, method="secant")
    assert A.young_modulus(c, strain_window=(0.001, 0.004)).E == pytest.approx(400e6, rel=0.01)
    with pytest.raises(ValueError, match="window"):
        A.young_modulus(c, method="peak-fraction", window=(0.6, 0.2))
    with pytest.raises(ValueError, match="outputs"):
        A.young_modulus(c, strain_window=(0.0, 1e-6))


def test_tangent_window_skips_a_start_up_and_is_scale_free():
    # a dynamic start-up (stress lags the strain: s = E (e - e0 (1 - exp(-e/e0)))), then the same
    # softening as above: the slope of the straight part is E
    E, e0 = 400e6, 0.0008
    e, s = _synthetic(E=E)
    s = s - E * e0 * (1 - np.exp(-e / e0))
    c1 = A.stress_strain(_series(e, s), area=2.5e-9, gauge_length=400e-6, speed=1.0)
    c2 = A.stress_strain(_series(e, 0.97 * s), area=2.5e-9, gauge_length=400e-6, speed=1.0)
    f1, f2 = A.young_modulus(c1), A.young_modulus(c2)
    assert f1.E == pytest.approx(E, rel=0.03)
    assert f2.E / f1.E == pytest.approx(0.97, rel=1e-9)          # same window for a scaled curve
    assert f1.strain_range == f2.strain_range
    assert "tangent" in f1.criterion


def test_tensile_strength_is_the_peak():
    """The synthetic curve's closed-form maximum: linear to 0.7 e_p, then E x e^(-x/a) added with
    a = 0.1 e_p, whose maximum is at x = a: peak stress E e_p (0.7 + 0.1/e) at strain 0.8 e_p."""
    E, ep = 400e6, 0.01
    e, s = _synthetic(E=E, peak_strain=ep, n=2001)
    c = A.stress_strain(_series(e, s), area=2.5e-9, gauge_length=400e-6, speed=1.0)
    pk, e_pk = A.tensile_strength(c)
    assert pk == pytest.approx(E * ep * (0.7 + 0.1 / math.e), rel=1e-5)
    assert e_pk == pytest.approx(0.8 * ep, abs=2 * ep / 2000)


# ---------------------------------------------------------------- crack paths
def _kinked_damage(theta_deg, spacing=2e-6):
    """A grid with damage 1 along the pre-crack's extension rotated by theta at both tips."""
    g = np.arange(0, 400e-6, spacing)
    X, Y = np.meshgrid(g, g)
    x = np.column_stack([X.ravel(), Y.ravel(), np.zeros(X.size)])
    crack = SegmentCrack((150e-6, 150e-6), (250e-6, 250e-6))    # at 45 deg in x-y
    dmg = np.zeros(X.size)
    p0, p1 = np.array(crack.p0), np.array(crack.p1)
    d = (p1 - p0) / np.linalg.norm(p1 - p0)
    t = math.radians(theta_deg)
    for tip, out in ((p1, d), (p0, -d)):
        r = np.array([out[0] * math.cos(t) - out[1] * math.sin(t), out[0] * math.sin(t) + out[1] * math.cos(t)])
        rel = x[:, :2] - tip
        along = rel @ r
        perp = np.abs(rel @ np.array([-r[1], r[0]]))
        dmg[(along > 0) & (along < 100e-6) & (perp < 3e-6)] = 0.6
    return x, dmg, crack


@pytest.mark.parametrize("theta", [-43.2, -70.0, 20.0, 0.0])
def test_extension_angle_recovers_a_drawn_path(theta):
    x, dmg, crack = _kinked_damage(theta)
    assert A.extension_angle(x, dmg, crack, r_min=10e-6, r_max=90e-6) == pytest.approx(theta, abs=1.5)
    assert A.extension_angle(x, dmg, crack, branch=0, r_min=10e-6, r_max=90e-6) == pytest.approx(theta, abs=1.5)


def test_crack_tips_and_tracking():
    x, dmg, crack = _kinked_damage(-45.0)
    tips = A.crack_tips(x, dmg, crack)
    p1 = np.array(crack.p1)
    # the end of the drawn 100 um branch at -45 deg from the 45 deg crack: straight along +x
    assert tips[1] == pytest.approx(p1 + np.array([100e-6, 0.0]), abs=4e-6)
    track = A.track_tips(x, [np.zeros_like(dmg), dmg], [0.0, 1e-6], crack)
    assert np.allclose(track.tips[0], [crack.p0, crack.p1])        # no damage: the pre-crack tips
    assert track.extension()[1] == pytest.approx([100e-6, 100e-6], abs=4e-6)
    with pytest.raises(ValueError, match="has not grown"):
        A.extension_angle(x, np.zeros_like(dmg), crack, r_min=10e-6, r_max=90e-6)
    with pytest.raises(ValueError, match="threshold"):
        A.crack_points(x, dmg, threshold=1.0)


@pytest.mark.slow
def test_figures_are_written(tmp_path):
    from pdnet.analysis import figures
    e, s = _synthetic()
    p = figures.stress_strain_figure({"a": (e, s), "b": (e, 0.9 * s)}, str(tmp_path / "ss.png"))
    x, dmg, crack = _kinked_damage(-43.0)
    q = figures.damage_stages_figure(x, [dmg * 0, dmg], ["a", "b"], str(tmp_path / "dm.png"), curve=(e, s),
                                     marks=[(e[10], s[10])])
    r = figures.crack_angle_figure(x, dmg, crack, -43.0, -43.2, str(tmp_path / "ang.png"))
    for f in (p, q, r):
        with open(f, "rb") as fh:
            assert fh.read(8) == b"\x89PNG\r\n\x1a\n"


# ---------------------------------------------------------------- the table driver
def test_paper_table_bad_options_name_themselves(capsys):
    from pdnet.paper.table import main
    assert main(["--cases", "random-bogus"]) == 2
    assert "random-bogus" in capsys.readouterr().err
    assert main(["--runs", "mode3"]) == 2
    assert "mode3" in capsys.readouterr().err


def test_paper_table_one_reduced_run(tmp_path, capsys):
    """A reduced random mat, mode I: the run file is a pdnet run file, and since the random mat's
    pre-crack does not grow from its tips (its peak is the intact mat's), K_IC is withheld with the reason."""
    import json
    from pdnet.io.hdf5 import read_run
    from pdnet.paper.table import main
    assert main(["--t-end", "0.8"]) == 2
    assert "--t-end needs a unit" in capsys.readouterr().err
    assert main(["--fibres", "4", "--cases", "random-untreated", "--runs", "intact,mode1", "--t-end", "0.8 us",
                 "-o", str(tmp_path), "--no-figures"]) == 0
    t = json.load(open(tmp_path / "table.json"))
    mode1 = next(r for r in t["runs"] if r["run"] == "mode1")
    assert mode1["crack_grew"] is False and min(mode1["tip_extension"]) < 30e-6
    d = t["derived"]["random-untreated"]
    assert d["K_IC"] is None and "did not grow from its tips" in d["K_IC_withheld"]
    assert "K_IC withheld" in capsys.readouterr().out
    run = read_run(tmp_path / "random_untreated_mode1.h5")
    assert run["attrs"]["status"] == "complete" and run["static"]["positions"].shape[0] == mode1["points"]
    assert run["fields"]["damage"].shape[0] == run["fields"]["time"].shape[0] > 1
    assert (tmp_path / "random_untreated_mode1.xdmf").exists()


def test_path_deviation_of_straight_and_wandering_paths():
    x, dmg, crack = _kinked_damage(0.0)
    assert A.path_deviation(x, dmg, crack) < 3e-6       # along its own line: only the band half-width
    x, dmg, crack = _kinked_damage(-45.0)
    # a branch at 45 deg from the line, 100 um long, sampled beyond the tip: RMS = sqrt(mean(
    # (s sin 45)^2)) over s with along-distance beyond the tip, about 100 um / sqrt(6)
    assert A.path_deviation(x, dmg, crack) == pytest.approx(100e-6 / math.sqrt(6), rel=0.1)
    assert math.isnan(A.path_deviation(x, np.zeros_like(dmg), crack))
