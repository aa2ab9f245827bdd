"""Type stubs of the compiled module ``redres._redres`` (re-exported by ``redres``)."""

import os
from typing import Any, Dict, List, Optional, Sequence, Tuple, Union, overload

import numpy as np
import numpy.typing as npt

__version__: str

ArrayLike = npt.ArrayLike
Branch = Tuple[int, int, int]
Path = Union[str, "os.PathLike[str]"]

class RedresError(ValueError):
    """Bad input or a library failure; the message names what and where."""

class Arm:
    """The arm: link lengths d1..d4 (mm), base, tool, joint offsets and directions, and
    joint limits (rad).

    Poses are the tool centre point (TCP) in the world: a (4, 4) homogeneous transform or
    ``[x, y, z, roll, pitch, yaw]`` (mm, rad; R = Rz(yaw) Ry(pitch) Rx(roll)). FK is
    ``base @ T_0_7(direction * q + offset) @ tool``; joints are the user's.
    """

    def __init__(
        self,
        geometry: Optional[ArrayLike] = None,
        *,
        tool: Optional[ArrayLike] = None,
        base: Optional[ArrayLike] = None,
        joint_offsets: Optional[ArrayLike] = None,
        joint_directions: Optional[Sequence[int]] = None,
        limits: Optional[Union[ArrayLike, Sequence[Optional[Sequence[float]]]]] = None,
        link_radii: Optional[Sequence[float]] = None,
    ) -> None: ...
    @property
    def link_radii(self) -> Tuple[float, float, float, float, float]:
        """The link capsules' radii, mm: (O-S, S-A, A-E, E-W, W-TCP) (default 2 each)."""
    def clearance(
        self,
        q: ArrayLike,
        obstacles: Optional[Sequence[Dict[str, Any]]] = None,
        *,
        ignore_pairs: Optional[Sequence[Sequence[str]]] = None,
        self_collision: bool = True,
    ) -> Tuple[float, Tuple[str, str], Tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]]:
        """Least signed distance (mm) of the link capsules at q to the obstacles (the
        ``[[obstacles]]`` tables as dicts) and between non-adjacent links: (distance,
        (link, "obstacles[i]" or link), (witness on the link, witness on the other))."""
    @staticmethod
    def from_toml(path: Path) -> "Arm":
        """The arm of a ``[robot]`` section, or of a whole plan config."""
    @property
    def is_calibrated(self) -> bool:
        """Whether the arm has a true chain apart from its nominal arm (FK, Jacobian, IK
        and recover are then the chain's)."""
    def nominal(self) -> "Arm":
        """The nominal (fitted ideal) arm; the arm itself when not calibrated."""
    @property
    def geometry(self) -> Tuple[float, float, float, float]:
        """(d1, d2, d3, d4), mm (the nominal arm's on a calibrated robot)."""
    @property
    def tool(self) -> npt.NDArray[np.float64]:
        """(4, 4): the TCP in frame {7} (origin W)."""
    @property
    def base(self) -> npt.NDArray[np.float64]:
        """(4, 4): frame {0} in the world."""
    @property
    def joint_offsets(self) -> npt.NDArray[np.float64]:
        """(7,), rad: model joint i = direction_i * q_i + offset_i."""
    @property
    def joint_directions(self) -> List[int]:
        """7 signs, 1 or -1."""
    @property
    def limits(self) -> npt.NDArray[np.float64]:
        """(7, 2) array of [min, max] per joint, rad; [-inf, inf] for a continuous joint."""
    def fk(self, q: ArrayLike, *, wrist: bool = False) -> npt.NDArray[np.float64]:
        """q (7,) -> T of the TCP (4, 4); q (N, 7) -> (N, 4, 4). ``wrist=True``: frame {7}."""
    def jacobian(self, q: ArrayLike) -> npt.NDArray[np.float64]:
        """q (7,) -> J (6, 7) at the TCP in the world; q (N, 7) -> (N, 6, 7).
        Rows 0-2 angular, 3-5 linear (mm/rad)."""
    @overload
    def manipulability(self, q: Sequence[float]) -> float: ...
    @overload
    def manipulability(self, q: ArrayLike) -> Union[float, npt.NDArray[np.float64]]: ...
    def ik(
        self,
        pose: ArrayLike,
        phi: float,
        branch: Optional[Sequence[int]] = None,
        *,
        seed: Optional[ArrayLike] = None,
        out: Optional[npt.NDArray[np.float64]] = None,
    ) -> npt.NDArray[np.float64]:
        """The joints (7,) for TCP pose T at redundancy angle phi on branch (default
        (1, 1, 1)), each the representative within its limits nearest seed (default 0);
        written into ``out`` (C-contiguous float64 (7,)) and returned when given."""
    def ik_all(
        self,
        pose: ArrayLike,
        phi: float,
        *,
        seed: Optional[ArrayLike] = None,
        out: Optional[npt.NDArray[np.float64]] = None,
    ) -> npt.NDArray[np.float64]:
        """(8, 7): all branches at phi, rows in the order of ``Arm.branches()``; NaN rows
        where a joint has no angle within its limits; into ``out`` (8, 7) when given."""
    def ik_batch(
        self,
        poses: ArrayLike,
        phis: Union[float, ArrayLike],
        branch: Optional[Sequence[int]] = None,
        *,
        out: Optional[npt.NDArray[np.float64]] = None,
    ) -> Tuple[npt.NDArray[np.float64], npt.NDArray[np.bool_]]:
        """Ts (N, 4, 4) or (N, 6), phis (N,) -> Q (N, 7) (NaN rows where not ok), ok (N,);
        Q is ``out`` (C-contiguous float64 (N, 7)) when given."""
    def feasible_phi(self, pose: ArrayLike) -> List[Tuple[float, float]]:
        """Feasible phi as closed intervals within [-pi, pi]."""
    def singular_phis(self, pose: ArrayLike) -> List[Dict[str, Any]]:
        """Dicts with phi, condition (1-4), type ('I'/'II'), branches."""
    def singular_set(self, pose: ArrayLike) -> Dict[str, Any]:
        """{'singular_phis': [...], 'pose_conditions': [...]}."""
    def recover(self, q: ArrayLike) -> Tuple[npt.NDArray[np.float64], float, Branch]:
        """(T of the TCP, phi, branch) of a joint vector."""
    @staticmethod
    def branches() -> List[Branch]:
        """The 8 branches in the library's order."""
    def urdf(self) -> str:
        """URDF of the arm (metres; link 'tip' is frame {7} at W, 'tool' the TCP)."""
    @staticmethod
    def pose(xyzrpy: ArrayLike) -> npt.NDArray[np.float64]:
        """(4, 4) transform from [x, y, z, roll, pitch, yaw]."""
    def __eq__(self, other: object) -> bool: ...

class Plan:
    """A planning run's result, one row per trajectory sample."""

    @property
    def t(self) -> npt.NDArray[np.float64]: ...
    @property
    def phi(self) -> npt.NDArray[np.float64]: ...
    @property
    def q(self) -> npt.NDArray[np.float64]: ...
    @property
    def dq(self) -> npt.NDArray[np.float64]:
        """Joint velocities (N, 7), rad/s: trajectory.csv's dq1..dq7."""
    @property
    def ddq(self) -> npt.NDArray[np.float64]:
        """Joint accelerations (N, 7), rad/s²: trajectory.csv's ddq1..ddq7."""
    @property
    def s(self) -> npt.NDArray[np.float64]:
        """The path time of each row, s (retimed: s of the time law)."""
    @property
    def sdot(self) -> npt.NDArray[np.float64]:
        """The path speed ds/dt of each row."""
    @property
    def sddot(self) -> npt.NDArray[np.float64]:
        """d²s/dt² of each row, 1/s."""
    @property
    def poses(self) -> npt.NDArray[np.float64]:
        """The planned TCP poses of the rows in the world, (N, 4, 4)."""
    @property
    def manipulability(self) -> npt.NDArray[np.float64]: ...
    @property
    def singular_index(self) -> npt.NDArray[np.float64]: ...
    @property
    def sigma_min(self) -> npt.NDArray[np.float64]: ...
    @property
    def pos_err(self) -> npt.NDArray[np.float64]: ...
    @property
    def rot_err(self) -> npt.NDArray[np.float64]: ...
    @property
    def singular_distance(self) -> npt.NDArray[np.float64]: ...
    @property
    def clearance(self) -> npt.NDArray[np.float64]:
        """Per sample, mm (trajectory.csv's ``clearance``); raises without a collision check."""
    @property
    def closest_pair(self) -> List[str]:
        """Per sample, the pair of ``clearance`` (``"E-W/obstacle 0"``, ``"O-S/A-E"``)."""
    @property
    def branch(self) -> Branch: ...
    @property
    def seconds(self) -> float: ...
    @property
    def arm(self) -> Arm: ...
    @property
    def summary(self) -> Dict[str, Any]:
        """The dict of summary.json."""
    def retime(
        self,
        *,
        max_joint_speed: Optional[Union[float, ArrayLike]] = None,
        max_joint_acceleration: Optional[Union[float, ArrayLike]] = None,
        max_tcp_speed: Optional[float] = None,
        max_tcp_angular_speed: Optional[float] = None,
        start_path_speed: Optional[float] = None,
        end_path_speed: Optional[float] = None,
        rate_hz: Optional[float] = None,
    ) -> "Plan":
        """A new plan: the same resolved path with its time-optimal timing (TOPP-RA) within
        the joint (and TCP) limits; both joint limits are required."""
    def csv(self) -> str:
        """The text of trajectory.csv."""
    def save(self, dir: Optional[Path] = None, *, figures: Optional[bool] = None) -> List[str]:
        """Write the same files as ``redres plan``; returns the paths."""
    def __len__(self) -> int: ...

Settings = Any  # a table dict (weights={"travel": 0.01}) or one key's value (travel=0.01)

class Config:
    """A validated planning config built from Python values: the TOML tables as dicts or
    their keys by name, an arm, and numpy poses; checked by the library's own validation."""

    def __init__(
        self,
        arm: Optional[Union["Arm", Dict[str, Any]]] = None,
        path: Optional[ArrayLike] = None,
        **settings: Settings,
    ) -> None: ...
    def plan(self) -> Plan:
        """Sample the path and resolve phi."""
    @property
    def samples(self) -> int: ...
    @property
    def method(self) -> str: ...
    @property
    def arm(self) -> Arm: ...

class OnlineResolver:
    """The online method as a stream: push(pose) returns the joints of the pose
    horizon - 1 pushes earlier once the look-ahead is full; finish() the rest."""

    def __init__(
        self,
        arm: Optional[Union["Arm", Dict[str, Any]]] = None,
        *,
        samples: Optional[int] = None,
        **settings: Settings,
    ) -> None: ...
    def push(self, pose: ArrayLike, t: Optional[float] = None) -> Optional[npt.NDArray[np.float64]]:
        """The next TCP pose at time t (default its index); joints (7,) or None."""
    def finish(self) -> npt.NDArray[np.float64]:
        """The joints (M, 7) of the poses still waiting."""
    @property
    def received(self) -> int: ...
    @property
    def branch(self) -> Branch: ...

@overload
def plan(arm: Union[Path, Config]) -> Plan: ...
@overload
def plan(
    arm: Optional[Union[Arm, Dict[str, Any]]] = None,
    path: Optional[ArrayLike] = None,
    **settings: Settings,
) -> Plan: ...

def plan_toml(text: str) -> Plan:
    """Run a planning config given as TOML text."""
