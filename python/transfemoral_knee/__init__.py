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

from dataclasses import dataclass, field
from typing import Any, Dict, List, Mapping, Optional

import numpy as np

from . import _native
from ._native import KneeError, Params

__all__ = [
    "INPUTS",
    "OUTPUTS",
    "C3d",
    "KneeError",
    "Params",
    "Storage",
    "Trc",
    "evaluate",
    "read_c3d",
    "read_osim_segments",
    "read_storage",
    "read_trc",
    "simulate_swing",
    "Swing",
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
