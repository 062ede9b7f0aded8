"""Run files open in ParaView: VTK's XDMF reader (ParaView's "Xdmf Reader") reads every snapshot."""
from __future__ import annotations

import h5py
import numpy as np
import pytest

import pdnet
from pdnet import scenes
from pdnet.io import hdf5
from pdnet.protocols import resume


def _read_xdmf(path):
    vtk = pytest.importorskip("vtk")
    from vtk.util.numpy_support import vtk_to_numpy
    r = vtk.vtkXdmfReader()
    r.SetFileName(str(path))
    r.UpdateInformation()
    steps = r.GetOutputInformation(0).Get(vtk.vtkStreamingDemandDrivenPipeline.TIME_STEPS())
    r.UpdateTimeStep(steps[-1])
    out = r.GetOutputDataObject(0)
    return len(steps), out.GetNumberOfPoints(), vtk_to_numpy(out.GetPointData().GetArray("damage"))


def test_simulation_run_file_opens_in_the_xdmf_reader(tmp_path):
    body = scenes.plate(100e-6, 100e-6, 5e-6, 5e-6)
    body.cracks.append(pdnet.SegmentCrack((30e-6, 50e-6), (70e-6, 50e-6)))
    scenes.add_strips(body, axis=1, width=15e-6)
    mat = pdnet.PMB(0.6819e27 * 20, 15e-6, 0.00148, density=1250.0)
    sim = pdnet.Simulation(body, mat, [pdnet.Velocity("bottom", (0, -5.0, 0)), pdnet.Velocity("top", (0, 5.0, 0))])
    sim.run(steps=40, output=str(tmp_path / "p.h5"), every=5, fields_every=10, fields=("displacement", "damage"))
    run = pdnet.read_run(tmp_path / "p.h5")
    n, npts, dmg = _read_xdmf(tmp_path / "p.xdmf")
    assert n == run["fields"]["time"].size == 5 and npts == body.n
    np.testing.assert_array_equal(dmg, run["fields"]["damage"][-1])
    assert dmg.max() > 0                       # the snapshot shows the fracture


def test_paper_run_file_opens_in_the_xdmf_reader(tmp_path):
    from pdnet.paper.table import run_case
    row, res = run_case("aligned", "untreated", "mixed", fibres=3, out=str(tmp_path), log=lambda s: None)
    n, npts, dmg = _read_xdmf(tmp_path / row["run_file"].replace(".h5", ".xdmf"))
    assert n == len(res.snapshot_times) and npts == row["points"]
    np.testing.assert_allclose(dmg, res.snapshots[-1], rtol=0, atol=1e-7)


def _plate_sim():
    body = scenes.plate(60e-6, 60e-6, 5e-6, 5e-6)
    scenes.add_strips(body, axis=1, width=15e-6)
    mat = pdnet.PMB(0.6819e27 * 20, 15e-6, 0.00148, density=1250.0)
    return pdnet.Simulation(body, mat, [pdnet.Velocity("bottom", (0, -5.0, 0)), pdnet.Velocity("top", (0, 5.0, 0))])


def test_overwritten_run_file_gets_its_sidecar_when_renamed(tmp_path):
    out = tmp_path / "p.h5"
    _plate_sim().run(steps=20, output=str(out), every=5, fields_every=10, fields=("damage",))
    old_sidecar = (tmp_path / "p.xdmf").read_text()
    assert _read_xdmf(tmp_path / "p.xdmf")[0] == 3
    # while the replacement is written (p.h5.part) the sidecar still describes the old p.h5
    sim = _plate_sim()
    w = hdf5.RunWriter(str(out), sim, fields=("damage",), overwrite=True)
    w.append_fields(sim)
    assert (tmp_path / "p.xdmf").read_text() == old_sidecar
    w.close()
    assert _read_xdmf(tmp_path / "p.xdmf")[0] == 1
    _plate_sim().run(steps=40, output=str(out), every=5, fields_every=10, fields=("damage",), overwrite=True)
    n, npts, _ = _read_xdmf(tmp_path / "p.xdmf")
    assert n == 5 and npts == pdnet.read_run(out)["static"]["positions"].shape[0]


def test_run_file_in_hdf5_newest_format_resumes(tmp_path, monkeypatch):
    """Files that earlier builds wrote in HDF5's newest format (unreadable by VTK) still resume."""
    out = tmp_path / "p.h5"
    with monkeypatch.context() as m:
        m.setattr(hdf5, "_LIBVER", "latest")
        _plate_sim().run(steps=20, output=str(out), every=5, fields_every=10, fields=("damage",),
                         checkpoint_every=10)
    with h5py.File(out, "r+") as f:         # as if it had stopped at step 10
        f.attrs["status"] = np.bytes_(b"interrupted")
    resume(out, _plate_sim())
    run = pdnet.read_run(out)
    assert run["attrs"]["status"] == "complete" and run["fields"]["time"].size == 3
