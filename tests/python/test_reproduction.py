"""The analysis commands (table2, steady, sweep, optimize, threshold,
figures) against values computed here, in numpy, from the kinematics CSV and
the equations of docs/model.md, not through the code under test."""

import csv
import json

import numpy as np
import pytest

from conftest import ROOT, WINTER, read_csv, run

M2, R2, I2, L1, L2, G = 3.46, 0.2576, 0.108, 0.314, 0.425, 9.81
HS1, TO, HS2 = 27, 69, 96  # 0-based indices of frames 28, 70, 97


def tau2(k, beta2, f1, f2, scale=1.0):
    """Knee torque of docs/model.md section 2 (paper's friction form), restated."""
    t1, t2 = k["theta1"], k["theta2"]
    return ((I2 + M2 * R2**2) * k["alpha2"] + M2 * L1 * R2 * np.cos(t1 - t2) * k["alpha1"]
            - M2 * L1 * R2 * np.sin(t1 - t2) * k["omega1"] ** 2
            + M2 * R2 * (k["hip_ax"] * np.cos(t2) + k["hip_ay"] * np.sin(t2))
            + M2 * G * R2 * np.sin(t2) + beta2 * k["omega2"]
            - L2 * scale * (f1 * np.cos(t2) + f2 * np.sin(t2)))


def nrmse(actual, desired):
    return 100 * np.sqrt(np.mean((actual - desired) ** 2)) / (desired.max() - desired.min())


def window(k, name):
    sl = slice(HS1, HS2 + 1) if name == "stride" else slice(None)
    return {c: v[sl] for c, v in k.items()}


def stance_scale(n_all, name):
    mask = np.zeros(n_all)
    mask[HS1:TO] = 1.0
    mask[HS2:] = 1.0
    return mask[HS1:HS2 + 1] if name == "stride" else mask


@pytest.fixture(scope="module")
def kin(knee, tmp_path_factory):
    path = tmp_path_factory.mktemp("kin") / "k.csv"
    run(knee, "inputs", WINTER, "-o", path)
    return read_csv(path)


@pytest.mark.parametrize("grf", ["constant", "stance"])
def test_table2_matches_an_independent_computation(knee, kin, grf):
    rows = json.loads(run(knee, "table2", "--grf", grf, "--json").stdout)
    assert len(rows) == 6
    for row in rows:
        for name in ["stride", "record"]:
            k = window(kin, name)
            scale = 1.0 if grf == "constant" else stance_scale(len(kin["time"]), name)
            want = nrmse(tau2(k, row["beta2"], row["f1"], row["f2"], scale), tau2(k, 0, 0, 0))
            got = row[f"nrmse_{name}"]
            assert abs(got - want) <= 1e-9 * want, (row, name, got, want)


def test_optimum_of_f2_is_a_minimum_and_the_least_squares_solution(knee, kin):
    opt = json.loads(run(knee, "optimize", "--beta2", "0.3", "--f1", "320", "--json").stdout)
    assert opt["beta2"] == 0.3 and opt["f1"] == 320.0
    k = window(kin, "stride")
    desired = tau2(k, 0, 0, 0)
    f = lambda f2: nrmse(tau2(k, 0.3, 320.0, f2), desired)
    assert abs(f(opt["f2"]) - opt["nrmse"]) < 1e-9 * opt["nrmse"]
    for step in [1e-3, 1.0, 10.0]:
        assert f(opt["f2"] + step) > opt["nrmse"] and f(opt["f2"] - step) > opt["nrmse"]
    # closed form: F2 = -<r, c> / <c, c> with c = dtau2/dF2
    r = tau2(k, 0.3, 320.0, 0.0) - desired
    c = -L2 * np.sin(k["theta2"])
    assert abs(opt["f2"] - (-(r @ c) / (c @ c))) < 1e-6


def test_optimum_with_bounds_sits_on_the_bound(knee, kin):
    opt = json.loads(run(knee, "optimize", "--beta2-min", "0.5", "--json").stdout)
    assert abs(opt["beta2"] - 0.5) < 1e-12


@pytest.mark.parametrize("f1,f2,grf", [(0.0, 0.0, "constant"), (0.2, 0.5, "stance")])
def test_threshold_bounds_the_tolerance(knee, kin, f1, f2, grf):
    out = json.loads(run(knee, "threshold", "--f1", f1, "--f2", f2, "--tolerance", "1", "--grf", grf,
                         "--json").stdout)
    assert out is not None and out["lower"] == 0.0
    k = window(kin, "stride")
    scale = 1.0 if grf == "constant" else stance_scale(len(kin["time"]), "stride")
    desired = tau2(k, 0, 0, 0)
    at = lambda b: nrmse(tau2(k, b, f1, f2, scale), desired)
    th = out["upper"]
    assert at(th * (1 - 1e-6)) < 1.0 < at(th * (1 + 1e-6))


def test_no_threshold_when_the_force_alone_exceeds_the_tolerance(knee):
    assert json.loads(run(knee, "threshold", "--f1", "200", "--f2", "400", "--json").stdout) is None


def test_sweep_series_and_steady_state(knee, kin, tmp_path):
    out = tmp_path / "sweep.csv"
    rows = json.loads(run(knee, "sweep", "--beta2", "0.3,0.5,0.9", "-o", out, "--json").stdout)
    assert [(r["beta2"], r["f1"], r["f2"]) for r in rows] == [(0.3, 200.0, 400.0), (0.5, 200.0, 400.0),
                                                              (0.9, 200.0, 400.0)]
    with open(out) as f:
        rows_csv = list(csv.DictReader(f))
    k = window(kin, "stride")
    assert np.allclose([float(r["desired"]) for r in rows_csv], tau2(k, 0, 0, 0), rtol=1e-9, atol=1e-9)
    for b in [0.3, 0.5, 0.9]:
        column = [float(r[f"tau2_beta2_{b}"]) for r in rows_csv]
        assert np.allclose(column, tau2(k, b, 200, 400), rtol=1e-9, atol=1e-9)
    steady = tmp_path / "steady.csv"
    run(knee, "steady", "--points", "21", "-o", steady)
    s = read_csv(steady)
    want = M2 * G * R2 * np.sin(s["theta2"]) - L2 * (160 * np.cos(s["theta2"]) + 400 * np.sin(s["theta2"]))
    assert np.allclose(s["tau2_ss"], want, rtol=1e-12, atol=1e-12)
    assert np.isclose(s["theta2"].min(), k["theta2"].min()) and np.isclose(s["theta2"].max(), k["theta2"].max())


def test_figures_are_produced_and_the_committed_ones_are_current(knee, tmp_path):
    run(knee, "figures", "-o", tmp_path)
    produced = sorted(p.name for p in tmp_path.glob("*.svg"))
    assert produced == ["fig2_steady_state.svg", "fig3_beta2_sweep.svg", "fig4_f2_sweep.svg", "fig5_f1_sweep.svg",
                        "knee_angle.svg"]
    for name in produced:
        data = (tmp_path / name).read_bytes()
        assert len(data) > 5000 and b"<svg" in data[:200]
        committed = ROOT / "docs" / "figures" / name
        assert committed.read_bytes() == data, f"{committed} is stale: run `knee figures -o docs/figures`"


def test_reproduction_document_quotes_the_commands_numbers(knee):
    """docs/reproduction.md's Table 2 is what `knee table2` prints today."""
    doc = (ROOT / "docs" / "reproduction.md").read_text()
    constant = json.loads(run(knee, "table2", "--json").stdout)
    stance = json.loads(run(knee, "table2", "--grf", "stance", "--json").stdout)
    for c, s in zip(constant, stance):
        row = (f"| {c['f1']:g} | {c['f2']:g} | {c['beta2']:g} | {c['paper']:g} | {c['nrmse_stride']:.2f} | "
               f"{c['nrmse_record']:.2f} | {s['nrmse_stride']:.2f} | {s['nrmse_record']:.2f} |")
        assert row in doc, row
    opt = json.loads(run(knee, "optimize", "--beta2", "0.3", "--f1", "320", "--json").stdout)
    assert f"**{opt['f2']:.2f} N**" in doc
    th = json.loads(run(knee, "threshold", "--f1", "0", "--f2", "0", "--json").stdout)
    assert f"**β2,th = {th['upper']:.4f} N·m·s/rad**" in doc
