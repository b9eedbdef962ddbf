"""The native formats from Python: each reads with the CLI's options and gives the mesh `tetvr info`
describes (fixtures written by fixtures/exodus.py, openfoam.py, ensight.py and cgns/)."""

import json

import numpy as np
import pytest

import tetvr
from conftest import ROOT

FIXTURES = ROOT / "fixtures"


def info(cli, *args):
    return json.loads(cli("info", "--json", *map(str, args)).stdout)


def test_exodus_steps_and_displacements_are_the_clis(cli):
    path = FIXTURES / "exodus" / "blocks.classic.exo"
    mesh = tetvr.load(path, step=2)
    described = info(cli, path, "--step", "2")
    assert (mesh.n_points, mesh.n_tets) == (described["points"], described["tets"])
    assert np.isclose(mesh.points[:, 0].min(), 0.1, atol=1e-6)
    still = tetvr.load(path, step=2, displacement_scale=0.0)
    assert np.isclose(still.points[:, 0].min(), 0.0, atol=1e-6)
    assert set(mesh.fields) == {"T", "V", "DISPL", "stress", "damage"}


def test_openfoam_cases_read_as_points_or_cells(cli):
    case = FIXTURES / "openfoam" / "poly"
    points = tetvr.load(case, step=1)
    cells = tetvr.load(case, step=1, cell_data=True)
    assert "p" in points.point_fields and "p" not in cells.point_fields
    assert np.isclose(points.fields["p"].max(), 12.0, atol=1e-5)
    assert info(cli, case)["volume"] == pytest.approx(16.0, rel=1e-12)


def test_ensight_and_cgns_by_name():
    ensight = tetvr.load(FIXTURES / "ensight" / "binary" / "fixture.case", time=0.5)
    assert np.isclose(ensight.fields["temperature"].max(), 12.5)
    cgns = FIXTURES / "cgns" / "zones.hdf5.cgns"
    later = tetvr.load(cgns, solution="Later")
    assert np.isclose(later.fields["Pressure"].max(), 10.0)
    with pytest.raises(tetvr.Error, match="no base named 'Nope'"):
        tetvr.load(cgns, base="Nope")
