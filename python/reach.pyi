"""reach from Python: kinematics, inverse kinematics, collision checking and motion planning
for robot arms (Rust crates reach-kinematics, reach-ik, reach-collision, reach-planning).

Units are SI (m, rad, s). Arrays are float64 numpy arrays; inputs may be any array-like of
real numbers (lists, int or float arrays), converted once.
"""

from os import PathLike
from typing import Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

ArrayLike = npt.ArrayLike
F64 = npt.NDArray[np.float64]
Bool = npt.NDArray[np.bool_]
StrPath = Union[str, "PathLike[str]"]

class ReachError(Exception):
    """Base class of every error reach raises."""

class KinematicsError(ReachError):
    """reach-kinematics' error: a bad URDF, a joint vector of the wrong length or with NaN."""

class IkError(ReachError):
    """reach-ik's error: an invalid target, seed or option."""

class CollisionError(ReachError):
    """reach-collision's error: a bad shape, scene or geometry, an unknown object."""

class PlanError(ReachError):
    """reach-planning's error: invalid start or goal, timeout, no path, bad parameter."""

class InputError(ReachError, ValueError):
    """Bad input caught by the bindings (an unknown name, a value out of its domain)."""

class ShapeError(InputError):
    """An array of the wrong shape."""

class DTypeError(ReachError, TypeError):
    """An array or value that is not made of real numbers."""

class IkReport:
    """What an IK solve reports."""

    @property
    def success(self) -> bool:
        """Whether the target was reached within the tolerances."""
    @property
    def iterations(self) -> int:
        """Iterations spent, over all restarts."""
    @property
    def restarts(self) -> int:
        """Restarts used beyond the first attempt."""
    @property
    def position_error(self) -> float:
        """Final (or best) position error (m)."""
    @property
    def angle_error(self) -> float:
        """Final (or best) angle error (rad)."""
    def __bool__(self) -> bool: ...

class Robot:
    """A serial chain with its forward kinematics, Jacobian and inverse kinematics."""

    @staticmethod
    def panda() -> Robot:
        """The Franka Panda (Franka's URDF, tool point 0.103 m past the hand)."""
    @staticmethod
    def from_urdf(path: StrPath, base: str, tip: str) -> Robot:
        """The chain from link `base` to link `tip` of the URDF file at `path`."""
    @staticmethod
    def from_urdf_string(urdf: str, base: str, tip: str) -> Robot:
        """The chain from link `base` to link `tip` of a URDF given as text."""
    @property
    def name(self) -> str: ...
    @property
    def dof(self) -> int:
        """Number of joints."""
    @property
    def joint_names(self) -> list[str]: ...
    @property
    def lower_limits(self) -> F64:
        """Lower joint limits, (dof,)."""
    @property
    def upper_limits(self) -> F64:
        """Upper joint limits, (dof,)."""
    @property
    def velocity_limits(self) -> F64:
        """Velocity limits, (dof,); inf where the model has none."""
    @property
    def acceleration_limits(self) -> F64:
        """Acceleration limits, (dof,); inf where the model has none."""
    def within_limits(self, q: ArrayLike) -> bool: ...
    def fk(self, q: ArrayLike) -> F64:
        """The tool pose at `q` (dof,): a (4, 4) homogeneous matrix in the base frame."""
    def fk_batch(self, qs: ArrayLike) -> F64:
        """Tool poses of every row of `qs` (N, dof): (N, 4, 4), computed over all cores
        with the GIL released."""
    def jacobian(self, q: ArrayLike) -> F64:
        """The geometric Jacobian at `q`: (6, dof), linear rows then angular."""
    def ik(
        self,
        target: ArrayLike,
        seed: Optional[ArrayLike] = None,
        tolerance: float = 1e-5,
        angle_tolerance: Optional[float] = None,
        timeout: Optional[float] = 0.005,
    ) -> Tuple[Optional[F64], IkReport]:
        """Solves for the tool pose `target` (4, 4) from `seed` (mid-limits when None).

        Returns `(q, report)`; `q` is None when no configuration within `tolerance` (m)
        and `angle_tolerance` (rad, default `tolerance`) was found in `timeout` seconds
        (None: no time limit, the answer then depends only on the inputs).
        """
    def ik_batch(
        self,
        targets: ArrayLike,
        seeds: Optional[ArrayLike] = None,
        tolerance: float = 1e-5,
        angle_tolerance: Optional[float] = None,
        timeout: Optional[float] = 0.005,
    ) -> Tuple[F64, Bool]:
        """Solves every target of `targets` (N, 4, 4) over all cores, releasing the GIL.

        `seeds`: None, one (dof,) or one per target (N, dof); one (4, 4) target is a batch
        of one. Returns `(qs, success)`: qs (N, dof) with NaN rows where a target was not
        reached, success (N,); the same answers as `ik` on each target. An invalid target
        raises for the first one by index (`targets[i]: ...`).
        """

class Scene:
    """Obstacles in the robot's base frame: boxes, spheres and cylinders."""

    def __init__(self) -> None: ...
    @staticmethod
    def stacking() -> Scene:
        """The competition's stacking world in the blue Panda's base frame."""
    @staticmethod
    def from_json(text: str) -> Scene:
        """A scene from reach-collision's JSON description."""
    def to_json(self) -> str: ...
    def add_box(
        self,
        name: str,
        half_extents: ArrayLike,
        center: ArrayLike,
        rotation: Optional[ArrayLike] = None,
    ) -> None:
        """A box of `half_extents` (3,) at `center` (3,), turned by `rotation` (3, 3)."""
    def add_sphere(self, name: str, radius: float, center: ArrayLike) -> None: ...
    def add_cylinder(
        self,
        name: str,
        radius: float,
        length: float,
        center: ArrayLike,
        axis: Optional[ArrayLike] = None,
    ) -> None:
        """A solid cylinder at `center` along `axis` (default z)."""
    def remove(self, name: str) -> None: ...
    @property
    def names(self) -> list[str]: ...
    def __len__(self) -> int: ...

class CollisionChecker:
    """A robot's collision geometry against a scene, with planning on it."""

    def __init__(
        self,
        robot: Robot,
        scene: Scene,
        geometry: Optional[StrPath] = None,
        backend: str = "spheres",
        padding: float = 0.0,
        ignore: Sequence[str] = (),
    ) -> None:
        """`geometry`: a reach-collision geometry file (JSON or TOML), None for the
        Panda's own; `backend`: "spheres" (fast, conservative) or "parry" (exact);
        `padding` (m) grows the robot; objects named in `ignore` are disabled."""
    def in_collision(self, q: ArrayLike) -> bool: ...
    def in_collision_batch(self, qs: ArrayLike) -> Bool:
        """`in_collision` of every row of `qs` (N, dof). Releases the GIL."""
    def distance(self, q: ArrayLike) -> Optional[float]:
        """Distance from contact (m), or None where the backend cannot measure it."""
    def set_object_enabled(self, name: str, enabled: bool) -> None: ...
    def plan(
        self,
        start: ArrayLike,
        goal: ArrayLike,
        planner: str = "rrt-connect",
        seed: int = 0,
        timeout: float = 1.0,
        max_iterations: Optional[int] = None,
        resolution: Optional[float] = None,
    ) -> F64:
        """A collision-free path from `start` to `goal`: (N, dof) waypoints.

        `planner`: "rrt-connect", "rrt", "birrt", "hybrid" or "linear". Raises PlanError.
        Releases the GIL."""
    def smooth(
        self,
        path: ArrayLike,
        seed: int = 0,
        attempts: int = 100,
        resolution: float = 1.0 / 32.0,
    ) -> F64:
        """Vertex reduction and random shortcuts; the ends are kept."""
    def is_path_free(self, path: ArrayLike, resolution: float = 1.0 / 32.0) -> bool: ...

class Trajectory:
    """A path timed under per-joint velocity and acceleration limits."""

    def __init__(
        self, path: ArrayLike, max_velocity: ArrayLike, max_acceleration: ArrayLike
    ) -> None: ...
    @property
    def duration(self) -> float: ...
    @property
    def dof(self) -> int: ...
    @property
    def waypoints(self) -> F64: ...
    @property
    def waypoint_times(self) -> F64: ...
    def sample(self, t: ArrayLike) -> Tuple[F64, F64, F64]:
        """(positions, velocities, accelerations) at a time or an array of times."""
    def sample_uniform(self, dt: float) -> Tuple[F64, F64, F64, F64]:
        """(times, positions, velocities, accelerations) every `dt` s, the end included."""
