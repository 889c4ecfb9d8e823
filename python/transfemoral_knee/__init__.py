"""The knee and hip torques of a single-leg transfemoral prosthesis during
walking (Kameni Nteutse & Geletu 2024): the model and the gait-file readers
of the transfemoral-knee project, for numpy, pandas, polars and pyarrow.

The engine is the project's Rust library (the `_native` extension), the same
as the `knee` command and TransfemoralKnee.fmu: `evaluate` gives the
results of `knee evaluate` bit for bit. Units are SI: angles in rad, angular
velocities in rad/s, accelerations in rad/s² and m/s², forces in N, lengths
in m, torques in N·m, power in W.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from typing import Any, Dict, List, Mapping, Optional, Tuple, Union

import numpy as np

from . import _native
from ._native import KneeError, Params

__all__ = [
    "INPUTS",
    "OUTPUTS",
    "Analysis",
    "C3d",
    "KneeError",
    "Params",
    "Storage",
    "Trc",
    "analyze",
    "evaluate",
    "read_c3d",
    "read_osim_segments",
    "read_storage",
    "read_trc",
    "simulate_swing",
    "Swing",
    "tune_controller",
]

#: The model's inputs, in the library's order (beta2, F1, F2, cop_dx and
#: cop_dy may be left out: 0.3 N·m·s/rad and 0).
INPUTS, OUTPUTS = _native.names()


def _params_from_dict(values: Dict[str, Any]) -> Params:
    """Unpickles a Params (its keywords)."""
    return Params(**values)


def _kind(inputs: Any) -> str:
    module = type(inputs).__module__.split(".")[0]
    if module == "pandas" and hasattr(inputs, "columns"):
        return "pandas"
    if module == "polars" and hasattr(inputs, "columns"):
        return "polars"
    if module == "pyarrow" and hasattr(inputs, "column_names"):
        return "pyarrow"
    if isinstance(inputs, np.ndarray) and inputs.dtype.names is not None:
        return "structured"
    if isinstance(inputs, Mapping):
        return "mapping"
    raise TypeError(
        f"inputs of type {type(inputs).__name__}: pass a pandas, polars or pyarrow table, a numpy "
        f"structured array or a mapping of column names to arrays")


def _column(kind: str, inputs: Any, name: str) -> Optional[np.ndarray]:
    """A column as a 1-D float64 numpy array, without a copy where its
    memory already is one (None: no such column)."""
    if kind == "pandas":
        if name not in inputs.columns:
            return None
        values = inputs[name].to_numpy(dtype=np.float64, copy=False)
    elif kind == "polars":
        if name not in inputs.columns:
            return None
        values = inputs.get_column(name).cast(float).to_numpy()
    elif kind == "pyarrow":
        if name not in inputs.column_names:
            return None
        values = inputs.column(name).to_numpy()
    elif kind == "structured":
        if name not in inputs.dtype.names:
            return None
        values = inputs[name]
    else:
        if name not in inputs:
            return None
        values = inputs[name]
    array = np.asarray(values, dtype=np.float64)
    if array.ndim != 1:
        raise KneeError(f"column {name} has shape {array.shape}: a column of one value per row is expected")
    return array


def _rows(kind: str, inputs: Any, columns: Dict[str, np.ndarray]) -> int:
    if kind in ("pandas", "polars"):
        return len(inputs)
    if kind == "pyarrow":
        return inputs.num_rows
    if kind == "structured":
        return len(inputs)
    lengths = {name: len(c) for name, c in columns.items()}
    if len(set(lengths.values())) > 1:
        raise KneeError(f"columns of different lengths: {lengths}; pass columns of one length")
    return next(iter(lengths.values()), 0)


def _result(kind: str, inputs: Any, outputs: Dict[str, np.ndarray], time: Optional[np.ndarray]) -> Any:
    columns = ({"time": time} if time is not None else {}) | outputs
    if kind == "pandas":
        import pandas
        return pandas.DataFrame(columns, index=inputs.index)
    if kind == "polars":
        import polars
        return polars.DataFrame(columns)
    if kind == "pyarrow":
        import pyarrow
        return pyarrow.table(columns)
    if kind == "structured":
        out = np.empty(len(next(iter(columns.values()))), dtype=[(n, np.float64) for n in columns])
        for name, values in columns.items():
            out[name] = values
        return out
    return columns


def evaluate(inputs: Any, params: Optional[Params] = None, *, beta2: Optional[float] = None,
             F1: Optional[float] = None, F2: Optional[float] = None,
             grf_point: Optional[str] = None) -> Any:
    """The model on every row of `inputs`: the knee torque tau2, tau1, the
    hip torque tau_hip, the knee angle and power, and tau2's six components
    (`OUTPUTS`), with the inputs' `time` column first where there is one.

    inputs: a pandas, polars or pyarrow table, a numpy structured array or a
    mapping of names to arrays, with the columns of `INPUTS` (SI units; beta2,
    F1, F2, cop_dx and cop_dy optional). The result is of the same kind (a
    mapping gives a dict of arrays). params: the model's parameters (default:
    the paper's). beta2, F1, F2: one value for every row, over a column of
    that name (as `knee evaluate --beta2`). grf_point: "foot_point" or
    "inputs" (the cop_dx, cop_dy columns), over params'.

    Raises KneeError naming the column, the row and the value: a missing
    column, columns of different lengths, a value that is not finite, a
    parameter out of range.
    """
    params = Params() if params is None else params
    if grf_point is not None:
        params = params.replace(grf_point=grf_point)
    kind = _kind(inputs)
    columns: Dict[str, Any] = {}
    for name in INPUTS:
        column = _column(kind, inputs, name)
        if column is not None:
            columns[name] = column
    for name, value in (("beta2", beta2), ("F1", F1), ("F2", F2)):
        if value is not None:
            columns[name] = float(value)
    arrays = {n: c for n, c in columns.items() if isinstance(c, np.ndarray)}
    rows = _rows(kind, inputs, arrays)
    outputs = _native.evaluate_columns(params, columns, rows)
    return _result(kind, inputs, outputs, _column(kind, inputs, "time"))


@dataclass
class Trc:
    """A marker file (.trc) as OpenSim reads it: `markers` maps each name to
    an (n, 3) array of X, Y, Z in metres (NaN where the file has no value),
    converted from the file's `unit`."""

    data_rate: float
    unit: str
    frames: np.ndarray
    time: np.ndarray
    markers: Dict[str, np.ndarray]

    def to_pandas(self):
        """A DataFrame indexed by time, one column per marker and axis
        ("RKNE X", …), in metres."""
        import pandas
        data = {f"{m} {axis}": xyz[:, k] for m, xyz in self.markers.items() for k, axis in enumerate("XYZ")}
        return pandas.DataFrame(data, index=pandas.Index(self.time, name="time"))


@dataclass
class Storage:
    """An OpenSim storage file (.mot, .sto): `columns` maps each label to its
    values, the first "time" in s; angles in degrees where `in_degrees`."""

    name: str
    in_degrees: bool
    columns: Dict[str, np.ndarray]

    def to_pandas(self):
        import pandas
        return pandas.DataFrame(self.columns)


@dataclass
class C3d:
    """A C3D file: `points` (frames, points, 3) in metres, NaN where the file
    marks a sample invalid, labelled by `point_labels` (a file may repeat a
    label); `analog` (channels, samples) in the units of `analog_units`;
    events (s); and the force plates' force (N), centre of pressure (m) and
    free moment (N·m) in lab axes at the analog rate."""

    point_rate: float
    first_frame: int
    point_unit: str
    point_labels: List[str]
    points: np.ndarray
    analog_rate: float
    analog_labels: List[str]
    analog: np.ndarray
    analog_units: List[str]
    events: List[Dict[str, Any]] = field(default_factory=list)
    plates: List[Dict[str, Any]] = field(default_factory=list)

    def point(self, label: str) -> np.ndarray:
        """The first point of that label, (frames, 3) in metres."""
        if label not in self.point_labels:
            raise KneeError(f"no point {label!r}; the points are {', '.join(self.point_labels)}")
        return self.points[:, self.point_labels.index(label)]


def read_trc(path) -> Trc:
    """Reads a marker file (.trc), as tolerant as OpenSim's reader."""
    return Trc(**_native.read_trc(str(path)))


def read_storage(path) -> Storage:
    """Reads an OpenSim storage file (.mot, .sto)."""
    return Storage(**_native.read_storage(str(path)))


def read_c3d(path, threshold: float = 20.0, lowpass: Optional[float] = None) -> C3d:
    """Reads a C3D file (Intel, DEC or SGI) and its force plates (types 2, 3
    and 4): the centre of pressure where a plate carries at least
    `threshold` N, the plates' channels low-passed at `lowpass` Hz if
    given."""
    return C3d(**_native.read_c3d(str(path), threshold, lowpass))


def read_osim_segments(path, leg: str = "right") -> Dict[str, float]:
    """One leg's planar segment values of an OpenSim model (.osim), as
    `knee analyze --osim` reads them: m1, m2 (kg), r1, r2, L1, L2 (m), I1,
    I2 (kg·m²) and the model's body_mass (kg). `Params.from_osim` makes
    parameters of them."""
    return _native.read_osim_segments(str(path), leg)


@dataclass
class Swing:
    """A passive swing (`simulate_swing`): `time` (s after toe-off) and
    `flexion` (knee flexion, deg) on the integrator's grid; `figures` and
    the record's `recorded`: peak_flexion_deg, peak_time_s,
    flexion_at_heel_strike_deg, full_extension_time_s (None: not before
    heel strike); rmse_deg and max_error_deg against the recorded knee
    angle at its samples."""

    time: np.ndarray
    flexion: np.ndarray
    figures: Dict[str, Optional[float]]
    recorded: Dict[str, Optional[float]]
    rmse_deg: float
    max_error_deg: float


def simulate_swing(kinematics: Any = None, toe_off: Optional[float] = None, heel_strike: Optional[float] = None,
                   params: Optional[Params] = None, *, beta2: float = 1.5, stiffness: float = 0.0,
                   rest_flexion: float = 0.0, torque: Optional[np.ndarray] = None) -> Swing:
    """The passive swing of `knee swing` (docs/forward-dynamics.md): the
    shank let go at toe-off with the record's angle and velocity, swung
    under the recorded thigh to heel strike by the plant (the knee's damper
    beta2 in N·m·s/rad, a spring of `stiffness` N·m/rad about
    `rest_flexion` rad, the extension stop), integrated with the library's
    RK4 and its events; `torque` (N·m, one value per swing sample) drives
    the knee.

    Without `kinematics`, Winter's record with its detected toe-off and heel
    strike. Otherwise a table or mapping with the columns time, theta1,
    theta2, omega1, omega2, alpha1, alpha2, hip_ax, hip_ay (such as
    `knee inputs` or `knee analyze`'s inputs.csv) and the swing's
    `toe_off` and `heel_strike` times, s. params: the segments and friction
    model (default: the paper's with the knee-damper form, "relative", as
    `knee swing`).
    """
    params = Params(friction_model="relative") if params is None else params
    columns = None
    if kinematics is not None:
        kind = _kind(kinematics)
        columns = {}
        for name in ("time",) + INPUTS[:8]:
            column = _column(kind, kinematics, name)
            if column is not None:
                columns[name] = np.ascontiguousarray(column)
    if torque is not None:
        torque = np.ascontiguousarray(torque, dtype=np.float64)
    return Swing(**_native.simulate_swing(params, float(beta2), float(stiffness), float(rest_flexion), columns,
                                          toe_off, heel_strike, torque))


@dataclass
class Analysis:
    """A trial analysed (`analyze`), what `knee analyze` writes:

    - `inputs`: the model's inputs per frame (inputs.csv: time, then
      `INPUTS`), `torques`: its outputs (torques.csv: time, then `OUTPUTS`),
      taken about the flexion axes where the trial has them; dicts of
      float64 arrays, SI units.
    - `stride`: the stride at 0, 1, …, 100 % (stride.csv: percent,
      knee_torque, hip_torque (N·m, or N·m/kg with `_per_kg`),
      knee_flexion_deg, F1, F2 (N), and OpenSim's moments where compared);
      None without a complete stride.
    - `summary`: summary.json as a dict (the trial's axes, the parameters,
      the events, the strides, the RMSEs per phase in N·m).
    - `params`: the parameters the model ran with; `notes`: what was
      detected or changed, with the keyword that changes it.
    - `reference`: OpenSim's knee and hip moments at the frames in the
      model's senses (NaN outside the reference's time range), with its
      `file`; None without `compare`.
    """

    inputs: Dict[str, np.ndarray]
    torques: Dict[str, np.ndarray]
    stride: Optional[Dict[str, np.ndarray]]
    summary: Dict[str, Any]
    params: Params
    notes: List[str]
    reference: Optional[Dict[str, Any]]

    @property
    def events(self) -> List[Tuple[str, float]]:
        """The gait events: ("heel strike" or "toe-off", time in s)."""
        return [(kind, time) for kind, time in self.summary["events"]]

    @property
    def strides(self) -> List[Dict[str, float]]:
        """Each complete stride: heel_strike, toe_off, next_heel_strike (s),
        stance_percent."""
        return self.summary["strides"]

    @property
    def knee_rmse(self) -> Optional[Dict[str, Optional[float]]]:
        """The knee torque's RMSE against the reference, N·m: stride,
        stance, swing and frames (all frames)."""
        return self.summary["knee_rmse"]

    @property
    def hip_rmse(self) -> Optional[Dict[str, Optional[float]]]:
        return self.summary["hip_rmse"]

    @property
    def body_mass(self) -> Optional[float]:
        return self.summary["body_mass"]

    def to_pandas(self, table: str = "torques"):
        """One of the tables ("inputs", "torques", "stride") as a pandas
        DataFrame."""
        import pandas
        tables = {"inputs": self.inputs, "torques": self.torques, "stride": self.stride}
        if table not in tables:
            raise KneeError(f"table {table!r}: expected one of {', '.join(tables)}")
        if tables[table] is None:
            raise KneeError("no stride table: the trial has no complete stride of the leg")
        return pandas.DataFrame(tables[table])


PathLike = Union[str, "os.PathLike[str]"]


def _path(value: Optional[PathLike]) -> Optional[str]:
    return None if value is None else os.fspath(value)


def analyze(markers: PathLike, *, grf: Optional[PathLike] = None, external_loads: Optional[PathLike] = None,
            osim: Optional[PathLike] = None, mass: Optional[float] = None, leg: str = "right",
            hip: Optional[str] = None, knee: Optional[str] = None, ankle: Optional[str] = None,
            hip_axis: Optional[str] = None, knee_axis: Optional[str] = None, axes: bool = True,
            marker_unit: Optional[str] = None, grf_force: Optional[str] = None, beta2: float = 0.0,
            compare: Optional[PathLike] = None, per_kg: bool = False, events_from_force: bool = False,
            no_force: bool = False, stride: int = 1, vertical: Optional[str] = None,
            forward: Optional[str] = None, fill_gaps: int = 0, filter: Union[bool, str] = True,
            grf_lowpass: Optional[float] = None, force_threshold: float = 20.0,
            start: Optional[float] = None, end: Optional[float] = None,
            overrides: Optional[Mapping[str, Union[float, str]]] = None) -> Analysis:
    """A gait lab's trial analysed as `knee analyze` does (the same library
    call; its files' values bit for bit), returned as an `Analysis`.

    markers: the joint centres: an OpenSim .trc with the leg's hip, knee
    and ankle centres (examples/opensim_joint_centres.py writes one from
    OpenSim's IK), a C3D (its usual joint-centre names, plates and events),
    or sagittal markers (Winter's Table A.1, or CSV with hip_x, hip_y, …).
    grf: an OpenSim .mot/.sto of ground reaction forces (default: the
    `external_loads` file's datafile); external_loads: an ExternalLoads
    .xml, whose force set on the leg's foot is used; grf_force: the foot's
    force columns by prefix instead (e.g. "ground_force_v"). osim: a scaled
    OpenSim model whose bodies give the segments, or mass: the body mass in
    kg (Winter's fractions); without either, a C3D's body mass, else the
    paper's segments; the lengths are always the markers'. overrides:
    single parameters over those (the keywords of `Params`, e.g. {"m1":
    8.0, "friction_model": "relative"}). leg: "right" or "left"; hip, knee,
    ankle: the joint-centre markers; hip_axis, knee_axis: markers on the
    flexion axes (default: "<centre> AXIS" where the file has them; axes=False:
    the lab's medio-lateral axis); marker_unit: "mm", "cm" or "m" over the
    file's. beta2: the knee's friction, N·m·s/rad (0: the limb's own joint).
    compare: OpenSim's inverse dynamics (.sto) to compare with. per_kg: the
    stride's torques per kg. events_from_force: the events from the force
    even where a C3D has them. no_force: analyse without a ground reaction
    force (right in swing only). stride: which complete stride (1 = the
    first). vertical, forward: the lab's axes ("+y", "-x", …; default:
    detected). fill_gaps: interpolate gaps of up to this many frames.
    filter: what the 6 Hz zero-lag low-pass smooths: "segments" (the
    segment angles and the hip's position, as OpenSim's inverse dynamics
    filters its coordinates; True, the default), "centres" (the joint
    centres, Winter's practice) or "none" (False). grf_lowpass: the
    force's low-pass, Hz (default none, as OpenSim's ID). force_threshold:
    the events' vertical-force threshold, N. start, end: the time window, s.

    Raises KneeError with the file, the column or marker, the value, the
    reason and the keyword that changes it.
    """
    options = {
        "leg": leg, "hip": hip, "knee": knee, "ankle": ankle, "hip_axis": hip_axis, "knee_axis": knee_axis,
        "axes": axes, "marker_unit": marker_unit, "grf": _path(grf), "external_loads": _path(external_loads),
        "grf_force": grf_force, "osim": _path(osim), "mass": mass,
        "overrides": None if overrides is None else dict(overrides), "beta2": beta2, "compare": _path(compare),
        "events_from_force": events_from_force, "no_force": no_force, "stride": stride, "per_kg": per_kg,
        "vertical": vertical, "forward": forward, "fill_gaps": fill_gaps, "filter": filter,
        "grf_lowpass": grf_lowpass, "force_threshold": force_threshold, "start": start, "end": end,
    }
    result = _native.analyze(os.fspath(markers), options)
    summary_json = result.pop("summary_json")
    return Analysis(summary=json.loads(summary_json), **result)


#: The plant's segment parameters a `knee analyze` summary gives.
_SEGMENTS = ("m1", "r1", "I1", "L1", "m2", "r2", "I2", "L2")


def _loop_trial(folder: PathLike) -> Dict[str, Any]:
    """A `knee analyze` output folder as the loop takes it: its inputs.csv
    as the record, its complete strides, its subject's segments, body mass
    and force (the library splits the strides as `knee analyze --loop
    --tune` does)."""
    folder = os.fspath(folder)
    with open(os.path.join(folder, "summary.json")) as f:
        summary = json.load(f)
    record = os.path.join(folder, "inputs.csv")
    with open(record) as f:
        header = f.readline().strip().split(",")
    p = summary["parameters"]
    return {
        "record": record,
        "strides": [(s["heel_strike"], s["next_heel_strike"]) for s in summary["strides"]],
        "params": Params(**{k: float(p[k]) for k in _SEGMENTS}),
        "body_mass": summary.get("body_mass"),
        "force": "F2" in header,
    }


def _tune(folders: List[str], max_evaluations: int) -> Dict[str, Any]:
    result = _native.tune_loop([_loop_trial(f) for f in folders], max_evaluations=max_evaluations)
    for folder, scores in zip(folders, result["trials"]):
        scores["folder"] = folder
    return result


def tune_controller(trials: Any, *, population: bool = False, client: Any = None,
                    max_evaluations: int = 200) -> Any:
    """KneeController's phase-based mode fitted through the closed loop, as
    `knee analyze --loop --tune` fits it (the same library call):
    phase_stiffness, phase_damping, reference_scale and reference_shift, by
    Nelder–Mead on the knee angle's RMSE from the defaults, at most
    `max_evaluations` loops, no randomness.

    trials: one `knee analyze` output folder or a list of them (each with
    inputs.csv and summary.json; its first half of complete strides is
    fitted, the rest judged, one stride both). population=False: one fit
    per trial, a list of results (one dict for one folder); with `client`
    (a `dask.distributed.Client`, or a scheduler's address) the trials are
    fitted as Dask tasks, the same results from a laptop's LocalCluster or
    a cluster's scheduler. population=True: one fit for all the trials
    together (their mean RMSE), a dict.

    Each result: parameters (name → value, KneeController's variables),
    start_rmse_deg and rmse_deg (the objective before and after), the
    evaluations, and per trial its folder, the fitted and judged windows,
    rmse_fitted_deg, rmse_judged_deg and judged_is_fitted (the trial had
    one stride: that error is the fit's own, not a prediction).
    """
    single = isinstance(trials, (str, os.PathLike))
    folders = [os.fspath(trials)] if single else [os.fspath(t) for t in trials]
    if population:
        return _tune(folders, max_evaluations)
    if client is None:
        results = [_tune([f], max_evaluations) for f in folders]
    else:
        if isinstance(client, str):
            from dask.distributed import Client
            client = Client(client)
        futures = client.map(_tune, [[f] for f in folders], max_evaluations=max_evaluations, pure=False)
        results = client.gather(futures)
    return results[0] if single else results
