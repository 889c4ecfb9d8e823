"""`knee inputs` and `knee events` against scipy and numpy on Winter's data
(docs/model.md section 6), written here independently of the Rust code."""

import numpy as np
import pytest
from scipy import signal

from conftest import WINTER, read_csv, run

DT = 0.0143


def winter_markers():
    raw = np.loadtxt(WINTER, skiprows=2)
    header = open(WINTER).readline().split("'")[1::2]
    names = header[2:]
    col = {name: (2 + 2 * i, 3 + 2 * i) for i, name in enumerate(names)}
    return {name: (raw[:, ix] / 100.0, raw[:, iy] / 100.0) for name, (ix, iy) in col.items()}


def d1(x):
    out = np.empty_like(x)
    out[1:-1] = (x[2:] - x[:-2]) / (2 * DT)
    out[0] = (-3 * x[0] + 4 * x[1] - x[2]) / (2 * DT)
    out[-1] = (3 * x[-1] - 4 * x[-2] + x[-3]) / (2 * DT)
    return out


def d2(x):
    out = np.empty_like(x)
    out[1:-1] = (x[2:] - 2 * x[1:-1] + x[:-2]) / DT**2
    out[0] = (2 * x[0] - 5 * x[1] + 4 * x[2] - x[3]) / DT**2
    out[-1] = (2 * x[-1] - 5 * x[-2] + 4 * x[-3] - x[-4]) / DT**2
    return out


def expected_kinematics(filtered):
    m = winter_markers()
    b, a = signal.butter(2, 6.0, fs=1.0 / DT)
    smooth = (lambda v: signal.filtfilt(b, a, v)) if filtered else (lambda v: v)
    hx, hy = map(smooth, m["RIGHT HIP"])
    kx, ky = map(smooth, m["RIGHT KNEE"])
    ax, ay = map(smooth, m["RIGHT ANKLE"])
    theta1 = np.unwrap(np.arctan2(kx - hx, hy - ky))
    theta2 = np.unwrap(np.arctan2(ax - kx, ky - ay))
    return {
        "time": np.arange(len(hx)) * DT,
        "theta1": theta1,
        "theta2": theta2,
        "omega1": d1(theta1),
        "omega2": d1(theta2),
        "alpha1": d2(theta1),
        "alpha2": d2(theta2),
        "hip_ax": d2(hx),
        "hip_ay": d2(hy),
    }


@pytest.mark.parametrize("filtered", [True, False])
def test_kinematics_match_scipy(knee, tmp_path, filtered):
    out = tmp_path / "kin.csv"
    args = [knee, "inputs", WINTER, "-o", out] + ([] if filtered else ["--no-filter"])
    run(*args)
    got = read_csv(out)
    want = expected_kinematics(filtered)
    assert list(got) == list(want)
    for name, values in want.items():
        scale = max(1.0, np.max(np.abs(values)))
        err = np.max(np.abs(got[name] - values))
        assert err <= 1e-9 * scale, f"{name}: max error {err}"


def test_filter_coefficients_match_scipy_butter():
    # the filter the Rust code designs, restated: K = tan(pi fc / fs)
    k = np.tan(np.pi * 6.0 * DT)
    n = 1 + np.sqrt(2) * k + k * k
    b, a = signal.butter(2, 6.0, fs=1.0 / DT)
    assert np.allclose(b, [k * k / n, 2 * k * k / n, k * k / n], rtol=1e-13)
    assert np.allclose(a, [1, 2 * (k * k - 1) / n, (1 - np.sqrt(2) * k + k * k) / n], rtol=1e-13)


def test_events_of_winter_record(knee):
    text = run(knee, "events", WINTER).stdout
    rows = [line.rsplit(None, 2) for line in text.splitlines()[1:] if line[0] in "ht"]
    assert [(kind, int(frame)) for kind, frame, _ in rows] == [
        ("heel strike", 28),
        ("toe-off", 70),
        ("heel strike", 97),
    ]
    assert "stance: 60.9 %" in text
