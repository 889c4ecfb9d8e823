"""`knee evaluate` on a 1-million-row kinematics CSV, end to end (read,
parse, evaluate, format, write), beside pandas and polars reading the same
file and writing a table of the same size: the anchors of
docs/performance.md. Benchmark tooling only; run it with
benches/evaluate/run.sh.
"""

import pathlib
import subprocess
import sys
import time

import numpy as np
import pandas as pd
import polars as pl

ROOT = pathlib.Path(__file__).resolve().parents[2]
WORK = ROOT / "target" / "evaluate-bench"
ROWS = 1_000_000
COLUMNS = ["time", "theta1", "theta2", "omega1", "omega2", "alpha1", "alpha2",
           "hip_ax", "hip_ay", "beta2", "F1", "F2"]


def kinematics_file():
    """A gait-like cycle of 1 000 samples repeated with drift, every value
    in full precision (written once)."""
    path = WORK / "kinematics_1M.csv"
    if path.exists():
        return path
    WORK.mkdir(parents=True, exist_ok=True)
    i = np.arange(ROWS)
    phase = 2 * np.pi * i / 1000
    data = {
        "time": i * 0.001,
        "theta1": 0.3 * np.sin(phase), "theta2": 0.5 * np.sin(phase - 0.6),
        "omega1": 1.9 * np.cos(phase), "omega2": 3.1 * np.cos(phase - 0.6),
        "alpha1": -11.9 * np.sin(phase), "alpha2": -15.5 * np.sin(phase - 0.6),
        "hip_ax": 0.5 * np.sin(2 * phase), "hip_ay": np.cos(2 * phase),
        "beta2": 0.3 + 0.1 * np.sin(phase),
        "F1": 150 + 20 * np.sin(phase), "F2": 400 + 50 * np.cos(phase),
    }
    pl.DataFrame({c: data[c] for c in COLUMNS}).write_csv(path)
    return path


def best_of(runs, work):
    times = []
    for _ in range(runs):
        start = time.perf_counter()
        work()
        times.append(time.perf_counter() - start)
    return min(times)


def main():
    runs = int(sys.argv[1]) if len(sys.argv) > 1 else 3
    subprocess.run(["cargo", "build", "--quiet", "--release", "-p", "knee-cli"], cwd=ROOT, check=True)
    knee = ROOT / "target" / "release" / "knee"
    source = kinematics_file()
    out = WORK / "out.csv"
    size = source.stat().st_size / 1e6
    print(f"{ROWS} rows, {len(COLUMNS)} columns, {size:.0f} MB; best of {runs}\n")
    results = [
        ("knee evaluate (read, evaluate, write the 12 columns of outputs)",
         lambda: subprocess.run([str(knee), "evaluate", str(source), "-o", str(out)], check=True)),
        ("pandas 3: read_csv + to_csv",
         lambda: pd.read_csv(source).to_csv(out, index=False)),
        ("polars 2: read_csv + write_csv",
         lambda: pl.read_csv(source).write_csv(out)),
    ]
    print("| | seconds | rows per second |")
    print("|---|---|---|")
    for label, work in results:
        seconds = best_of(runs, work)
        print(f"| {label} | {seconds:.2f} | {ROWS / seconds / 1e6:.2f} M |", flush=True)


if __name__ == "__main__":
    main()
