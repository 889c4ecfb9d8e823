"""GaitPlayback.fmu through FMPy: the record at its samples, each
interpolation between them against numpy and scipy (scipy's natural
CubicSpline is the independent cubic), the output derivatives, a replaced
record, bad records and parameters, and the playback driving the knee equal
to `knee evaluate` on the same rows."""

import shutil
import zipfile

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave
from fmpy.validation import validate_fmu
from scipy.interpolate import CubicSpline

from conftest import ROOT, read_csv, run

SIGNALS = ["theta1", "theta2", "omega1", "omega2", "alpha1", "alpha2", "hip_ax", "hip_ay",
           "F1", "F2", "cop_dx", "cop_dy"]
RECORD = ROOT / "modelDescription" / "GaitPlayback" / "resources" / "trial.csv"


def test_the_playback_validates_and_names_its_outputs_like_the_knees_inputs(playback, fmu):
    assert validate_fmu(str(playback)) == []
    md = read_model_description(str(playback))
    knee = {v.name: v for v in read_model_description(str(fmu)).modelVariables}
    outputs = [v for v in md.modelVariables if v.causality == "output"]
    assert [v.name for v in outputs] == SIGNALS
    for v in outputs:
        assert knee[v.name].causality == "input" and knee[v.name].unit == v.unit, v.name
    assert md.coSimulation.maxOutputDerivativeOrder == 2
    assert md.modelExchange is None
    assert "resources/trial.csv" in zipfile.ZipFile(playback).namelist()


def test_model_exchange_is_refused(playback):
    """Its modelDescription.xml declares Co-Simulation only: fmi2Instantiate
    as Model Exchange returns NULL and says why."""
    from fmu_helpers import Opened as Logged
    from fmpy.fmi2 import FMU2Model
    md = read_model_description(str(playback))
    logged = Logged(playback, instantiate=False)
    model = FMU2Model(guid=md.guid, unzipDirectory=logged.dir, modelIdentifier=md.coSimulation.modelIdentifier,
                      instanceName="as-model-exchange")
    try:
        with pytest.raises(Exception):
            model.instantiate(callbacks=logged.callbacks)
        assert "Co-Simulation only" in logged.last_message(), logged.messages
    finally:
        model.freeLibrary()
        logged.fmu.freeLibrary()
        shutil.rmtree(logged.dir, ignore_errors=True)


class Opened:
    def __init__(self, fmu, directory=None, interpolation=None):
        md = read_model_description(str(fmu))
        self.directory = directory or extract(str(fmu))
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.unit = FMU2Slave(guid=md.guid, unzipDirectory=self.directory,
                              modelIdentifier=md.coSimulation.modelIdentifier, instanceName="playback")
        self.unit.instantiate()
        self.unit.setupExperiment(startTime=0.0)
        self.unit.enterInitializationMode()
        if interpolation is not None:
            self.unit.setInteger([self.vr["interpolation"]], [interpolation])
        self.unit.exitInitializationMode()
        self.time = 0.0

    def step_to(self, t):
        self.unit.doStep(self.time, t - self.time)
        self.time = t

    def get(self, names):
        return np.array(self.unit.getReal([self.vr[n] for n in names]))

    def derivatives(self, names, order):
        return np.array(self.unit.getRealOutputDerivatives([self.vr[n] for n in names], [order] * len(names)))

    def close(self):
        self.unit.terminate()
        self.unit.freeInstance()


@pytest.mark.parametrize("interpolation", [1, 2, 3])
def test_the_record_at_and_between_its_samples(playback, interpolation):
    rec = read_csv(RECORD)
    t = rec["time"]
    unit = Opened(playback, interpolation=interpolation)
    kinematic = SIGNALS[:8]
    try:
        # Half-way between samples, then on the sample: every signal.
        for k in range(1, 40):
            mid = 0.5 * (t[k - 1] + t[k])
            unit.step_to(mid)
            got = unit.get(kinematic)
            for j, name in enumerate(kinematic):
                y = rec[name]
                if interpolation == 1:
                    want = y[k - 1]
                elif interpolation == 2:
                    want = np.interp(mid, t, y)
                else:
                    want = CubicSpline(t, y, bc_type="natural")(mid)
                assert got[j] == pytest.approx(want, rel=1e-12, abs=1e-12), (name, k)
            if interpolation == 3:
                for order in (1, 2):
                    want = [CubicSpline(t, rec[n], bc_type="natural")(mid, order) for n in kinematic]
                    np.testing.assert_allclose(unit.derivatives(kinematic, order), want, rtol=1e-9, atol=1e-9)
            if interpolation == 2:
                slope = [(rec[n][k] - rec[n][k - 1]) / (t[k] - t[k - 1]) for n in kinematic]
                np.testing.assert_allclose(unit.derivatives(kinematic, 1), slope, rtol=1e-12, atol=1e-12)
            unit.step_to(t[k])
            np.testing.assert_allclose(unit.get(kinematic), [rec[n][k] for n in kinematic], rtol=0, atol=1e-12)
        # The record has no force columns: they play 0.
        assert list(unit.get(["F1", "F2", "cop_dx", "cop_dy"])) == [0.0] * 4
        # After the end: the last sample, held.
        unit.step_to(t[-1] + 0.5)
        np.testing.assert_allclose(unit.get(kinematic), [rec[n][-1] for n in kinematic], rtol=0, atol=0)
    finally:
        unit.close()


def test_a_replaced_record_with_forces_plays_its_columns(playback, tmp_path):
    directory = extract(str(playback), unzipdir=str(tmp_path / "unzipped"))
    t = np.arange(5) * 0.01
    columns = {"time": t, "theta1": 0.1 * t, "F2": 700.0 + 10 * t, "cop_dx": -0.1 + t, "extra": t}
    with open(f"{directory}/resources/trial.csv", "w") as f:
        f.write(",".join(columns) + "\n")
        for i in range(len(t)):
            f.write(",".join(repr(float(c[i])) for c in columns.values()) + "\n")
    unit = Opened(playback, directory=directory)
    try:
        unit.step_to(0.025)
        np.testing.assert_allclose(unit.get(["theta1", "F2", "cop_dx", "theta2"]),
                                   [0.0025, 700.25, -0.075, 0.0], rtol=1e-12, atol=1e-15)
    finally:
        unit.close()


def test_a_bad_record_or_code_is_refused_with_the_reason(playback, tmp_path, capfd):
    directory = extract(str(playback), unzipdir=str(tmp_path / "unzipped"))
    with open(f"{directory}/resources/trial.csv", "w") as f:
        f.write("time,theta1\n0,1\n0,2\n")
    md = read_model_description(str(playback))
    unit = FMU2Slave(guid=md.guid, unzipDirectory=directory, modelIdentifier="GaitPlayback",
                     instanceName="bad")
    with pytest.raises(Exception):
        unit.instantiate()
    # FMPy's logger prints the FMU's message.
    out = capfd.readouterr().out
    assert "fmi2Instantiate:" in out and "trial.csv:3: time 0 s after 0 s: the times must increase" in out, out
    good = Opened(playback)
    try:
        good.unit.reset()
        good.unit.setupExperiment(startTime=0.0)
        good.unit.enterInitializationMode()
        with pytest.raises(FMICallException):
            good.unit.setInteger([good.vr["interpolation"]], [4])
        assert good.unit.getInteger([good.vr["interpolation"]]) == [2]
        with pytest.raises(FMICallException):
            good.unit.setReal([good.vr["theta1"]], [1.0])
        good.unit.exitInitializationMode()
    finally:
        good.close()


def test_the_playback_drives_the_knee_as_knee_evaluate(playback, fmu, knee, tmp_path):
    """GaitPlayback → TransfemoralKnee, both Co-Simulation, every step at the
    record's samples: the knee's outputs after the step from t_k are those of
    row k (FMI 2.0's one-step alignment of a direct-feedthrough unit, see the
    README), so they equal `knee evaluate` on the record shifted by one row."""
    rec = read_csv(RECORD)
    ref_path = tmp_path / "ref.csv"
    run(knee, "evaluate", RECORD, "--beta2", "0.3", "-o", ref_path)
    ref = read_csv(ref_path)
    source = Opened(playback)
    md = read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    sink = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(fmu)), modelIdentifier="TransfemoralKnee",
                     instanceName="knee")
    sink.instantiate()
    sink.setupExperiment(startTime=0.0)
    sink.enterInitializationMode()
    sink.exitInitializationMode()
    t = rec["time"]
    got = []
    try:
        for k in range(len(t) - 1):
            sink.setReal([vr[n] for n in SIGNALS], list(source.get(SIGNALS)))
            sink.doStep(t[k], t[k + 1] - t[k])
            source.step_to(t[k + 1])
            got.append(sink.getReal([vr["tau2"], vr["tau_hip"]]))
    finally:
        source.close()
        sink.terminate()
        sink.freeInstance()
    got = np.array(got)
    np.testing.assert_allclose(got[:, 0], ref["tau2"][:-1], rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(got[:, 1], ref["tau_hip"][:-1], rtol=1e-12, atol=1e-12)


def write_trial(path, t, columns):
    with open(path, "w") as f:
        f.write(",".join(["time", *columns]) + "\n")
        for i in range(len(t)):
            f.write(",".join(repr(float(v)) for v in [t[i], *(c[i] for c in columns.values())]) + "\n")


def a_users_trial(tmp_path):
    """A trial of another subject at its own (absolute) times, with the
    ground's force: every value at full precision, so that equality at the
    samples is bit for bit."""
    rng = np.random.default_rng(7)
    t = 12.34 + np.arange(81) * 0.0125
    columns = {n: rng.normal(size=t.size) for n in ["theta1", "theta2", "omega1", "alpha2", "F1", "F2", "cop_dx"]}
    path = tmp_path / "patient 7 trial.csv"
    write_trial(path, t, columns)
    return path, t, columns


@pytest.mark.parametrize("version", ["2.0", "3.0"])
def test_a_users_trial_plays_through_the_record_parameter(playback, tmp_path, version):
    """`record` names the user's CSV (absolute path, a path relative to the
    resources folder, or a file URI); FMPy's defaults with the trial's times
    and hold give back every sample bit for bit, in FMI 2.0 and FMI 3.0;
    absent columns play 0."""
    fmu = playback if version == "2.0" else playback.parent / "fmi3" / "GaitPlayback.fmu"
    path, t, columns = a_users_trial(tmp_path)
    assert read_model_description(str(fmu)).fmiVersion == version
    for record in [str(path), path.as_uri()]:
        result = simulate_fmu(str(fmu), start_time=float(t[0]), stop_time=float(t[-1]),
                              output_interval=float(t[1] - t[0]),
                              start_values={"record": record, "interpolation": 1},
                              output=[*columns, "cop_dy"])
        assert len(result) == len(t)
        for name, values in columns.items():
            assert np.array_equal(result[name], values), (record, name)
        assert not result["cop_dy"].any()
    directory = extract(str(fmu), unzipdir=str(tmp_path / f"unzipped{version}"))
    shutil.copy(path, f"{directory}/resources/mine.csv")
    result = simulate_fmu(directory, start_time=float(t[0]), stop_time=float(t[-1]),
                          output_interval=float(t[1] - t[0]),
                          start_values={"record": "mine.csv", "interpolation": 1}, output=["F2"])
    assert np.array_equal(result["F2"], columns["F2"])


def test_a_bad_record_file_is_refused_naming_it_and_the_instance_goes_on(playback, tmp_path):
    """A missing file and one with a word where a number belongs are
    refused by fmi2SetString with the file, its line and column; the
    instance keeps its record, takes a good one, runs, and Reset brings the
    embedded record back."""
    from fmu_helpers import Opened as Logged
    path, t, columns = a_users_trial(tmp_path)
    damaged = tmp_path / "damaged.csv"
    text = path.read_text().splitlines()
    text[5] = text[5].replace(text[5].split(",")[3], "n/a", 1)
    damaged.write_text("\n".join(text) + "\n")
    unit = Logged(str(playback))
    record = unit.md.modelVariables[unit.vr["record"]]
    assert (record.type, record.causality, record.variability, record.start) == \
           ("String", "parameter", "fixed", "trial.csv")
    try:
        unit.fmu.setupExperiment(startTime=float(t[0]))
        unit.fmu.enterInitializationMode()
        for bad, reason in [(tmp_path / "missing.csv", f"{tmp_path / 'missing.csv'}"),
                            (damaged, f"{damaged}:6:4: column omega1: not a number: \"n/a\"")]:
            with pytest.raises(FMICallException):
                unit.fmu.setString([unit.vr["record"]], [str(bad)])
            message = unit.last_message()
            assert message.startswith("fmi2SetString: record = ") and reason in message, message
            assert 'The record stays "trial.csv"' in message
            assert unit.fmu.getString([unit.vr["record"]]) == [b"trial.csv"]
        unit.fmu.setString([unit.vr["record"]], [str(path)])
        assert unit.get("theta1") == [columns["theta1"][0]]
        unit.fmu.exitInitializationMode()
        unit.fmu.doStep(float(t[0]), float(t[40] - t[0]))
        assert unit.get("F2") != [0.0]
        unit.fmu.reset()
        winter = read_csv(RECORD)
        unit.fmu.setupExperiment(startTime=0.0)
        unit.fmu.enterInitializationMode()
        assert unit.fmu.getString([unit.vr["record"]]) == [b"trial.csv"]
        unit.fmu.exitInitializationMode()
        assert unit.get("theta1") == [winter["theta1"][0]]
    finally:
        unit.close()


def test_set_string_names_a_null_or_non_utf8_value_and_keeps_the_record(playback):
    """fmi2SetString through its C signature: a NULL value and bytes that
    are not UTF-8 are refused (Error) with the array element named, the
    record kept; a NULL value array is named too; fmi2GetString hands back
    the FMU's own text."""
    from ctypes import POINTER, byref, c_char_p, c_size_t, c_uint
    from fmu_helpers import Opened as Logged
    unit = Logged(str(playback))
    try:
        unit.fmu.setupExperiment(startTime=0.0)
        unit.fmu.enterInitializationMode()
        set_string = unit.raw("fmi2SetString")
        get_string = unit.raw("fmi2GetString")
        vr = (c_uint * 1)(unit.vr["record"])
        for value, words in [(None, "fmi2SetString: value[0] is NULL"),
                             (b"/tmp/\xff\xfe.csv", "fmi2SetString: value[0] is not UTF-8")]:
            status = set_string(unit.fmu.component, vr, c_size_t(1), (c_char_p * 1)(value))
            assert status == 3 and unit.last_message().startswith(words), (status, unit.messages[-1:])
        status = set_string(unit.fmu.component, vr, c_size_t(1), None)
        assert status == 3 and "value[] is NULL" in unit.last_message(), unit.last_message()
        out = (c_char_p * 1)()
        assert get_string(unit.fmu.component, vr, c_size_t(1), out) == 0
        assert out[0] == b"trial.csv"
        # A String variable through the Real functions is refused by type.
        status, _ = unit.status_of(unit.fmu.getReal, [unit.vr["record"]])
        assert status == 3 and "record (value reference 13) is a String variable: use fmi2GetString" \
            in unit.last_message(), unit.last_message()
    finally:
        unit.close()
