"""A faster motion from Rajagopal2016's walk, to measure what the filter
does where the torque is mostly inertia: the committed IK motion with its
time divided by SPEED and the foot locked to the shank (ankle, subtalar
and mtp at 0), the ground reaction force on the same time base, OpenSim's
inverse dynamics on it (its 6 Hz coordinate filter), the joint centres of
the model posed by it; then `knee analyze` against that ID with each of
its filters. At SPEED 1 the rows are docs/real-data.md's "against ID with
the foot locked".

    .venv/bin/python examples/opensim_fast_motion.py 1 2 3 [-o target/fast-motion]
"""

import argparse
import importlib.util
import re
import shutil
import subprocess
from pathlib import Path

import opensim

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "data" / "opensim-rajagopal2016-walk"
MODEL = DATA / "reference" / "subject_scaled_walk.osim"
FOOT = ["ankle_angle_r", "subtalar_angle_r", "mtp_angle_r"]


def example():
    spec = importlib.util.spec_from_file_location("opensim_joint_centres", ROOT / "examples" / "opensim_joint_centres.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def faster(speed, out):
    """The motion, force and ID of the walk played `speed` times faster."""
    joint_centres = example()
    opensim.Logger.setLevelString("error")
    table = opensim.TimeSeriesTable(str(DATA / "reference" / "ik_walk.mot"))
    for label in FOOT:
        column = table.updDependentColumn(label)
        for i in range(column.size()):
            column[i] = 0.0
    times = table.getIndependentColumn()
    for i in range(len(times)):
        table.setIndependentValueAtIndex(i, times[i] / speed)
    opensim.STOFileAdapter.write(table, str(out / "ik.mot"))
    lines = (DATA / "ExpData" / "grf_walk.mot").read_text().splitlines()
    end = next(i for i, line in enumerate(lines) if line.strip() == "endheader") + 2
    with open(out / "grf.mot", "w") as f:
        f.write("\n".join(lines[:end]) + "\n")
        for line in lines[end:]:
            cells = line.split("\t")
            f.write("\t".join([repr(float(cells[0]) / speed)] + cells[1:]) + "\n")
    loads = (DATA / "ID" / "grf_walk.xml").read_text().replace("../ExpData/grf_walk.mot", str(out / "grf.mot"))
    loads = re.sub(r"<external_loads_model_kinematics_file>.*?</external_loads_model_kinematics_file>",
                   "<external_loads_model_kinematics_file />", loads)
    (out / "grf.xml").write_text(loads)
    setup = (DATA / "ID" / "id_setup_walk.xml").read_text().replace(
        "<external_loads_file>grf_walk.xml", f"<external_loads_file>{out / 'grf.xml'}")
    (out / "id_setup.xml").write_text(setup)
    sto = joint_centres.run_inverse_dynamics(out / "id_setup.xml", out / "ik.mot", out, MODEL, 6)
    joint_centres.write_joint_centres(MODEL, out / "ik.mot", out / "joint_centres.trc", str(100 * speed))
    return sto


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("speeds", type=float, nargs="+")
    p.add_argument("-o", "--output", type=Path, default=ROOT / "target" / "fast-motion")
    p.add_argument("--knee", type=Path, default=ROOT / "target" / "release" / "knee")
    args = p.parse_args()
    for speed in args.speeds:
        out = args.output / f"x{speed:g}"
        shutil.rmtree(out, ignore_errors=True)
        out.mkdir(parents=True)
        sto = faster(speed, out)
        for filtering in ["centres", "segments"]:
            run = subprocess.run([args.knee, "analyze", "--markers", out / "joint_centres.trc", "--grf", out / "grf.mot",
                                  "--external-loads", out / "grf.xml", "--osim", MODEL, "--leg", "right",
                                  "--compare", sto, "--filter", filtering, "-o", out / filtering],
                                 capture_output=True, text=True, check=True)
            for line in run.stdout.splitlines():
                if "RMSE" in line:
                    print(f"x{speed:g} --filter {filtering}: {line.split(': ', 1)[0].split(' vs ')[0]}: "
                          f"{line.split('RMSE ', 1)[1]}")


if __name__ == "__main__":
    main()
