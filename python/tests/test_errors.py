"""Bad input raises KneeError (a ValueError) with the library's message and
leaves nothing broken; damaged files through the readers raise, never
crash."""

import numpy as np
import pytest

import transfemoral_knee as tk
from conftest import ROOT, SUBJECT01


def kinematics(n=5):
    return {name: np.linspace(0.0, 0.5, n) for name in tk.INPUTS[:8]}


def test_a_missing_column_is_named_with_the_inputs():
    x = kinematics()
    del x["alpha2"]
    with pytest.raises(tk.KneeError, match="no column alpha2; the inputs are theta1"):
        tk.evaluate(x)


def test_columns_of_different_lengths_and_a_wrong_shape():
    x = kinematics()
    x["theta2"] = np.zeros(4)
    with pytest.raises(tk.KneeError, match="different lengths"):
        tk.evaluate(x)
    x = kinematics()
    x["theta2"] = np.zeros((5, 2))
    with pytest.raises(tk.KneeError, match=r"column theta2 has shape \(5, 2\)"):
        tk.evaluate(x)


def test_a_nan_names_its_row_and_input_and_the_next_call_works():
    x = kinematics()
    x["omega1"][3] = np.nan
    with pytest.raises(tk.KneeError, match="row 3: .*omega1"):
        tk.evaluate(x)
    x["omega1"][3] = 0.1
    assert np.isfinite(tk.evaluate(x)["tau2"]).all()


def test_bad_parameters_and_words():
    with pytest.raises(tk.KneeError, match="m1"):
        tk.evaluate(kinematics(), tk.Params(m1=-1.0))
    with pytest.raises(tk.KneeError, match='friction_model = "absolute": expected "paper"'):
        tk.Params(friction_model="absolute")
    with pytest.raises(TypeError, match='no parameter "M1"'):
        tk.Params(M1=1.0)
    with pytest.raises(tk.KneeError, match="body mass in kg between 10 and 300"):
        tk.Params.from_mass(1000.0, 0.4, 0.4)
    with pytest.raises(TypeError, match="pass a pandas, polars or pyarrow table"):
        tk.evaluate([1, 2, 3])
    with pytest.raises(tk.KneeError, match='filter=\'angles\': expected "segments", "centres" or "none"'):
        tk.analyze(markers=ROOT / "data" / "WinterTableA1.txt", no_force=True, filter="angles")
    assert issubclass(tk.KneeError, ValueError)


def test_a_missing_file_names_it():
    with pytest.raises(tk.KneeError, match="nowhere.trc"):
        tk.read_trc(ROOT / "nowhere.trc")
    with pytest.raises(tk.KneeError, match="pass Params.from_mass"):
        tk.Params.from_osim(SUBJECT01 / "subject01_walk1_grf.xml")


def damaged(data: bytes, rng):
    """A copy of a file with a few bytes changed, cut short or doubled."""
    b = bytearray(data)
    kind = rng.integers(3)
    if kind == 0:
        for _ in range(rng.integers(1, 20)):
            b[rng.integers(len(b))] = rng.integers(256)
    elif kind == 1:
        del b[rng.integers(len(b)):]
    else:
        at = rng.integers(len(b))
        b[at:at] = b[at:at + rng.integers(1, 2000)]
    return bytes(b)


def refusals_of_damaged_copies(path, use, copies, seed, tmp_path, named):
    """`copies` damaged copies of `path`, each given to `use`: it succeeds
    or raises KneeError naming one of `named(copy)` (a crash would end this
    process). Returns how many were refused."""
    rng = np.random.default_rng(seed)
    data = path.read_bytes()
    refused = 0
    for k in range(copies):
        copy = tmp_path / f"damaged{k}{path.suffix}"
        copy.write_bytes(damaged(data, rng))
        try:
            use(copy)
        except tk.KneeError as e:
            assert any(n in str(e) for n in named(copy)), str(e)
            refused += 1
    return refused


@pytest.mark.parametrize("path, reader", [
    (ROOT / "data" / "c3d-samples" / "sample_03_gait-pig.c3d", tk.read_c3d),
    (ROOT / "data" / "c3d-samples" / "sample_26_Walking_Hybrid_1_1.c3d", tk.read_c3d),
    (SUBJECT01 / "derived" / "joint_centres.trc", tk.read_trc),
    (SUBJECT01 / "subject01_walk1_grf.mot", tk.read_storage),
])
def test_damaged_files_raise_knee_errors_and_never_crash(path, reader, tmp_path):
    """200 damaged copies of each file: each reads or raises KneeError
    naming the file."""
    assert refusals_of_damaged_copies(path, reader, 200, 2026, tmp_path, lambda copy: [copy.name]) > 0


TRC = SUBJECT01 / "derived" / "joint_centres.trc"
GRF = SUBJECT01 / "subject01_walk1_grf.mot"
LOADS = SUBJECT01 / "subject01_walk1_grf.xml"


@pytest.mark.parametrize("path, analysis", [
    (ROOT / "data" / "c3d-samples" / "sample_03_gait-pig.c3d", lambda p: tk.analyze(p)),
    (TRC, lambda p: tk.analyze(p, grf=GRF, external_loads=LOADS)),
    (GRF, lambda p: tk.analyze(TRC, grf=p, external_loads=LOADS)),
], ids=["c3d", "trc", "mot"])
def test_damaged_files_through_analyze_raise_knee_errors_and_never_crash(path, analysis, tmp_path):
    """100 damaged copies of each of a trial's files through the whole
    analysis: each is analysed or raises KneeError naming one of the files
    it was given."""
    def given(copy):
        return [copy.name, TRC.name, GRF.name, LOADS.name]

    assert refusals_of_damaged_copies(path, analysis, 100, 2027, tmp_path, given) > 0
