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
   centres of both legs (the origins of the joints' child frames in ground;
   the joints found by the bodies they connect, so that gait2354's knee and
   Rajagopal2016's walker knee are both found)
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

Rajagopal2016's walking trial (its IK setup names a scaled model that
OpenSim's Scale writes; the scaled model is in the data's reference/):

    .venv/bin/python examples/opensim_joint_centres.py \\
        ../shared/data/opensim-rajagopal2016-walk/IK/ik_setup_walk.xml \\
        --model data/opensim-rajagopal2016-walk/reference/subject_scaled_walk.osim -o target/rajagopal
"""

import argparse
import os
from pathlib import Path

import opensim

# The joint-centre markers per leg, in the order the joints are found.
CENTRES = ["HIP", "KNEE", "ANKLE"]


def leg_joints(model, state):
    """The hip, knee and ankle joints of each leg, found by the bodies they
    connect rather than by name (gait2354 calls the knee `knee_r`,
    Rajagopal2016 `walker_knee_r` and gives the femur a second child, the
    patella): from the pelvis (the body the ground's joint carries), a
    leg's hip is a joint whose child body's subtree reaches lowest in the
    default pose (the foot), and its knee and ankle are, at each body down
    the chain, the child joint whose subtree reaches lowest. The right leg
    is the one on OpenSim's +z side."""
    children = {}
    for joint in model.getJointSet():
        parent = joint.getParentFrame().findBaseFrame().getName()
        children.setdefault(parent, []).append(joint)
    ground = model.getGround().getName()
    (root,) = children[ground]
    pelvis = root.getChildFrame().findBaseFrame().getName()

    def lowest(joint):
        """The lowest body origin (ground y, m) in the joint's child subtree."""
        body = joint.getChildFrame().findBaseFrame()
        below = [lowest(j) for j in children.get(body.getName(), [])]
        return min([body.getPositionInGround(state)[1], *below])

    def down(body):
        return min(children[body], key=lowest)

    hips = sorted(children[pelvis], key=lowest)[:2]
    legs = {}
    for hip in hips:
        femur = hip.getChildFrame().findBaseFrame().getName()
        knee = down(femur)
        ankle = down(knee.getChildFrame().findBaseFrame().getName())
        legs[hip.getChildFrame().getPositionInGround(state)[2]] = [hip, knee, ankle]
    left, right = (legs[z] for z in sorted(legs))
    return {"right": right, "left": left}


def run_inverse_kinematics(setup, output, start, end, model_file=None):
    tool = opensim.InverseKinematicsTool(str(setup))
    if model_file is not None:
        tool.setModel(opensim.Model(str(model_file)))
        tool.set_model_file(str(model_file))
    # Paths in the setup are relative to it: OpenSim resolves them from the
    # working directory, so run from the setup's folder.
    here = os.getcwd()
    os.chdir(setup.parent)
    try:
        if not Path(tool.get_model_file()).exists():
            raise SystemExit(f"{setup}: its model_file {tool.get_model_file()} does not exist (relative to the "
                             "setup's folder); run OpenSim's Scale first, or pass the scaled model with --model")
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


def flexion_coordinates(model, chain):
    """The hip's and the knee's flexion coordinate: each joint's first
    coordinate (hip_flexion_r, knee_angle_r), the one its first rotation
    follows in OpenSim's gait models."""
    return [joint.get_coordinates(0) for joint in chain[:2]]


def rotation_axis(model, state, joint, coordinate, step=1e-6):
    """The unit axis, in ground, about which the joint's child body turns
    relative to its parent per unit of the coordinate (a central difference
    of the relative rotation; a coupled joint's own axis at this pose)."""
    import numpy as np
    value = coordinate.getValue(state)
    child = joint.getChildFrame().findBaseFrame()
    rotations = []
    for delta in (step, -step):
        coordinate.setValue(state, value + delta, False)
        model.realizePosition(state)
        r = child.getTransformInGround(state).R()
        rotations.append(np.array([[r.get(i, j) for j in range(3)] for i in range(3)]))
    coordinate.setValue(state, value, False)
    model.realizePosition(state)
    d = rotations[0] @ rotations[1].T
    w = np.array([d[2, 1] - d[1, 2], d[0, 2] - d[2, 0], d[1, 0] - d[0, 1]])
    return w / np.linalg.norm(w)


def flexion_sense(coordinate):
    """+1 where the coordinate grows in flexion (Rajagopal2016's knee_angle_r,
    0 to 120°), −1 where in extension (gait2354's, −120° to 10°): the end
    of its range farther from 0 is flexion."""
    low, high = coordinate.getRangeMin(), coordinate.getRangeMax()
    return 1.0 if abs(high) >= abs(low) else -1.0


def centre_slide(model, state, joint, coordinate, step=1e-6):
    """How far the joint's centre (its child frame's origin) moves in ground
    per unit of the coordinate, m: a central difference."""
    import numpy as np
    value = coordinate.getValue(state)
    points = []
    for delta in (step, -step):
        coordinate.setValue(state, value + delta, False)
        model.realizePosition(state)
        p = joint.getChildFrame().getPositionInGround(state)
        points.append(np.array([p[0], p[1], p[2]]))
    coordinate.setValue(state, value, False)
    model.realizePosition(state)
    return (points[0] - points[1]) / (2 * step)


def write_joint_centres(model_file, ik_file, trc_file, rate):
    model = opensim.Model(str(model_file))
    state = model.initSystem()
    motion = opensim.TimeSeriesTable(str(ik_file))
    labels = motion.getColumnLabels()
    coordinates = model.getCoordinateSet()
    in_degrees = motion.getTableMetaDataAsString("inDegrees").strip().lower() == "yes"
    legs = leg_joints(model, state)
    names = [f"{leg.upper()} {centre}" for leg in legs for centre in CENTRES]
    joints = [joint for chain in legs.values() for joint in chain]
    print("joints: " + ", ".join(f"{n} = {j.getName()}" for n, j in zip(names, joints)))
    # The hip's and the knee's flexion axes, as a point 0.1 m along each
    # axis from the joint centre ("RIGHT HIP AXIS", "RIGHT KNEE AXIS"):
    # `knee analyze` takes the torques about them.
    flexion = {leg: flexion_coordinates(model, chain) for leg, chain in legs.items()}
    axis_names = [f"{leg.upper()} {centre} AXIS" for leg in legs for centre in CENTRES[:2]]
    # Where the knee centre slides with flexion (OpenSim's knees couple
    # translations to the knee angle), the centre moved by its displacement
    # per radian of flexion ("RIGHT KNEE SLIDE"): `knee analyze --compare`
    # reads ID's knee moment, a generalized force, as the moment it holds.
    axis_names += [f"{leg.upper()} KNEE SLIDE" for leg in legs]
    table = opensim.TimeSeriesTableVec3()
    table.setColumnLabels(names + axis_names)
    for i, t in enumerate(motion.getIndependentColumn()):
        row = motion.getRowAtIndex(i)
        for j, label in enumerate(labels):
            coordinate = coordinates.get(label)
            value = row[j]
            if in_degrees and coordinate.getMotionType() == opensim.Coordinate.Rotational:
                value = value * 3.141592653589793 / 180.0
            coordinate.setValue(state, value, False)
        model.realizePosition(state)
        centres = opensim.RowVectorVec3(len(joints) + len(axis_names))
        for k, joint in enumerate(joints):
            centres[k] = joint.getChildFrame().getPositionInGround(state)
        k = len(joints)
        for leg, chain in legs.items():
            for joint, coordinate in zip(chain[:2], flexion[leg]):
                centre = joint.getChildFrame().getPositionInGround(state)
                axis = rotation_axis(model, state, joint, coordinate)
                centres[k] = opensim.Vec3(*(centre[c] + 0.1 * axis[c] for c in range(3)))
                k += 1
        for leg, chain in legs.items():
            knee, coordinate = chain[1], flexion[leg][1]
            slide = centre_slide(model, state, knee, coordinate) * flexion_sense(coordinate)
            centre = knee.getChildFrame().getPositionInGround(state)
            centres[k] = opensim.Vec3(*(centre[c] + slide[c] for c in range(3)))
            k += 1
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


def run_inverse_dynamics(setup, ik_file, output, model_file=None, lowpass=None):
    tool = opensim.InverseDynamicsTool(str(setup))
    here = os.getcwd()
    os.chdir(setup.parent)
    try:
        motion = opensim.TimeSeriesTable(str(ik_file))
        times = motion.getIndependentColumn()
        # The model is the setup's own model_file, or --model's, by name (a
        # model handed over from Python would be freed under the tool).
        if model_file is not None:
            tool.setModelFileName(str(model_file))
        if lowpass is not None:
            tool.setLowpassCutoffFrequency(lowpass)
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
    parser.add_argument("--model", type=Path, help="the scaled model, for IK and ID (default: each setup's model_file)")
    parser.add_argument("--id-lowpass", type=float, metavar="HZ",
                        help="ID's low-pass of the coordinates (default: the ID setup's)")
    parser.add_argument("--inverse-dynamics", metavar="ID_SETUP", type=Path, nargs="?",
                        const=True, help="also run OpenSim's inverse dynamics (default setup: "
                                         "subject01_Setup_InverseDynamics.xml beside the IK setup)")
    args = parser.parse_args()
    setup = args.setup.resolve()
    output = args.output.resolve()
    output.mkdir(parents=True, exist_ok=True)
    model_file, ik_file, rate = run_inverse_kinematics(setup, output, args.start, args.end,
                                                       args.model.resolve() if args.model else None)
    trc_file = output / "joint_centres.trc"
    write_joint_centres(model_file, ik_file, trc_file, rate)
    print(f"wrote {ik_file} and {trc_file}")
    if args.inverse_dynamics:
        id_setup = (setup.parent / "subject01_Setup_InverseDynamics.xml"
                    if args.inverse_dynamics is True else args.inverse_dynamics.resolve())
        model = args.model.resolve() if args.model else None
        print(f"wrote {run_inverse_dynamics(id_setup, ik_file, output, model, args.id_lowpass)}")


if __name__ == "__main__":
    main()
