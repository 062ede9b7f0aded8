"""Scene TOML: each table a dataclass, the whole file checked before anything is built.

References: the shipped scenes' own numbers (``pdnet/data/*.toml``) converted by hand to SI, and
the library's builders called directly with them.
"""
from __future__ import annotations

import numpy as np
import pytest

import pdnet
from pdnet import scenes
from pdnet.scene import (BODY_KINDS, CRACK_KINDS, FibreBody, MaterialTable, SceneError, check_scene, load_scene,
                         parse_scene)

UM = 1e-6


def _fibre_scene():
    return {"body": {"kind": "fibre", "length": "100 um", "spacing": "5 um"},
            "material": {"c": "0.6819 pg/(us^2 um^5)", "horizon": "15 um", "s00": 0.00148, "density": 1250.0},
            "loading": {"strip": "15 um", "speed": "1 um/us"},
            "solver": {"steps": 10}}


def test_tables_are_read_into_dataclasses_in_si():
    tables, errors = check_scene(_fibre_scene())
    assert errors == []
    assert tables["body"] == FibreBody(length=pytest.approx(100 * UM), spacing=pytest.approx(5 * UM))
    assert isinstance(tables["material"], MaterialTable)
    assert tables["material"].c == pytest.approx(0.6819e27)          # pg/(us^2 um^5) = 1e27 N/m^6
    assert tables["solver"].steps == 10 and tables["solver"].t_end is None


def test_every_problem_is_reported_before_anything_is_built(tmp_path):
    """A body that reads a file which is not there, and bad keys in four other tables: the file is
    never opened (the body is not built), and each problem is a line naming the file, table and key."""
    d = {"body": {"kind": "lammps_data", "path": "nowhere.data", "spacing": "5 um"},
         "material": {"c": 1e27, "K": "1 GPa", "horizon": "15 um", "s00": 0.001, "density": 1250.0},
         "crack": [{"kind": "segment", "p0": ["1 um", "2 um"]}],
         "loading": {"axis": "w", "strip": "15 um", "speed": "1 um/us"},
         "solver": {"steps": 10, "t_end": "1 us"},
         "output": {"every": -1}}
    with pytest.raises(SceneError) as e:
        parse_scene(d, source="s.toml", base=str(tmp_path))
    lines = str(e.value).splitlines()
    assert all(ln.startswith("s.toml: ") for ln in lines), lines
    expect = ["unknown key 'spacing' in [body] (kind = 'lammps_data'); known keys: lattice_constant, path, units",
              "[material] give either c and s00, or K and G0 (not both)",
              "[[crack]] 0: (kind = 'segment') needs 'p1'",
              "[loading] axis must be 'x', 'y' or 'z', got 'w'",
              "[solver] give exactly one of t_end and steps",
              "[output] every must be a positive integer, got -1"]
    assert [ln[len("s.toml: "):] for ln in lines] == expect
    assert "nowhere.data" not in str(e.value)


def test_a_key_of_another_body_kind_is_refused():
    d = _fibre_scene()
    d["body"]["seed"] = 3                            # a random network's key
    with pytest.raises(SceneError, match=r"unknown key 'seed' in \[body\] \(kind = 'fibre'\); known keys: "
                                         r"length, points_across, spacing"):
        parse_scene(d, source="s.toml")


def test_kind_tables_name_every_kind():
    d = _fibre_scene()
    d["body"]["kind"] = "sphere"
    with pytest.raises(SceneError) as e:
        parse_scene(d, source="s.toml")
    for kind in BODY_KINDS:
        assert repr(kind) in str(e.value)
    d = _fibre_scene()
    d["crack"] = [{"kind": "circle"}]
    with pytest.raises(SceneError, match=r"\[\[crack\]\] 0: kind must be 'segment' or 'band', got 'circle'"):
        parse_scene(d, source="s.toml")
    assert set(CRACK_KINDS) == {"segment", "band"}


def test_material_from_bulk_is_the_library_constructor():
    d = _fibre_scene()
    d["material"] = {"K": "1.5424 GPa", "G0": "365 mJ/m^2", "horizon": "15 um", "density": 1250.0}
    s = parse_scene(d)
    ref = pdnet.PMB.from_bulk(K=1.5424e9, G0=0.365, horizon=15 * UM, density=1250.0)
    assert (s.material.c, s.material.s00, s.material.alpha) == (ref.c, ref.s00, ref.alpha)
    d["material"]["s00"] = 0.001
    with pytest.raises(SceneError, match=r"\[material\] s00 goes with c"):
        parse_scene(d, source="s.toml")


def test_shipped_scenes_are_the_builders_with_their_numbers():
    """pdnet/data/fibre.toml and plate.toml, their values converted by hand, through the builders."""
    f = load_scene("fibre")
    body = scenes.fibre(500 * UM, 5 * UM, n=1)
    np.testing.assert_allclose(f.body.positions, body.positions, rtol=1e-12, atol=1e-18)
    assert f.material.c == pytest.approx(0.6819e27) and f.material.s00 == 0.00148
    assert f.loading["axis"] == 0 and f.loading["speed"] == pytest.approx(1.0)
    assert f.solver == {"compat": "native", "dt": pytest.approx(1e-10), "t_end": pytest.approx(0.5e-6)}
    assert f.output == {"every": 100, "fields_every": 500, "fields": ["displacement", "damage"]}
    p = load_scene("plate")
    body = scenes.plate(500 * UM, 500 * UM, 5 * UM, 5 * UM)
    np.testing.assert_allclose(p.body.positions, body.positions, rtol=1e-12, atol=1e-18)
    (crack,) = p.body.cracks
    assert crack.p0 == pytest.approx((150 * UM, 250 * UM)) and crack.p1 == pytest.approx((350 * UM, 250 * UM))
    assert p.loading["axis"] == 1
    assert [bc.group for bc in p.boundary] == ["bottom", "top"]
