"""Hostile but realistic input to mdparams: header counts that lie, text where numbers belong,
scales of the wrong dimension, options outside the run, results no physics allows. Each case is
one clear line (exit 2), never a hang or an internal error. The table is docs/reliability.md."""
from __future__ import annotations

import gzip
import signal

import numpy as np
import pytest

from mdparams import MDParamsError, analyze_run, iter_dump, read_log
from mdparams.cli import main
from mdparams.fracture import energy_release_rate


def _cli(capsys, *args):
    status = main([str(a) for a in args])
    return status, capsys.readouterr()


def _one_line(err, *words):
    lines = [ln for ln in err.strip().splitlines() if ln.startswith("mdparams:")]
    assert len(lines) == 1 and lines[0].startswith("mdparams: error: "), err
    for w in words:
        assert w in lines[0], (w, lines[0])


def _dump(path, natoms_claimed=3, coords=None, frames=1, timestep="0"):
    """A tiny dump: ``frames`` frames of 3 atoms, the first claiming ``natoms_claimed``."""
    coords = coords or ["0 0 0", "1 0 0", "0 1 0"]
    text = ""
    for f in range(frames):
        text += (f"ITEM: TIMESTEP\n{timestep if f == 0 else f}\nITEM: NUMBER OF ATOMS\n"
                 f"{natoms_claimed if f == 0 else 3}\n"
                 "ITEM: BOX BOUNDS pp pp pp\n0 10\n0 10\n0 10\nITEM: ATOMS id type x y z\n")
        text += "".join(f"{k + 1} 1 {c}\n" for k, c in enumerate(coords))
    path.write_text(text)
    return path


@pytest.fixture
def alarm():
    """Fail a test that hangs (the reads must end on their own long before)."""
    old = signal.signal(signal.SIGALRM, lambda *a: pytest.fail("the read hung"))
    signal.alarm(20)
    yield
    signal.alarm(0)
    signal.signal(signal.SIGALRM, old)


# ---- header counts are never trusted ------------------------------------------------------------

def test_dump_header_claiming_1e12_atoms_ends_at_the_end_of_the_file(tmp_path, alarm):
    p = _dump(tmp_path / "big.lammpstrj", natoms_claimed=10**12)
    with pytest.raises(MDParamsError, match=r"3 of the 1000000000000 atom lines its NUMBER OF ATOMS \(line 4\)"):
        list(iter_dump(p))
    with pytest.warns(UserWarning, match="cut off"):
        assert list(iter_dump(p, on_truncated="warn")) == []


def test_dump_header_count_running_into_the_next_frame(tmp_path, alarm):
    p = _dump(tmp_path / "big.lammpstrj", natoms_claimed=10**12, frames=3)
    with pytest.raises(MDParamsError, match=r"line 13: .*gives 1000000000000 atoms but the next ITEM: header "
                                            r"follows after 3 atom lines"):
        list(iter_dump(p, on_truncated="warn"))       # not a cut-off file: refused in either mode


@pytest.mark.parametrize("count, words", [("-5", "is -5, expected an integer >= 0"),
                                          ("abc", "is 'abc', not an integer")])
def test_dump_header_count_that_is_not_a_count(tmp_path, count, words):
    p = _dump(tmp_path / "d.lammpstrj", natoms_claimed=count)
    with pytest.raises(MDParamsError, match=f"d.lammpstrj, line 4: ITEM: NUMBER OF ATOMS {words}"):
        list(iter_dump(p))


def test_dump_timestep_that_is_not_a_number(tmp_path):
    with pytest.raises(MDParamsError, match="line 2: ITEM: TIMESTEP is '1e5x', not an integer"):
        list(iter_dump(_dump(tmp_path / "d.lammpstrj", timestep="1e5x")))


# ---- text where a number belongs ----------------------------------------------------------------

def test_dump_coordinate_abc_names_the_line_and_column(md, tmp_path, capsys):
    p = _dump(tmp_path / "abc.lammpstrj", coords=["0 0 0", "1 abc 0", "0 1 0"])
    with pytest.raises(MDParamsError, match=r"abc.lammpstrj, line 11: column 'y' holds 'abc', not a number"):
        list(iter_dump(p))
    status, out = _cli(capsys, "analyze", "--log", md / "kg_pristine" / "log.lammps", "--dump", p)
    assert status == 2
    _one_line(out.err, "abc.lammpstrj, line 11", "column 'y'")


def test_dump_element_column_may_hold_text(tmp_path):
    p = tmp_path / "el.lammpstrj"
    p.write_text("ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n2\nITEM: BOX BOUNDS pp pp pp\n0 1\n0 1\n0 1\n"
                 "ITEM: ATOMS id element x y z\n1 C 0 0 0\n2 Ag 0.5 0.5 0.5\n")
    (fr,) = list(iter_dump(p))
    assert list(fr["element"]) == ["C", "Ag"] and fr.positions()[1].tolist() == [0.5, 0.5, 0.5]


_LOG = """LAMMPS (22 Jul 2025 - Update 4)
units lj
run 200
Per MPI rank memory allocation (min/avg/max) = 6.4 | 6.4 | 6.4 Mbytes
   Step          Temp          Pzz
         0   0.3           -0.1
       100   0.3           {value}
       200   0.3           -0.3
Loop time of 1.0 on 1 procs for 200 steps with 10 atoms
"""


def test_text_in_a_thermo_row_is_an_error_as_a_nan_is(tmp_path):
    p = tmp_path / "log.lammps"
    p.write_text(_LOG.format(value="abc"))
    with pytest.raises(MDParamsError, match=r"log.lammps, line 7: thermo row: column 'Pzz' holds 'abc', not a number"):
        read_log(p)
    p.write_text(_LOG.format(value="nan"))        # a NaN is a number: an error where the column is used
    run = read_log(p).runs[0]
    with pytest.raises(MDParamsError, match="line 7: column 'Pzz'.* is nan"):
        run.finite_column("Pzz", str(p))
    p.write_text(_LOG.format(value="-0.2\nWARNING: a message line is kept"))
    run = read_log(p).runs[0]
    assert len(run) == 3 and run.messages == [(8, "WARNING: a message line is kept")]


def test_gzipped_log_reads_as_the_log(md, tmp_path, capsys):
    plain = read_log(md / "kg_pristine" / "log.lammps")
    gz = tmp_path / "log.lammps.gz"
    gz.write_bytes(gzip.compress((md / "kg_pristine" / "log.lammps").read_bytes()))
    packed = read_log(gz)
    assert packed.units == plain.units and len(packed.runs) == len(plain.runs)
    for a, b in zip(packed.runs, plain.runs):
        assert a.names == b.names and all(np.array_equal(a[n], b[n], equal_nan=True) for n in a.names)
    cut = tmp_path / "cut.lammps.gz"
    cut.write_bytes(gz.read_bytes()[:5000])
    with pytest.raises(MDParamsError, match="cut.lammps.gz: the gzip stream is cut off or corrupted"):
        read_log(cut)
    assert main(["info", str(gz)]) == 0 and "LAMMPS log" in capsys.readouterr().out


# ---- quantities of the wrong dimension ----------------------------------------------------------

@pytest.mark.parametrize("scales, words", [
    (("0.5 kg", "4e-21 J", "1.66e-25 kg"), ("--lj-scales sigma", "'0.5 kg' is a mass, expected a length")),
    (("4e-21 J", "0.5 nm", "1.66e-25 kg"), ("--lj-scales sigma", "is an energy, expected a length")),
    (("0.5 nm", "0.5 nm", "1.66e-25 kg"), ("--lj-scales epsilon", "is a length, expected an energy")),
    (("0.5 nm", "4e-21 J", "4e-21 J"), ("--lj-scales mass", "is an energy, expected a mass")),
    (("-0.5e-9", "4e-21", "1.66e-25"), ("--lj-scales sigma must be > 0 (a length), got '-0.5e-9'",)),
    (("0.5 nm", "4e-21 furlong", "1"), ("--lj-scales epsilon", "unknown unit 'furlong'")),
])
def test_lj_scales_checked_for_their_dimension(md, capsys, scales, words):
    d = md / "kg_pristine"
    status, out = _cli(capsys, "analyze", "--log", d / "log.lammps", "--dump", d / "dump.fibre.lammpstrj",
                       "--lj-scales", *scales)
    assert status == 2
    _one_line(out.err, *words)
    assert out.out == ""                      # refused before any result is printed


# ---- results and options that no physics allows -------------------------------------------------

@pytest.mark.parametrize("option, words", [
    (("--window", "-1", "2"), "--window -1 2 reaches outside the run's strains 0..1.2"),
    (("--separation", "-1"), "--separation -1: a strain outside the run's strains 0..1.2"),
    (("--initiation", "5"), "--initiation 5: a strain outside the run's strains"),
    (("--separation", "nan"), "--separation nan: a strain outside the run's strains"),
    (("--window", "0.5", "0.9"), "Young's modulus -1.835 epsilon/sigma^3 in the strain window 0.5..0.9 is not "
                                 "positive"),
])
def test_impossible_strains_and_moduli_are_refused(md, capsys, option, words):
    d = md / "kg_pristine"
    status, out = _cli(capsys, "analyze", "--log", d / "log.lammps", "--dump", d / "dump.fibre.lammpstrj",
                       "--types", "1", *option)
    assert status == 2
    _one_line(out.err, "log.lammps", words)


def test_python_options_are_checked_with_their_keywords(md):
    d = md / "kg_pristine"
    for kw, words in ((dict(smooth=0.0), "smooth must be a number between 0 and 1"),
                      (dict(force_fraction=2.0), "force_fraction must be"),
                      (dict(cutoff=-1.0), "cutoff must be > 0"),
                      (dict(window=(0.05, 0.01)), "window must be two finite strains with eps_hi > eps_lo")):
        with pytest.raises(MDParamsError, match=words):
            analyze_run(d / "log.lammps", d / "dump.fibre.lammpstrj", **kw)
    with pytest.raises(MDParamsError, match="separation -1: a strain outside"):
        analyze_run(d / "log.lammps", d / "dump.fibre.lammpstrj", separation=-1.0)


def test_negative_g0_is_not_a_result():
    eps = np.linspace(0, 1, 101)
    d = 1.0 - eps                              # D falls: the run gave back more than it took
    with pytest.raises(MDParamsError, match="G0 = .* would be negative"):
        energy_release_rate(eps, d, np.ones_like(eps), 0.2, 0.8, smooth=0.02)


# ---- -o DIR -----------------------------------------------------------------------------------------

def test_output_folder_gets_the_json_and_the_figures_and_is_kept(md, tmp_path, capsys):
    d = md / "kg_pristine"
    args = ("analyze", "--log", d / "log.lammps", "--dump", d / "dump.fibre.lammpstrj", "--types", "1",
            "-o", tmp_path / "out")
    status, out = _cli(capsys, *args)
    assert status == 0, out.err
    names = sorted(p.name for p in (tmp_path / "out").iterdir())
    assert names == ["energy_strain.png", "parameters.json", "radius_strain.png", "stress_strain.png"]
    before = (tmp_path / "out" / "parameters.json").read_bytes()
    status, out = _cli(capsys, *args)                          # a second run does not replace them
    assert status == 2
    _one_line(out.err, "parameters.json: exists (give --overwrite")
    assert (tmp_path / "out" / "parameters.json").read_bytes() == before
    (tmp_path / "out" / "parameters.json").unlink()
    status, out = _cli(capsys, *args)                          # nor figures it did not write
    assert status == 2
    _one_line(out.err, "holds stress_strain.png, radius_strain.png, energy_strain.png (give --overwrite")
    assert _cli(capsys, *args, "--overwrite")[0] == 0
    (tmp_path / "file").write_text("mine")
    status, out = _cli(capsys, *args[:-1], tmp_path / "file")
    assert status == 2 and (tmp_path / "file").read_text() == "mine"
    _one_line(out.err, "exists and is not a folder")


def test_unknown_criterion_is_refused_before_the_dump_is_read(tmp_path, capsys):
    status, out = _cli(capsys, "analyze", "--log", tmp_path / "missing.lammps", "--dump", tmp_path / "no",
                       "--initiation", "peek")
    assert status == 2
    _one_line(out.err, "--initiation must be one of peak, dissipation or a strain, not 'peek'")
