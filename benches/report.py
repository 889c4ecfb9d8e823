"""Summarises `cargo bench -p build-fmu --bench knee` from target/criterion: medians with
their confidence intervals, and the ratios of the performance targets.

    cargo bench -p build-fmu --bench knee && python3 benches/report.py
"""

import json
import os
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CRITERION = Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target")) / "criterion"


def median(*parts):
    path = CRITERION.joinpath(*parts, "new", "estimates.json")
    est = json.loads(path.read_text())["median"]
    return est["point_estimate"], est["confidence_interval"]["lower_bound"], est["confidence_interval"]["upper_bound"]


def fmt_ns(v):
    return f"{v:.1f} ns" if v < 1e4 else (f"{v / 1e3:.1f} us" if v < 1e7 else f"{v / 1e6:.1f} ms")


def main():
    rows = {
        "(a) one evaluation": median("a_evaluate"),
        "(b) step: SetReal of all inputs, DoStep, GetReal x2": median("b_step_set11_dostep_get2"),
        "(b') Model Exchange: SetTime, SetReal of all inputs, GetReal x2": median("b_me_settime_set11_get2"),
        "(c) instantiate + initialize + free": median("c_instantiate_initialize_free"),
        "(d) batch of 100 000 evaluations": median("d_batch", "evaluate_100k"),
        "(e) knee evaluate, 1M rows: parse": median("e_knee_evaluate_1M_rows", "parse"),
        "(e) knee evaluate, 1M rows: model": median("e_knee_evaluate_1M_rows", "model"),
        "(e) knee evaluate, 1M rows: format": median("e_knee_evaluate_1M_rows", "format"),
        "(e) knee evaluate, 1M rows: one pass (read, parse, evaluate, format)":
            median("e_knee_evaluate_1M_rows", "one_pass"),
    }
    print("| benchmark | median | 95 % interval |\n|---|---|---|")
    for name, (m, lo, hi) in rows.items():
        print(f"| {name} | {fmt_ns(m)} | {fmt_ns(lo)} – {fmt_ns(hi)} |")
    a = rows["(a) one evaluation"][0]
    b = rows["(b) step: SetReal of all inputs, DoStep, GetReal x2"][0]
    d = rows["(d) batch of 100 000 evaluations"][0]
    parse, model, fmt = (rows[f"(e) knee evaluate, 1M rows: {p}"][0] for p in ("parse", "model", "format"))
    print()
    print(f"step / evaluation = {b / a:.2f} (target <= 2.0)")
    print(f"batch throughput = {100_000 / d * 1e3:.1f} million samples/s (target >= 20)")
    total = parse + model + fmt
    print(f"knee evaluate split: parse {100 * parse / total:.0f} %, model {100 * model / total:.0f} %, "
          f"format {100 * fmt / total:.0f} %")
    one_pass = rows["(e) knee evaluate, 1M rows: one pass (read, parse, evaluate, format)"][0]
    print(f"knee evaluate in one pass: {1e9 / one_pass:.2f} M rows/s without the file system (target >= 2)")
    shapes = CRITERION / "b_call_shapes"
    if shapes.is_dir():
        print("\n| call shape (b_call_shapes) | median | / (a) |\n|---|---|---|")
        for shape in sorted(p.name for p in shapes.iterdir() if (p / "new").is_dir()):
            m = median("b_call_shapes", shape)[0]
            print(f"| {shape} | {fmt_ns(m)} | {m / a:.2f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
