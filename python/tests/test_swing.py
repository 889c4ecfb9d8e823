"""simulate_swing: `knee swing`'s passive swings, figure for figure."""

import numpy as np
import pytest

import transfemoral_knee as tk
from conftest import read_csv, run


def swing_table(path):
    import csv
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def number(text):
    return None if text == "" else float(text)


def test_winters_swings_equal_knee_swing(tmp_path):
    run("swing", "--beta2", "0,1.5", "--stiffness", "0,3", "-o", tmp_path / "swing.csv")
    rows = swing_table(tmp_path / "swing.csv")
    recorded = rows[0]
    for row in rows[1:]:
        if row["knee"] == "round trip":
            continue
        s = tk.simulate_swing(beta2=float(row["beta2"]), stiffness=float(row["stiffness"]))
        for name in ["peak_flexion_deg", "peak_time_s", "flexion_at_heel_strike_deg", "full_extension_time_s"]:
            assert s.figures[name] == number(row[name]), (row, name)
            assert s.recorded[name] == number(recorded[name]), name
        assert s.rmse_deg == float(row["rmse_deg"]) and s.max_error_deg == float(row["max_error_deg"])


def test_a_swing_of_a_table_with_its_times(winter):
    """Winter's kinematics as a table with the events `knee swing` finds
    (frames 70 and 97): the same swing as the default."""
    _, kinematics, _ = winter
    default = tk.simulate_swing(beta2=1.0)
    t = kinematics["time"]
    s = tk.simulate_swing(kinematics, t[69], t[96], beta2=1.0)
    assert s.recorded == default.recorded and s.figures == default.figures
    assert np.array_equal(s.flexion, default.flexion)


def test_bad_swings_are_refused_with_what_to_pass(winter):
    _, kinematics, _ = winter
    with pytest.raises(tk.KneeError, match="without toe_off and heel_strike"):
        tk.simulate_swing(kinematics)
    t = kinematics["time"]
    with pytest.raises(tk.KneeError, match="outside the record"):
        tk.simulate_swing(kinematics, t[0] - 1.0, t[10])
    with pytest.raises(tk.KneeError, match="no column alpha1"):
        tk.simulate_swing({k: v for k, v in kinematics.items() if k != "alpha1"}, t[69], t[96])
