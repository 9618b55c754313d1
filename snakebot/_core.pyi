"""Hand-written stub of the compiled core (cpp/bind_sim.cpp); tests/test_stub.py checks it."""

from enum import Enum

import numpy as np
import numpy.typing as npt

class Solver(Enum):
    STEP = ...
    QUICKSTEP = ...

class RollingModel(Enum):
    ROWS = ...
    TORQUE = ...
    NONE = ...

class SimParams:
    segments: int
    radius: float
    mass: float
    angle_limit: float
    servo_gain: float
    max_torque: float
    friction_mu: float
    rolling_friction: float
    rolling_model: RollingModel
    contact_erp: float
    contact_cfm: float
    self_collision: bool
    gravity: float
    erp: float
    cfm: float
    solver: Solver
    substeps: int
    iterations: int
    seed: int
    step_memory_reserve: int
    initial_heading: float
    control_steps: int
    control_dt: float
    max_speed: float
    max_joint_gap: float
    def __init__(self) -> None: ...
    def check(self) -> None: ...

class TrialResult:
    @property
    def fitness(self) -> float: ...
    @property
    def displacement(self) -> float: ...
    @property
    def dx(self) -> float: ...
    @property
    def dy(self) -> float: ...
    @property
    def direction_deg(self) -> float: ...
    @property
    def valid(self) -> bool: ...
    @property
    def reason(self) -> str: ...
    @property
    def physics_steps(self) -> int: ...
    @property
    def ode_messages(self) -> int: ...
    @property
    def cpu_seconds(self) -> float: ...
    @property
    def recorded(self) -> bool: ...
    def trajectory(self, segments: int) -> npt.NDArray[np.float64]: ...
    def ground_contacts(self, segments: int) -> npt.NDArray[np.bool_]: ...
    def joint_angles(self, segments: int) -> npt.NDArray[np.float64]: ...

def simulate(
    pitch: npt.NDArray[np.float64],
    yaw: npt.NDArray[np.float64],
    params: SimParams,
    damaged: list[int] = ...,
    record: bool = ...,
) -> TrialResult: ...
def simulate_batch(
    pitches: npt.NDArray[np.float64],
    yaws: npt.NDArray[np.float64],
    params: SimParams,
    damaged: list[int] = ...,
) -> list[TrialResult]: ...
def ode_version() -> str: ...
def ode_double_precision() -> bool: ...
def ode_error_self_test() -> str: ...
