"""The OpenSim readers (`knee convert`, `transfemoral_knee::opensim`) against
OpenSim's own (the pinned `opensim` package: TRCFileAdapter through
TimeSeriesTableVec3, STOFileAdapter through TimeSeriesTable) on the shared
subject01 trial: the same numbers, column for column."""

import csv
import subprocess

import numpy as np
import opensim
import pytest

from conftest import ROOT, run

TRIAL = ROOT / "data" / "opensim-subject01"  # a copy of the shared trial, with its attribution
UNITS = {"mm": 1e-3, "cm": 1e-2, "m": 1.0}


def converted(knee, path, tmp_path):
    out = tmp_path / (path.stem + ".csv")
    run(knee, "convert", path, "-o", out)
    with open(out, newline="") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    values = np.array([[float(c) if c else np.nan for c in r] for r in body])
    return header, values


RAJAGOPAL_TRC = ROOT / "data" / "opensim-rajagopal2016-walk" / "ExpData" / "motion_capture_walk.trc"


@pytest.mark.parametrize("path", [TRIAL / "subject01_walk1.trc", RAJAGOPAL_TRC],
                         ids=["subject01", "rajagopal2016-empty-header-fields"])
def test_markers_equal_opensims_in_metres(knee, tmp_path, path):
    header, ours = converted(knee, path, tmp_path)
    table = opensim.TimeSeriesTableVec3(str(path))
    scale = UNITS[table.getTableMetaDataAsString("Units")]
    assert scale == 1e-3  # both trials are in mm
    assert ours.shape == (table.getNumRows(), 1 + 3 * table.getNumColumns())
    assert np.array_equal(ours[:, 0], np.array(table.getIndependentColumn()))
    for m, label in enumerate(table.getColumnLabels()):
        column = table.getDependentColumn(label)
        theirs = np.array([[column[i][k] for k in range(3)] for i in range(table.getNumRows())]) * scale
        assert header[1 + 3 * m: 4 + 3 * m] == [f"{label}_x", f"{label}_y", f"{label}_z"]
        assert np.array_equal(ours[:, 1 + 3 * m: 4 + 3 * m], theirs, equal_nan=True), label


@pytest.mark.parametrize("name", ["subject01_walk1_grf.mot", "subject01_walk1_ik.mot",
                                  "reference/inverse_dynamics_0.4-1.6s.sto"])
def test_storage_files_equal_opensims(knee, tmp_path, name):
    path = TRIAL / name
    header, ours = converted(knee, path, tmp_path)
    table = opensim.TimeSeriesTable(str(path))
    assert header == ["time", *table.getColumnLabels()]
    assert ours.shape == (table.getNumRows(), 1 + table.getNumColumns())
    assert np.array_equal(ours[:, 0], np.array(table.getIndependentColumn()))
    for j, label in enumerate(table.getColumnLabels()):
        column = table.getDependentColumn(label)
        theirs = np.array([column[i] for i in range(table.getNumRows())])
        assert np.array_equal(ours[:, 1 + j], theirs), label


def test_knee_evaluate_writes_a_storage_file_opensim_reads(knee, winter_kinematics, tmp_path):
    path, _ = winter_kinematics
    csv_out, sto_out = tmp_path / "out.csv", tmp_path / "out.sto"
    run(knee, "evaluate", path, "-o", csv_out)
    run(knee, "evaluate", path, "-o", sto_out)
    table = opensim.TimeSeriesTable(str(sto_out))
    with open(csv_out, newline="") as f:
        rows = list(csv.reader(f))
    assert ["time", *table.getColumnLabels()] == rows[0]
    expected = np.array(rows[1:], dtype=float)
    for j, label in enumerate(table.getColumnLabels()):
        column = table.getDependentColumn(label)
        assert np.array_equal([column[i] for i in range(table.getNumRows())], expected[:, 1 + j]), label


def test_bad_opensim_files_name_the_file_the_line_and_the_format(knee, tmp_path):
    trc = (TRIAL / "subject01_walk1.trc").read_text().splitlines()
    trc[2] = trc[2].replace("mm", "inches")
    bad = tmp_path / "bad.trc"
    bad.write_text("\n".join(trc) + "\n")
    result = subprocess.run([str(knee), "convert", str(bad)], capture_output=True, text=True)
    assert result.returncode != 0
    assert "bad.trc:3:" in result.stderr and "inches" in result.stderr and ".trc marker file" in result.stderr
    mot = (TRIAL / "subject01_walk1_grf.mot").read_text().splitlines()
    mot[7] = mot[7].replace("745.4661142", "7a5.46")  # line 8: the first row
    bad = tmp_path / "bad.mot"
    bad.write_text("\n".join(mot) + "\n")
    result = subprocess.run([str(knee), "convert", str(bad)], capture_output=True, text=True)
    assert result.returncode != 0
    assert "bad.mot:8:" in result.stderr and "ground_force_vy" in result.stderr and ".mot/.sto" in result.stderr


def test_extensions_are_matched_in_any_case(knee, tmp_path):
    """c3d.org names its samples `.C3D`; Windows tools write `.TRC`, `.MOT`."""
    import shutil
    for source, name in [(ROOT / "data" / "c3d-samples" / "sample_03_gait-pig.c3d", "PIG.C3D"),
                         (TRIAL / "subject01_walk1.trc", "walk.TRC"),
                         (TRIAL / "subject01_walk1_grf.mot", "grf.Mot")]:
        upper = tmp_path / name
        shutil.copy(source, upper)
        lower = tmp_path / ("lower-" + source.name)
        shutil.copy(source, lower)
        assert converted(knee, upper, tmp_path)[0] == converted(knee, lower, tmp_path)[0]
        a, b = converted(knee, upper, tmp_path)[1], converted(knee, lower, tmp_path)[1]
        assert np.array_equal(a, b, equal_nan=True), name
