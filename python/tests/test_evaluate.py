"""evaluate: the results of `knee evaluate` bit for bit, in every table kind
the package takes, with the GIL released; Params."""

import pickle
import threading

import numpy as np
import pytest

import transfemoral_knee as tk
from conftest import read_csv, run


def same(result, expected, names=tk.OUTPUTS):
    for name in names:
        got = np.asarray(result[name])
        assert np.array_equal(got, expected[name]), (name, np.abs(got - expected[name]).max())


def test_winter_equals_knee_evaluate_bit_for_bit(winter):
    _, kinematics, expected = winter
    result = tk.evaluate(kinematics)
    same(result, expected, ("time",) + tk.OUTPUTS)


@pytest.mark.parametrize("kind", ["pandas", "polars", "pyarrow", "structured"])
def test_every_table_kind_gives_the_same_and_keeps_its_kind(winter, kind):
    _, kinematics, expected = winter
    if kind == "pandas":
        import pandas
        table = pandas.DataFrame(kinematics, index=np.arange(len(kinematics["time"])) + 100)
    elif kind == "polars":
        import polars
        table = polars.DataFrame(kinematics)
    elif kind == "pyarrow":
        import pyarrow
        table = pyarrow.table(kinematics)
    else:
        table = np.zeros(len(kinematics["time"]), dtype=[(n, np.float64) for n in kinematics])
        for n, v in kinematics.items():
            table[n] = v
    result = tk.evaluate(table)
    assert type(result).__module__.split(".")[0] == type(table).__module__.split(".")[0]
    if kind == "pandas":
        assert list(result.index) == list(table.index)
    columns = {n: np.asarray(result[n]) if kind != "pyarrow" else result.column(n).to_numpy()
               for n in ("time",) + tk.OUTPUTS}
    same(columns, expected, ("time",) + tk.OUTPUTS)


def test_overrides_equal_the_cli_flags(winter, tmp_path):
    path, kinematics, _ = winter
    run("evaluate", path, "--beta2", "1.5", "--f1", "40", "--f2", "300", "-o", tmp_path / "e.csv")
    same(tk.evaluate(kinematics, beta2=1.5, F1=40.0, F2=300.0), read_csv(tmp_path / "e.csv"))
    params = tk.Params(m2=4.1, r2=0.25, friction_model="relative")
    run("evaluate", path, "--m2", "4.1", "--r2", "0.25", "--friction-model", "relative", "-o", tmp_path / "p.csv")
    same(tk.evaluate(kinematics, params), read_csv(tmp_path / "p.csv"))


def test_subject01_equals_knee_analyze_bit_for_bit(subject01):
    """The trial's inputs.csv (measured force at the centre of pressure)
    with the trial's segments: knee analyze's torques.csv."""
    inputs, summary, torques = subject01
    p = summary["parameters"]
    params = tk.Params(**{k: p[k] for k in ["m1", "r1", "I1", "L1", "m2", "r2", "I2", "L2", "g", "beta1"]},
                       grf_point="inputs")
    same(tk.evaluate(inputs, params, beta2=p["beta2"]), torques, ("time",) + tk.OUTPUTS)


def test_params_pickle_and_constructors(winter):
    p = tk.Params(m1=9.0, friction_model="relative")
    assert pickle.loads(pickle.dumps(p)) == p and p.m1 == 9.0 and p.friction_model == "relative"
    assert p.replace(m1=8.0) == tk.Params(friction_model="relative")
    assert tk.Params().to_dict()["L2"] == 0.425
    w = tk.Params.from_mass(72.6, 0.4, 0.43)
    assert w.m2 == pytest.approx(0.061 * 72.6) and w.L1 == 0.4
    segments = tk.read_osim_segments(tk_root() / "data" / "opensim-subject01" / "subject01_simbody.osim")
    osim = tk.Params.from_osim(tk_root() / "data" / "opensim-subject01" / "subject01_simbody.osim")
    assert [osim.m1, osim.r1, osim.I1, osim.L1, osim.m2, osim.r2, osim.I2, osim.L2] == [
        segments[k] for k in ["m1", "r1", "I1", "L1", "m2", "r2", "I2", "L2"]]


def tk_root():
    from conftest import ROOT
    return ROOT


def test_the_gil_is_released_while_it_evaluates():
    """Another Python thread runs while a 3 M-row evaluation is in the
    extension (it counts only while the evaluating thread is alive)."""
    n = 3_000_000
    columns = {name: np.full(n, 0.1) for name in tk.INPUTS[:8]}
    done, counted = [], [0]

    def work():
        done.append(tk.evaluate(columns))

    t = threading.Thread(target=work)
    t.start()
    while t.is_alive():
        counted[0] += 1
    t.join()
    assert len(done[0]["tau2"]) == n
    assert counted[0] > 1000, counted[0]
