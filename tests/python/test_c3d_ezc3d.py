"""The C3D reader and the force plates (`knee convert FILE.c3d`, `knee grf`)
against ezc3d (the pinned `ezc3d` package, an independent C++ reader) on the
c3d.org samples in data/c3d-samples/: points and analog channels equal value
for value; each plate's force within 1e-6 of its peak and the centre of
pressure within 1e-6 m wherever the plate carries at least 20 N.

ezc3d reports the ground reaction force (on the subject) in lab axes, as
`knee grf` does, and its centre of pressure in POINT units (mm here)."""

import numpy as np
import ezc3d
import pytest

from conftest import ROOT, run

SAMPLES = ROOT / "data" / "c3d-samples"
FILES = ["sample_03_gait-pig.c3d", "sample_03_gait-raw.c3d", "sample_06_newwalk.c3d",
         "sample_26_Walking_Hybrid_1_1.c3d"]


def table(path):
    with open(path) as f:
        header = f.readline().strip().split(",")
    return header, np.atleast_2d(np.genfromtxt(path, delimiter=",", skip_header=1))


def sign_bit_words(path, c3d):
    """[point, frame]: whether a floating-point file's fourth word, as the
    16-bit word the C3D specification defines (its integer value), has its
    sign bit set: an invalid point, that ezc3d reads as valid when stored as
    65535.0 (it reads -1.0 as invalid). Read here from the file's bytes
    (Intel processor format, the one such sample)."""
    import struct
    scale = c3d["parameters"]["POINT"]["SCALE"]["value"][0]
    points = c3d["parameters"]["POINT"]["USED"]["value"][0]
    frames = c3d["data"]["points"].shape[2]
    if scale >= 0:  # an integer file: ezc3d reads its signed word
        return np.zeros((points, frames), dtype=bool)
    data = open(path, "rb").read()
    assert data[512 + 3] == 84, "an Intel file"
    start = (c3d["parameters"]["POINT"]["DATA_START"]["value"][0] - 1) * 512
    frame_bytes = (points * 4 + c3d["header"]["analogs"]["size"]) * 4
    words = np.array([[struct.unpack_from("<f", data, start + f * frame_bytes + p * 16 + 12)[0]
                       for f in range(frames)] for p in range(points)])
    return (np.round(words).astype(np.int64) & 0xFFFF) >= 0x8000


@pytest.mark.parametrize("name", FILES)
def test_points_equal_ezc3ds_in_metres(knee, tmp_path, name):
    theirs = ezc3d.c3d(str(SAMPLES / name))
    run(knee, "convert", SAMPLES / name, "-o", tmp_path / "points.csv")
    header, ours = table(tmp_path / "points.csv")
    labels = theirs["parameters"]["POINT"]["LABELS"]["value"]
    assert header[1::3] == [f"{label}_x" for label in labels]
    points = theirs["data"]["points"][:3] * 1e-3  # mm → m, as POINT:UNITS says
    ours = ours[:, 1:].reshape(ours.shape[0], -1, 3).transpose(2, 1, 0)
    assert ours.shape == points.shape
    # Where the word says invalid and ezc3d reads a point (0, 0, 0), a gap.
    invalid = sign_bit_words(SAMPLES / name, theirs)
    if name == "sample_26_Walking_Hybrid_1_1.c3d":
        assert invalid.mean() > 0.2  # 23 % of its samples are stored so
    assert np.all(points[:, invalid] == 0.0)
    points[:, invalid] = np.nan
    assert np.array_equal(ours, points, equal_nan=True)
    rate = theirs["header"]["points"]["frame_rate"]
    first = theirs["header"]["points"]["first_frame"]  # 0-based in ezc3d
    np.testing.assert_allclose(table(tmp_path / "points.csv")[1][:, 0],
                               (first + np.arange(points.shape[2])) / rate, rtol=0, atol=1e-12)


@pytest.mark.parametrize("name", FILES)
def test_analog_channels_equal_ezc3ds(knee, tmp_path, name):
    theirs = ezc3d.c3d(str(SAMPLES / name))
    run(knee, "convert", SAMPLES / name, "--analog", "-o", tmp_path / "analog.csv")
    header, ours = table(tmp_path / "analog.csv")
    assert header[1:] == theirs["parameters"]["ANALOG"]["LABELS"]["value"]
    assert np.array_equal(ours[:, 1:].T, theirs["data"]["analogs"][0])


def plates_of(path, **kwargs):
    return ezc3d.c3d(str(path), extract_forceplat_data=True, **kwargs)["data"]["platform"]


def compare_plates(ours, theirs):
    for k, plate in enumerate(theirs):
        force = ours[:, 1 + 7 * k:4 + 7 * k].T
        cop = ours[:, 4 + 7 * k:7 + 7 * k].T
        peak = np.max(np.abs(plate["force"]))
        assert np.max(np.abs(force - plate["force"])) <= 1e-6 * peak, f"plate {k + 1} force"
        loaded = np.abs(plate["force"][2]) >= 20.0  # ezc3d's vertical force, N
        assert np.array_equal(~np.isnan(cop[0]), loaded), f"plate {k + 1}: where the centre of pressure is given"
        assert loaded.sum() > 100
        np.testing.assert_allclose(cop[:, loaded], plate["center_of_pressure"][:, loaded] * 1e-3,
                                   rtol=0, atol=1e-6, err_msg=f"plate {k + 1} centre of pressure")
        # The free moment about the upward normal: ezc3d's Tz vector (lab,
        # N·mm) on the plate's downward z axis, turned to the upward one.
        corners = plate["corners"]
        x, y = corners[:, 0] - corners[:, 1], corners[:, 0] - corners[:, 3]
        down = np.cross(x, y) / np.linalg.norm(np.cross(x, y))
        tz = -(down @ plate["Tz"]) * 1e-3
        np.testing.assert_allclose(ours[loaded, 7 + 7 * k], tz[loaded], rtol=0, atol=1e-6 * np.max(np.abs(tz[loaded])))


@pytest.mark.parametrize("name", ["sample_03_gait-pig.c3d", "sample_03_gait-raw.c3d", "sample_06_newwalk.c3d"])
def test_type_2_and_4_plates_equal_ezc3ds(knee, tmp_path, name):
    run(knee, "grf", SAMPLES / name, "-o", tmp_path / "grf.csv")
    header, ours = table(tmp_path / "grf.csv")
    assert header[:8] == ["time", "fp1_fx", "fp1_fy", "fp1_fz", "fp1_cop_x", "fp1_cop_y", "fp1_cop_z", "fp1_tz"]
    compare_plates(ours, plates_of(SAMPLES / name))


def test_type_3_plates_equal_ezc3ds_with_the_sensor_offsets_positive(knee, tmp_path):
    """sample_26 writes the Kistler offsets as ORIGIN = (120, 200, 48) mm: a,
    b and az0 with az0's sign turned. ezc3d turns all three when az0 > 0,
    which makes a and b negative and puts the centre of pressure outside the
    foot (below: 12 cm beyond the toe markers). `knee grf` keeps a and b and
    takes az0 as −48 mm. The reference is ezc3d on a copy whose ORIGIN says
    (120, 200, −48), which ezc3d reads as it stands."""
    name = "sample_26_Walking_Hybrid_1_1.c3d"
    copy = ezc3d.c3d(str(SAMPLES / name))
    origin = copy["parameters"]["FORCE_PLATFORM"]["ORIGIN"]["value"].copy()
    assert origin[:, 0].tolist() == [120.0, 200.0, 48.0]
    origin[2, :] = -origin[2, :]
    copy["parameters"]["FORCE_PLATFORM"]["ORIGIN"]["value"] = origin
    copy.write(str(tmp_path / "az0-negative.c3d"))
    run(knee, "grf", SAMPLES / name, "-o", tmp_path / "grf.csv")
    _, ours = table(tmp_path / "grf.csv")
    compare_plates(ours, plates_of(tmp_path / "az0-negative.c3d"))

    # Where the centre of pressure is at mid-stance of plate 1: under the
    # right foot (between its heel and first-metatarsal markers in x, within
    # 10 cm of the foot's midline), for us; not for ezc3d on the file as it is.
    c3d = ezc3d.c3d(str(SAMPLES / name), extract_forceplat_data=True)
    labels = c3d["parameters"]["POINT"]["LABELS"]["value"]
    loaded = np.where(~np.isnan(ours[:, 4]))[0]
    mid = loaded[len(loaded) // 2]  # analog and point rates are equal here
    heel, mt1, mt5 = (c3d["data"]["points"][:3, labels.index(m), mid] * 1e-3
                      for m in ["R_HEEL", "R_MT_1", "R_MT_5"])
    def under_the_foot(p):
        midline = (heel + (mt1 + mt5) / 2) / 2
        return heel[0] <= p[0] <= max(mt1[0], mt5[0]) and abs(p[1] - midline[1]) < 0.1
    assert under_the_foot(ours[mid, 4:7])
    assert not under_the_foot(c3d["data"]["platform"][0]["center_of_pressure"][:, mid] * 1e-3)


def test_an_opensim_grf_file_gives_the_same_columns(knee, tmp_path):
    mot = ROOT / "data" / "opensim-subject01" / "subject01_walk1_grf.mot"
    run(knee, "grf", mot, "-o", tmp_path / "grf.csv")
    header, ours = table(tmp_path / "grf.csv")
    assert header[1:8] == ["fp1_fx", "fp1_fy", "fp1_fz", "fp1_cop_x", "fp1_cop_y", "fp1_cop_z", "fp1_tz"]
    assert len(header) == 15  # two force sets
    raw = np.genfromtxt(mot, skip_header=7)
    assert np.array_equal(ours[:, 1:4], raw[:, 1:4])
    loaded = np.abs(raw[:, 2]) >= 20.0
    assert np.array_equal(ours[loaded, 4:7], raw[loaded, 4:7])
    assert np.isnan(ours[~loaded, 4]).all()
