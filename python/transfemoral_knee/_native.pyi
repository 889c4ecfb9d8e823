"""Type stubs of the extension module (python/src/lib.rs)."""

from typing import Any, Dict, List, Literal, Mapping, Optional, Tuple, Union

import numpy as np
import numpy.typing as npt

FrictionModel = Literal["paper", "relative"]
GrfPoint = Literal["foot_point", "inputs"]

class KneeError(ValueError):
    """An error of the library: the file, the column, variable or row, the
    value, the reason and what to pass instead."""

class Params:
    """The model's parameters (docs/model.md §5; the paper's Table 1 by default):
    masses in kg, lengths in m, inertias about the centre of mass in kg·m²,
    g in m/s², the hip's friction beta1 in N·m·s/rad."""

    m1: float
    r1: float
    I1: float
    L1: float
    m2: float
    r2: float
    I2: float
    L2: float
    g: float
    beta1: float
    friction_model: FrictionModel
    grf_point: GrfPoint
    def __init__(self, **values: Union[float, str]) -> None: ...
    @staticmethod
    def from_mass(mass: float, l1: float, l2: float) -> Params: ...
    @staticmethod
    def from_osim(path: str, leg: Literal["right", "left", "r", "l"] = "right") -> Params: ...
    def validate(self) -> None: ...
    def to_dict(self) -> Dict[str, Union[float, str]]: ...
    def replace(self, **values: Union[float, str]) -> Params: ...

def evaluate_columns(
    params: Params, columns: Mapping[str, Union[npt.NDArray[np.float64], float]], rows: int
) -> Dict[str, npt.NDArray[np.float64]]: ...
def read_trc(path: str) -> Dict[str, Any]: ...
def read_storage(path: str) -> Dict[str, Any]: ...
def read_c3d(path: str, threshold: float = 20.0, lowpass: Optional[float] = None) -> Dict[str, Any]: ...
def read_osim_segments(path: str, leg: str = "right") -> Dict[str, float]: ...
def names() -> Tuple[Tuple[str, ...], Tuple[str, ...]]: ...
def batch_floor_seconds(
    params: Params, columns: Mapping[str, npt.NDArray[np.float64]], rows: int
) -> float: ...
def simulate_swing(
    params: Params,
    beta2: float,
    stiffness: float,
    rest_flexion: float,
    kinematics: Optional[Mapping[str, npt.NDArray[np.float64]]] = None,
    toe_off: Optional[float] = None,
    heel_strike: Optional[float] = None,
    torque: Optional[npt.NDArray[np.float64]] = None,
) -> Dict[str, Any]: ...
def analyze(markers: str, options: Mapping[str, Any]) -> Dict[str, Any]: ...

def tune_loop(trials: List[Dict[str, Any]], max_evaluations: int = 200, step: float = 0.001) -> Dict[str, Any]: ...
