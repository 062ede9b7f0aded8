"""Dump reader: every shipped flavour, cross-checked against each other and against ASE."""

import gzip

import numpy as np
import pytest

from mdparams import MDParamsError, iter_dump, read_dump

# All flavours in variant_dumps come from one run at the same steps (README), written with
# 6 significant digits: positions agree to well under 1e-3 sigma.
TOL = 1e-3


def test_every_flavour_gives_the_same_positions(md):
    d = md / "variant_dumps"
    ref = read_dump(d / "dump.unwrapped.lammpstrj.gz")  # xu yu zu, written gzip by LAMMPS
    assert len(ref) == 11 and ref[0].names == "id mol type xu yu zu vx vy vz".split()
    for name in ("dump.scaled.lammpstrj", "dump.unsorted.lammpstrj"):
        frames = read_dump(d / name)
        assert [f.timestep for f in frames] == [f.timestep for f in ref]
        for f, r in zip(frames, ref):
            f = f.sorted_by_id()
            assert np.array_equal(f["id"], r["id"])
            assert np.abs(f.positions("unwrapped") - r.positions("unwrapped")).max() < TOL
    # dump atom: scaled wrapped; compare with the wrapped x y z of the unsorted dump
    for a, u in zip(read_dump(d / "dump.atom.lammpstrj"), read_dump(d / "dump.unsorted.lammpstrj")):
        assert np.abs(a.positions("wrapped") - u.sorted_by_id().positions("wrapped")).max() < TOL
    # one file per frame
    single = read_dump(d / "frames" / "dump.12500.lammpstrj")
    (f,) = single
    r = next(x for x in ref if x.timestep == 12500)
    # wrapped x equals xu wrapped back into the box
    box = r.box
    wrapped = box.lo + np.mod(r.positions() - box.lo, box.lengths)
    assert np.abs(f.positions("wrapped") - wrapped).max() < TOL


def test_unsorted_is_really_unsorted_and_image_flags_used(md):
    f = read_dump(md / "variant_dumps" / "dump.unsorted.lammpstrj")[-1]
    assert not np.all(np.diff(f["id"]) > 0)
    assert f.coordinate_kind() == "wrapped+image" and f.coordinate_kind("wrapped") == "wrapped"
    assert f["iz"].dtype == np.int64 and np.abs(f["iz"]).max() > 0


def test_units_and_time_headers(md):
    frames = read_dump(md / "variant_dumps" / "dump.scaled.lammpstrj")
    assert frames[0].units == "lj" and frames[0].time == 0.0
    # dt = 0.005 tau (README): elapsed time = 0.005 x step
    assert frames[-1].time == pytest.approx(0.005 * frames[-1].timestep)


def test_triclinic_bounds_and_scaled(md):
    d = md / "variant_triclinic"
    cart, scaled = read_dump(d / "dump.tri.lammpstrj"), read_dump(d / "dump.tri_scaled.lammpstrj")
    last = cart[-1]
    assert last.box.triclinic and last.box.tilt[0] == pytest.approx(10.0)  # xy erate 0.02 x 2500 x 0.005 x ly=40
    # x/y box [-20, 20] untouched by the tilt once the bounding box is converted
    assert last.box.lo[0] == pytest.approx(-20.0) and last.box.hi[0] == pytest.approx(20.0)
    for c, s in zip(cart, scaled):
        assert np.abs(c.positions("wrapped") - s.positions("wrapped")).max() < TOL


def test_string_column_kept(md):
    f = next(iter_dump(md / "real_class2_pe" / "dump.bundle.lammpstrj"))
    assert f.names == "id mol type element xu yu zu".split()
    assert set(f["element"].tolist()) == {"C", "H"}
    assert (f["element"] == "C").sum() == 140  # 7 chains x 20 CH2 (README)


def test_agrees_with_ase(md):
    ase_io = pytest.importorskip("ase.io")
    path = md / "kg_pristine" / "dump.fibre.lammpstrj"
    atoms = ase_io.read(path, format="lammps-dump-text", index=0)
    ours = next(iter_dump(path))
    # ASE returns the wrapped x y z as written (it ignores the image flags): same numbers
    assert np.abs(atoms.get_positions() - ours.positions("wrapped")).max() < 1e-12
    # ours can also unwrap them; ASE's positions then differ by whole box lengths along z
    shift = (ours.positions("unwrapped") - atoms.get_positions())[:, 2] / ours.box.lengths[2]
    assert np.allclose(shift, ours["iz"]) and np.abs(ours["iz"]).max() > 0
    # what ASE does that we do not: types become chemical symbols
    assert set(atoms.get_chemical_symbols()) == {"H"}


def test_truncated_dump_error_and_warn(md):
    path = md / "variant_truncated" / "dump.cut_by_hand.lammpstrj"
    with pytest.raises(MDParamsError, match=r"cut_by_hand.lammpstrj, line \d+: frame at step \d+ ends early"):
        list(iter_dump(path))
    with pytest.warns(UserWarning, match="ends early"):
        frames = list(iter_dump(path, on_truncated="warn"))
    assert len(frames) == 5  # README: cut inside the 6th frame
    # the killed real run ends on a frame boundary: all 11 frames complete
    assert len(read_dump(md / "variant_truncated" / "dump.fibre.lammpstrj")) == 11


def test_frames_are_streamed(md, tmp_path):
    """A frame is yielded before the rest of the file is read: garbage after frame 1 only
    fails on the second frame."""
    text = (md / "variant_dumps" / "frames" / "dump.0.lammpstrj").read_text()
    path = tmp_path / "dump.stream"
    path.write_text(text + "this is not a dump\n")
    frames = iter_dump(path)
    first = next(frames)
    assert first.natoms == 1800
    with pytest.raises(MDParamsError, match=r"dump.stream, line 1810: expected an 'ITEM:' header"):
        next(frames)


def test_changing_atom_count_and_gzip(tmp_path):
    def frame(step, n):
        head = f"ITEM: TIMESTEP\n{step}\nITEM: NUMBER OF ATOMS\n{n}\nITEM: BOX BOUNDS pp pp ff\n0 10\n0 10\n0 10\nITEM: ATOMS id type x y z c_pe\n"
        return head + "".join(f"{i + 1} 1 {i} 1.5 2.5 -0.{i}\n" for i in range(n))

    text = frame(0, 3) + frame(10, 5)
    path = tmp_path / "dump.var.gz"
    with gzip.open(path, "wt") as fh:
        fh.write(text)
    frames = read_dump(path)
    assert [f.natoms for f in frames] == [3, 5]
    assert frames[1]["c_pe"].tolist() == [-0.0, -0.1, -0.2, -0.3, -0.4]
    assert frames[1].box.boundary == ("pp", "pp", "ff") and not frames[1].box.periodic(2)


def test_dump_without_coordinates(tmp_path):
    path = tmp_path / "dump.nocoords"
    path.write_text("ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n2\nITEM: BOX BOUNDS pp pp pp\n0 1\n0 1\n0 1\n"
                    "ITEM: ATOMS id type vx vy vz\n1 1 0 0 0\n2 1 0 0 0\n")
    (f,) = read_dump(path)
    with pytest.raises(MDParamsError, match=r"dump.nocoords, line 9: dump frame has no coordinate columns"):
        f.positions()


def test_atom_line_with_wrong_count(tmp_path):
    path = tmp_path / "dump.bad"
    path.write_text("ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n2\nITEM: BOX BOUNDS pp pp pp\n0 1\n0 1\n0 1\n"
                    "ITEM: ATOMS id type x y z\n1 1 0 0 0\n2 1 0 0\n")
    with pytest.raises(MDParamsError, match=r"dump.bad, line 11: atom line has 4 values"):
        read_dump(path)
