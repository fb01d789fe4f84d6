"""The HRP-4-class robot's parameter table: read, validated, mirrored and expanded.

``data/robots/hrp4_class.toml`` is the single source of truth of the robot; this module
turns it into a :class:`RobotTable` — bodies in tree order (:class:`Body`, with their
:class:`JointLimits`) and operational frames (:class:`Frame`) — from which
``walking_control.robot_model`` builds the Pinocchio model and the posture,
``walking_control.robot_urdf`` the URDF and ``cosim`` the Exudyn model.

Conventions: SI units, radians. In the zero configuration every body frame is
aligned with the world (x forward, y left, z up); joints are revolute about one axis
of their body frame; ``Body.origin`` is the joint (= body frame) position in the
parent body frame. Operational frames: ``r_sole``/``l_sole`` at the centre of the
bottom face of each rigid foot (where the foam sole's top face is bonded),
``r_ankle_ft``/``l_ankle_ft`` (ankle force/torque sensor, ``ankle_height`` above the
sole frame) and ``pelvis_imu``. A malformed table is a :class:`RobotTableError`
whose message says where and why.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from sole_fem.toml_file import read_toml

__all__ = [
    "DATA_DIR",
    "DEFAULT_TABLE",
    "JOINT_NAMES",
    "REQUIRED_BODIES",
    "SOLE_FRAMES",
    "FT_FRAMES",
    "FOOT_BODIES",
    "IMU_FRAME",
    "RobotTableError",
    "JointLimits",
    "Body",
    "Frame",
    "RobotTable",
    "parse_robot_table",
    "load_robot_table",
]

DATA_DIR = Path(__file__).resolve().parent.parent / "data" / "robots"
DEFAULT_TABLE = DATA_DIR / "hrp4_class.toml"

_LEG = ["HIP_Y", "HIP_R", "HIP_P", "KNEE_P", "ANKLE_P", "ANKLE_R"]
_ARM = ["SHOULDER_P", "SHOULDER_R", "SHOULDER_Y", "ELBOW_P", "WRIST_Y", "WRIST_P", "WRIST_R", "HAND_J0", "HAND_J1"]
#: The 34 actuated joints in Pinocchio order (q[7:], v[6:]).
JOINT_NAMES: tuple[str, ...] = tuple(
    [f"R_{j}" for j in _LEG]
    + [f"L_{j}" for j in _LEG]
    + ["CHEST_P", "CHEST_Y", "NECK_Y", "NECK_P"]
    + [f"R_{j}" for j in _ARM]
    + [f"L_{j}" for j in _ARM]
)
#: Bodies a complete humanoid table must contain.
REQUIRED_BODIES = ("pelvis", "torso", "head") + tuple(
    f"{s}_{b}" for s in "rl" for b in ("thigh", "shank", "foot", "upper_arm", "forearm", "hand")
)
SOLE_FRAMES = {"right": "r_sole", "left": "l_sole"}
FT_FRAMES = {"right": "r_ankle_ft", "left": "l_ankle_ft"}
FOOT_BODIES = {"right": "r_foot", "left": "l_foot"}
IMU_FRAME = "pelvis_imu"


class RobotTableError(ValueError):
    """The robot parameter table is malformed (the message says where and why)."""


@dataclass(frozen=True)
class JointLimits:
    """Position [rad], velocity [rad/s] and torque [N·m] limits of one joint."""

    lower: float
    upper: float
    velocity: float
    effort: float


@dataclass(frozen=True)
class Body:
    """One rigid body of the tree and the joint that connects it to its parent.

    ``origin``: joint/body frame position in the parent body frame [m];
    ``com``: centre of mass in the body frame [m]; ``inertia``: 3×3 about the COM,
    body axes [kg·m²]; ``axis``: "x", "y" or "z" (None for the root).
    """

    name: str
    parent: str | None
    joint: str | None
    axis: str | None
    origin: np.ndarray
    mass: float
    com: np.ndarray
    inertia: np.ndarray
    box: np.ndarray
    limits: JointLimits | None
    half_sitting: float = 0.0


@dataclass(frozen=True)
class Frame:
    """An operational frame rigidly attached to ``body`` at ``origin`` (body axes) [m]."""

    name: str
    body: str
    origin: np.ndarray


@dataclass
class RobotTable:
    """The validated, expanded parameter table (see module docstring)."""

    name: str
    height: float
    bodies: list[Body]
    frames: list[Frame]
    foot_length: float
    foot_width: float
    ankle_height: float
    sole_thickness: float
    source: Path | None = None
    _by_name: dict = field(default_factory=dict, repr=False)

    def __post_init__(self):
        self._by_name = {b.name: b for b in self.bodies}

    @property
    def foot(self) -> dict:
        """Rigid-foot sizes [m]: length (x), width (y), ankle_height."""
        return {"length": self.foot_length, "width": self.foot_width, "ankle_height": self.ankle_height}

    @property
    def total_mass(self) -> float:
        """Sum of the body masses [kg]."""
        return float(sum(b.mass for b in self.bodies))

    @property
    def joint_names(self) -> list[str]:
        return [b.joint for b in self.bodies if b.joint is not None]

    def body(self, name: str) -> Body:
        try:
            return self._by_name[name]
        except KeyError:
            raise KeyError(f"no body named {name!r} in robot table {self.name!r}") from None


def _box_inertia(mass: float, box: np.ndarray) -> np.ndarray:
    a, b, c = box
    return mass / 12.0 * np.diag([b * b + c * c, a * a + c * c, a * a + b * b])


def _vec3(seg: dict, key: str, where: str, default=None) -> np.ndarray:
    if key not in seg:
        if default is not None:
            return np.array(default, dtype=float)
        raise RobotTableError(f"{where}: missing key {key!r}")
    value = np.asarray(seg[key], dtype=float)
    if value.shape != (3,) or not np.all(np.isfinite(value)):
        raise RobotTableError(f"{where}: {key!r} must be 3 finite numbers, got {seg[key]!r}")
    return value


def _positive(seg: dict, key: str, where: str) -> float:
    if key not in seg:
        raise RobotTableError(f"{where}: missing key {key!r}")
    value = float(seg[key])
    if not np.isfinite(value) or value <= 0.0:
        raise RobotTableError(f"{where}: {key!r} must be a positive number, got {seg[key]!r}")
    return value


def _expand(text: str | None, side: str | None) -> str | None:
    if text is None or side is None:
        return text
    return text.replace("{s}", side.lower()).replace("{S}", side.upper())


def _make_body(seg: dict, side: str | None, where: str) -> Body:
    mirror = side == "L"
    name = _expand(seg.get("name"), side)
    if not name:
        raise RobotTableError(f"{where}: every segment needs a 'name'")
    where = f"{where} ({name})"
    mass = _positive(seg, "mass", where)
    box = _vec3(seg, "box", where)
    if np.any(box <= 0.0):
        raise RobotTableError(f"{where}: 'box' sizes must be positive, got {box.tolist()}")
    com = _vec3(seg, "box_center", where, default=[0.0, 0.0, 0.0])
    parent = _expand(seg.get("parent"), side)
    joint = _expand(seg.get("joint"), side)
    axis = seg.get("axis")
    origin = _vec3(seg, "origin", where, default=[0.0, 0.0, 0.0])
    limits = None
    half = 0.0
    if parent is None:
        if joint is not None:
            raise RobotTableError(f"{where}: a root segment (no parent) cannot have a joint")
    else:
        if joint is None:
            raise RobotTableError(f"{where}: a segment with a parent needs a 'joint' name")
        if axis not in ("x", "y", "z"):
            raise RobotTableError(f"{where}: 'axis' must be 'x', 'y' or 'z', got {axis!r}")
        lim = seg.get("limits")
        if not isinstance(lim, dict):
            raise RobotTableError(f"{where}: missing 'limits' table (lower, upper, velocity, effort)")
        for k in ("lower", "upper", "velocity", "effort"):
            if k not in lim or not np.isfinite(float(lim[k])):
                raise RobotTableError(f"{where}: limits need a finite {k!r}")
        lo, hi = float(lim["lower"]), float(lim["upper"])
        if not lo < hi:
            raise RobotTableError(f"{where}: limits need lower < upper, got [{lo}, {hi}]")
        vel, eff = _positive(lim, "velocity", where), _positive(lim, "effort", where)
        half = float(seg.get("half_sitting", 0.0))
        if mirror and axis in ("x", "z"):
            lo, hi, half = -hi, -lo, -half
        if not lo <= half <= hi:
            raise RobotTableError(f"{where}: half_sitting {half} outside the limits [{lo}, {hi}]")
        limits = JointLimits(lo, hi, vel, eff)
    if mirror:
        flip = np.array([1.0, -1.0, 1.0])
        origin, com = origin * flip, com * flip
    return Body(name, parent, joint, axis, origin, mass, com, _box_inertia(mass, box), box, limits, half)


def parse_robot_table(data: dict, source: Path | None = None) -> RobotTable:
    """Validate and expand a parsed table (a dict as read from the TOML file)."""
    where0 = str(source) if source else "robot table"
    try:
        foot, sole = data["foot"], data["sole"]
        chains = data["chain"]
    except KeyError as exc:
        raise RobotTableError(f"{where0}: missing section [{exc.args[0]}]") from None
    bodies: list[Body] = []
    for ci, chain in enumerate(chains):
        sides = ("R", "L") if chain.get("mirror", False) else (None,)
        segs = chain.get("segment", [])
        if not segs:
            raise RobotTableError(f"{where0}: chain {chain.get('name', ci)!r} has no segments")
        for side in sides:
            for si, seg in enumerate(segs):
                bodies.append(_make_body(seg, side, f"{where0}: chain {chain.get('name', ci)!r} segment {si}"))
    names = [b.name for b in bodies]
    dup = {n for n in names if names.count(n) > 1}
    if dup:
        raise RobotTableError(f"{where0}: duplicate segment names {sorted(dup)}")
    roots = [b.name for b in bodies if b.parent is None]
    if roots != ["pelvis"]:
        raise RobotTableError(f"{where0}: the tree needs exactly one root 'pelvis', got {roots}")
    seen: set[str] = set()
    for b in bodies:
        if b.parent is not None and b.parent not in seen:
            raise RobotTableError(
                f"{where0}: segment {b.name!r} has parent {b.parent!r}, which is not defined "
                "before it (parents must come first)"
            )
        seen.add(b.name)
    missing = [n for n in REQUIRED_BODIES if n not in seen]
    if missing:
        raise RobotTableError(
            f"{where0}: missing segments {missing} (a complete HRP-4-class table needs {list(REQUIRED_BODIES)})"
        )
    joints = tuple(b.joint for b in bodies if b.joint is not None)
    if joints != JOINT_NAMES:
        raise RobotTableError(
            f"{where0}: joints must be the 34 HRP-4 joints in order {list(JOINT_NAMES)}, got {list(joints)}"
        )
    where = f"{where0}: [foot]"
    length, width = _positive(foot, "length", where), _positive(foot, "width", where)
    ankle = _positive(foot, "ankle_height", where)
    sole_dx = float(foot.get("sole_offset_x", 0.0))
    thickness = _positive(sole, "thickness", f"{where0}: [sole]")
    imu = data.get("imu", {"body": "pelvis", "origin": [0.0, 0.0, 0.0]})
    if imu.get("body") not in seen:
        raise RobotTableError(f"{where0}: [imu] body {imu.get('body')!r} is not a segment")
    frames = [
        Frame("r_sole", "r_foot", np.array([sole_dx, 0.0, -ankle])),
        Frame("l_sole", "l_foot", np.array([sole_dx, 0.0, -ankle])),
        Frame("r_ankle_ft", "r_foot", np.zeros(3)),
        Frame("l_ankle_ft", "l_foot", np.zeros(3)),
        Frame(IMU_FRAME, imu["body"], _vec3(imu, "origin", f"{where0}: [imu]")),
    ]
    robot = data.get("robot", {})
    return RobotTable(
        robot.get("name", "robot"),
        float(robot.get("height", np.nan)),
        bodies,
        frames,
        length,
        width,
        ankle,
        thickness,
        source,
    )


def load_robot_table(path: str | os.PathLike | None = None) -> RobotTable:
    """Read, validate and expand the parameter table (default: the HRP-4-class one)."""
    path = Path(path) if path is not None else DEFAULT_TABLE
    try:
        data = read_toml(path, "robot table")
    except ValueError as exc:  # missing, unreadable or not TOML: the message names the file
        raise RobotTableError(str(exc)) from None
    return parse_robot_table(data, path)
