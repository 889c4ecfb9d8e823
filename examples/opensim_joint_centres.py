"""Joint centres of a marker trial from OpenSim's own inverse kinematics, as a
marker file `knee analyze` reads.

A gait trial whose markers are clusters on the thigh and shank (OpenSim's
subject01_walk1) has no marker at the hip, knee or ankle joint centre: they
come from the scaled model's pose. This script uses OpenSim's Python API
(PyPI `opensim`) to

1. run the trial's inverse kinematics with its setup file, over the whole
   marker record unless --start/--end narrow it (the shipped setup stops at
   1.6 s, before the right stride ends);
2. place the model in every IK frame and write the hip, knee and ankle joint
   centres of both legs (the origins of the joints' child frames in ground)
   as `<output>/joint_centres.trc`, in metres, with the marker names `knee
   analyze` looks for by default (RIGHT HIP, RIGHT KNEE, RIGHT ANKLE, LEFT
   ...);
3. with --inverse-dynamics, run OpenSim's inverse dynamics on that IK result
   with the trial's setup file (its 6 Hz coordinate filter and external
   loads) and write `<output>/inverse_dynamics.sto`, the reference `knee
   analyze --compare` plots beside the knee model.

    .venv/bin/python examples/opensim_joint_centres.py \\
        data/opensim-subject01/subject01_Setup_IK.xml -o target/subject01 --inverse-dynamics
    target/release/knee analyze --markers target/subject01/joint_centres.trc \\
        --grf data/opensim-subject01/subject01_walk1_grf.mot \\
        --external-loads data/opensim-subject01/subject01_walk1_grf.xml \\
        --osim data/opensim-subject01/subject01_simbody.osim --leg right \\
        --compare target/subject01/inverse_dynamics.sto -o target/subject01/knee
"""

import argparse
import os
from pathlib import Path

import opensim

# Joint-centre marker per joint of the model (gait2354 names) and leg.
JOINTS = {
    "right": {"HIP": "hip_r", "KNEE": "knee_r", "ANKLE": "ankle_r"},
    "left": {"HIP": "hip_l", "KNEE": "knee_l", "ANKLE": "ankle_l"},
}


def run_inverse_kinematics(setup, output, start, end):
    tool = opensim.InverseKinematicsTool(str(setup))
    # Paths in the setup are relative to it: OpenSim resolves them from the
    # working directory, so run from the setup's folder.
    here = os.getcwd()
    os.chdir(setup.parent)
    try:
        model = opensim.Model(tool.get_model_file())
        markers = opensim.TimeSeriesTableVec3(tool.get_marker_file())
        times = markers.getIndependentColumn()
        tool.setModel(model)
        tool.setStartTime(times[0] if start is None else start)
        tool.setEndTime(times[-1] if end is None else end)
        ik_file = output / "ik.mot"
        tool.setOutputMotionFileName(str(ik_file))
        tool.set_results_directory(str(output))
        if not tool.run():
            raise SystemExit("OpenSim's inverse kinematics failed")
        rate = markers.getTableMetaDataAsString("DataRate")
        return Path(tool.get_model_file()).resolve(), ik_file, rate
    finally:
        os.chdir(here)


def write_joint_centres(model_file, ik_file, trc_file, rate):
    model = opensim.Model(str(model_file))
    state = model.initSystem()
    motion = opensim.TimeSeriesTable(str(ik_file))
    labels = motion.getColumnLabels()
    coordinates = model.getCoordinateSet()
    in_degrees = motion.getTableMetaDataAsString("inDegrees").strip().lower() == "yes"
    names = [f"{leg.upper()} {joint}" for leg, joints in JOINTS.items() for joint in joints]
    joints = [model.getJointSet().get(j) for joints in JOINTS.values() for j in joints.values()]
    table = opensim.TimeSeriesTableVec3()
    table.setColumnLabels(names)
    for i, t in enumerate(motion.getIndependentColumn()):
        row = motion.getRowAtIndex(i)
        for j, label in enumerate(labels):
            coordinate = coordinates.get(label)
            value = row[j]
            if in_degrees and coordinate.getMotionType() == opensim.Coordinate.Rotational:
                value = value * 3.141592653589793 / 180.0
            coordinate.setValue(state, value, False)
        model.realizePosition(state)
        centres = opensim.RowVectorVec3(len(joints))
        for k, joint in enumerate(joints):
            centres[k] = joint.getChildFrame().getPositionInGround(state)
        table.appendRow(t, centres)
    table.addTableMetaDataString("DataRate", rate)
    table.addTableMetaDataString("Units", "m")
    # The adapter writes the path it is given into the header: give it the name.
    here = os.getcwd()
    os.chdir(trc_file.parent)
    try:
        opensim.TRCFileAdapter.write(table, trc_file.name)
    finally:
        os.chdir(here)


def run_inverse_dynamics(setup, ik_file, output):
    tool = opensim.InverseDynamicsTool(str(setup))
    here = os.getcwd()
    os.chdir(setup.parent)
    try:
        motion = opensim.TimeSeriesTable(str(ik_file))
        times = motion.getIndependentColumn()
        # The model is the setup's own model_file (a model handed over from
        # Python would be freed under the tool).
        tool.setCoordinatesFileName(str(ik_file))
        tool.setStartTime(times[0])
        tool.setEndTime(times[-1])
        tool.setResultsDir(str(output))
        tool.setOutputGenForceFileName("inverse_dynamics.sto")
        if not tool.run():
            raise SystemExit("OpenSim's inverse dynamics failed")
    finally:
        os.chdir(here)
    return output / "inverse_dynamics.sto"


def main():
    # OpenSim logs to opensim.log in the working directory, the setup's
    # folder here: keep the log on the console only.
    opensim.Logger.removeFileSink()
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("setup", type=Path, help="the trial's IK setup (.xml)")
    parser.add_argument("-o", "--output", type=Path, required=True, help="output folder")
    parser.add_argument("--start", type=float, help="first time, s (default: the marker file's)")
    parser.add_argument("--end", type=float, help="last time, s (default: the marker file's)")
    parser.add_argument("--inverse-dynamics", metavar="ID_SETUP", type=Path, nargs="?",
                        const=True, help="also run OpenSim's inverse dynamics (default setup: "
                                         "subject01_Setup_InverseDynamics.xml beside the IK setup)")
    args = parser.parse_args()
    setup = args.setup.resolve()
    output = args.output.resolve()
    output.mkdir(parents=True, exist_ok=True)
    model_file, ik_file, rate = run_inverse_kinematics(setup, output, args.start, args.end)
    trc_file = output / "joint_centres.trc"
    write_joint_centres(model_file, ik_file, trc_file, rate)
    print(f"wrote {ik_file} and {trc_file}")
    if args.inverse_dynamics:
        id_setup = (setup.parent / "subject01_Setup_InverseDynamics.xml"
                    if args.inverse_dynamics is True else args.inverse_dynamics.resolve())
        print(f"wrote {run_inverse_dynamics(id_setup, ik_file, output)}")


if __name__ == "__main__":
    main()
