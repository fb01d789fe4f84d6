"""Walking pattern generator: footstep plan → ZMP reference → COM by preview control,
plus swing-foot trajectories (paper §VI-A, ``docs/controller.md`` §5; Kajita et al., ICRA 2003).

World frame W: x forward, y left, z up, ground at z = 0. A foot pose is that of its
sole frame (centre of the sole, the ``r_sole`` / ``l_sole`` frame), given as
(x, y, yaw) on the ground (m, m, rad) or (x, y, z, yaw) in the air; feet stay
horizontal (roll = pitch = 0).

Timeline of a plan with footsteps 1..n (each footstep moves one foot, sides
alternate; the first stance foot is the one that does not move first):

    initial hold ZMP at the middle of the initial feet (lets the preview controller
                 start the COM early: with 1 s the ZMP of the COM stays within 2 mm of
                 its reference from the very start, without it 18 cm at t = 0)
    initial DSP  ZMP: middle of the initial feet → first stance-foot centre
    SSP k        ZMP at the stance-foot centre; the other foot swings to footstep k
    DSP k        ZMP: stance-foot centre → centre of footstep k   (k < n)
    final DSP    ZMP: last stance-foot centre → middle of the final feet
    final hold   ZMP at the middle of the final feet, the COM comes to rest
    (after the end everything holds)

ZMP transfers and the horizontal swing motion use the quintic s(τ) = 10τ³ − 15τ⁴ + 6τ⁵
(zero velocity and acceleration at both ends); the swing height is
h · 64 τ³ (1 − τ)³ (peak h at mid-swing, zero velocity and acceleration at lift-off and
touch-down); the yaw follows s(τ) along the shortest angle.

COM (both axes independently): the cart-table model with jerk input, sampled at dt,
ẍ-state x = [c, ċ, c̈], ZMP p = c − (z_c/g) c̈, tracked by Kajita's preview controller:
discrete LQ with integral action (weights Q_e on the ZMP error, R on the jerk) and a
preview of ``preview_time`` of the future ZMP reference (1.6 s at 5 ms = 320 samples).
Between samples the COM is the exact cubic of the held jerk, so ``sample(t)`` at any t
returns the model's own trajectory.

Reach limits checked for every footstep (the swing foot against the stance foot, in
the stance-foot frame): the swing foot travels at most ``MAX_STEP`` = 0.35 m, lands at
most 0.35 m ahead of/behind the stance foot, at a lateral distance in
[``MIN_WIDTH``, ``MAX_WIDTH``] = [0.10, 0.35] m on its own side, and within
``MAX_RELATIVE_YAW`` = 0.6 rad of the stance foot's yaw.

Public API
----------
- ``Footstep(side, x, y, yaw=0.0)``
- ``FootstepPlan(steps, initial_right, initial_left, ssp, dsp, initial_dsp,
  final_dsp, com_height, step_height)``: ``from_steps(...)``, ``paper()``,
  ``from_dict`` / ``to_dict``, ``load(path)`` / ``save(path)`` (.toml or .json, atomic),
  ``duration``, ``final_feet()``, ``final_com()``
- ``WpgConfig(dt, preview_time, q_e, r, gravity)``
- ``preview_gains(dt, com_height, gravity, preview_steps, q_e, r)``
- ``WalkingPattern.generate(plan, config=None)`` (or ``generate_pattern``): arrays
  ``t, com, comd, comdd, zmp_ref, zmp_model, foot_right, foot_left`` (over the grid),
  ``sample(t) -> PatternSample``, ``duration``, ``final_com``, ``plot(path)``.
"""
from __future__ import annotations

import bisect
import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from sole_fem.atomic import save_figure, write_text

SIDES = ("right", "left")
MAX_STEP = 0.35  # m
MIN_WIDTH = 0.10  # m
MAX_WIDTH = 0.35  # m
MAX_RELATIVE_YAW = 0.6  # rad
MAX_STEP_HEIGHT = 0.2  # m
HIP_SPACING = 0.17  # m, the robot's foot-to-foot distance in half-sitting


def _other(side: str) -> str:
    return "left" if side == "right" else "right"


def _wrap(a: float) -> float:
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def _num(name: str, v, positive=False, nonneg=False) -> float:
    if isinstance(v, bool):
        raise ValueError(f"{name} must be a number, got {v!r}")
    try:
        x = float(v)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {v!r}") from None
    if not math.isfinite(x):
        raise ValueError(f"{name} must be finite, got {v!r}")
    if positive and x <= 0:
        raise ValueError(f"{name} must be > 0, got {x!r}")
    if nonneg and x < 0:
        raise ValueError(f"{name} must be >= 0, got {x!r}")
    return x


def _pose3(name: str, v) -> tuple:
    try:
        vals = list(v)
    except TypeError:
        raise ValueError(f"{name} must be (x, y, yaw) in m, m, rad, got {v!r}") from None
    if len(vals) != 3:
        raise ValueError(f"{name} must be (x, y, yaw) in m, m, rad, got {len(vals)} values")
    return tuple(_num(f"{name}[{i}]", x) for i, x in enumerate(vals))


@dataclass(frozen=True)
class Footstep:
    """Where a foot lands: side "right"/"left", sole centre (x, y) in m, yaw in rad."""

    side: str
    x: float
    y: float
    yaw: float = 0.0

    @property
    def pose(self) -> tuple:
        return (self.x, self.y, self.yaw)


def _check_reach(label: str, side: str, new, old, stance) -> None:
    """Leg-reach limits for a foot of ``side`` landing at ``new`` from ``old`` while the
    other foot stands at ``stance`` (poses (x, y, yaw))."""
    travel = math.hypot(new[0] - old[0], new[1] - old[1])
    if travel > MAX_STEP + 1e-12:
        raise ValueError(f"{label} moves the {side} foot {travel:.3f} m: beyond the leg reach of {MAX_STEP} m")
    c, s = math.cos(stance[2]), math.sin(stance[2])
    dx, dy = new[0] - stance[0], new[1] - stance[1]
    fwd, lat = c * dx + s * dy, -s * dx + c * dy
    if abs(fwd) > MAX_STEP + 1e-12:
        raise ValueError(
            f"{label} puts the {side} foot {fwd:+.3f} m ahead of the stance foot: beyond the leg reach of ±{MAX_STEP} m"
        )
    width = lat if side == "left" else -lat
    if not (MIN_WIDTH - 1e-12 <= width <= MAX_WIDTH + 1e-12):
        raise ValueError(
            f"{label}: the {side} foot is {width:.3f} m to its side of the stance foot; the foot-to-foot width "
            f"must be in [{MIN_WIDTH}, {MAX_WIDTH}] m"
        )
    dyaw = abs(_wrap(new[2] - stance[2]))
    if dyaw > MAX_RELATIVE_YAW + 1e-12:
        raise ValueError(
            f"{label}: the feet would be {dyaw:.3f} rad apart in yaw; at most {MAX_RELATIVE_YAW} rad is allowed"
        )


_PLAN_KEYS = ("steps", "initial_right", "initial_left", "ssp", "dsp", "initial_dsp", "final_dsp", "com_height",
              "step_height", "initial_hold", "final_hold")


@dataclass
class FootstepPlan:
    """A footstep plan (validated on construction; see module docstring for limits).

    steps: footsteps in order (sides alternate); initial_right / initial_left: the
    starting sole poses (x, y, yaw) (m, m, rad); ssp, dsp: single/double support
    durations (s); initial_dsp: first weight transfer (s); final_dsp: last transfer
    to both feet (s); com_height: z_c (m); step_height: swing apex height (m);
    initial_hold / final_hold: standing time before the first transfer and after the
    last one (s), both feet loaded, ZMP at the middle of the feet.
    """

    steps: list
    initial_right: tuple = (0.0, -HIP_SPACING / 2, 0.0)
    initial_left: tuple = (0.0, HIP_SPACING / 2, 0.0)
    ssp: float = 1.0
    dsp: float = 2.0
    initial_dsp: float = 2.0
    final_dsp: float = 2.0
    com_height: float = 0.78
    step_height: float = 0.04
    initial_hold: float = 1.0
    final_hold: float = 1.0

    def __post_init__(self) -> None:
        self.initial_right = _pose3("initial_right", self.initial_right)
        self.initial_left = _pose3("initial_left", self.initial_left)
        for name in ("ssp", "dsp", "initial_dsp", "final_dsp", "com_height"):
            setattr(self, name, _num(name, getattr(self, name), positive=True))
        self.step_height = _num("step_height", self.step_height, nonneg=True)
        self.initial_hold = _num("initial_hold", self.initial_hold, nonneg=True)
        self.final_hold = _num("final_hold", self.final_hold, nonneg=True)
        if self.step_height > MAX_STEP_HEIGHT:
            raise ValueError(f"step_height {self.step_height} m is above the allowed {MAX_STEP_HEIGHT} m")
        steps = []
        for i, s in enumerate(list(self.steps) if self.steps is not None else []):
            if isinstance(s, dict):
                unknown = set(s) - {"side", "x", "y", "yaw"}
                if unknown:
                    raise ValueError(f"footstep {i + 1}: unknown keys {sorted(unknown)}; allowed: side, x, y, yaw")
                try:
                    s = Footstep(s["side"], s["x"], s["y"], s.get("yaw", 0.0))
                except KeyError as exc:
                    raise ValueError(f"footstep {i + 1} needs side, x and y (missing {exc})") from None
            if not isinstance(s, Footstep):
                raise ValueError(f"footstep {i + 1} must be a Footstep or a dict, got {type(s).__name__}")
            if s.side not in SIDES:
                raise ValueError(f"footstep {i + 1}: side must be one of {SIDES}, got {s.side!r}")
            steps.append(
                Footstep(s.side, _num(f"footstep {i + 1} x", s.x), _num(f"footstep {i + 1} y", s.y),
                         _num(f"footstep {i + 1} yaw", s.yaw))
            )
        if not steps:
            raise ValueError("a footstep plan needs at least one footstep")
        for i in range(1, len(steps)):
            if steps[i].side == steps[i - 1].side:
                raise ValueError(f"footsteps must alternate sides: footsteps {i} and {i + 1} are both {steps[i].side}")
        self.steps = steps
        # reach: initial stance, then each footstep against the foot that stands
        _check_reach("the initial stance", "left", self.initial_left, self.initial_left, self.initial_right)
        feet = {"right": self.initial_right, "left": self.initial_left}
        for i, s in enumerate(steps):
            _check_reach(f"footstep {i + 1} ({s.side})", s.side, s.pose, feet[s.side], feet[_other(s.side)])
            feet[s.side] = s.pose

    # ------------------------------------------------------------ derived
    @property
    def duration(self) -> float:
        """Total time of the plan (s)."""
        n = len(self.steps)
        return self.initial_hold + self.initial_dsp + n * self.ssp + (n - 1) * self.dsp + self.final_dsp + self.final_hold

    def final_feet(self) -> tuple:
        """(pose_R, pose_L) at the end of the plan, each (x, y, yaw)."""
        feet = {"right": self.initial_right, "left": self.initial_left}
        for s in self.steps:
            feet[s.side] = s.pose
        return feet["right"], feet["left"]

    def final_com(self) -> np.ndarray:
        """(x, y) of the middle of the final feet (m): where the COM comes to rest."""
        r, l = self.final_feet()
        return np.array([(r[0] + l[0]) / 2.0, (r[1] + l[1]) / 2.0])

    # ------------------------------------------------------------ builders
    @classmethod
    def from_steps(
        cls,
        n_steps: int,
        step_length: float = 0.2 / 3,
        step_width: float = HIP_SPACING,
        turn: float = 0.0,
        ssp: float = 1.0,
        dsp: float = 2.0,
        initial_dsp: float | None = None,
        final_dsp: float | None = None,
        com_height: float = 0.78,
        step_height: float = 0.04,
        initial_hold: float = 1.0,
        final_hold: float = 1.0,
        first_side: str = "right",
        start: tuple = (0.0, 0.0, 0.0),
    ) -> "FootstepPlan":
        """A walk of ``n_steps`` footsteps along a path of constant curvature.

        The path's centre pose advances by ``step_length`` (m) and turns by ``turn``
        (rad) per footstep; footstep k < n lands k·step_length along it, at
        ``step_width``/2 (m) to its side; the last footstep closes the feet side by
        side. ``first_side`` swings first; ``start`` = (x, y, yaw) of the middle of the
        initial feet. initial_dsp / final_dsp default to ``dsp``. E.g. the paper:
        ``from_steps(4, 0.2 / 3)`` → R 0.0667, L 0.1333, R 0.20, L 0.20.
        """
        if isinstance(n_steps, bool) or not isinstance(n_steps, (int, np.integer)) or n_steps < 1:
            raise ValueError(f"n_steps must be an integer >= 1, got {n_steps!r}")
        if first_side not in SIDES:
            raise ValueError(f"first_side must be one of {SIDES}, got {first_side!r}")
        step_length = _num("step_length", step_length)
        step_width = _num("step_width", step_width, positive=True)
        turn = _num("turn", turn)
        x, y, th = _pose3("start", start)

        def foot(side, cx, cy, cth):
            sgn = -1.0 if side == "right" else 1.0
            return (cx - sgn * step_width / 2 * math.sin(cth), cy + sgn * step_width / 2 * math.cos(cth), cth)

        init = {s: foot(s, x, y, th) for s in SIDES}
        steps = []
        side = first_side
        for k in range(1, n_steps):
            heading = th + turn / 2.0
            x, y, th = x + step_length * math.cos(heading), y + step_length * math.sin(heading), th + turn
            steps.append(Footstep(side, *foot(side, x, y, th)))
            side = _other(side)
        steps.append(Footstep(side, *foot(side, x, y, th)))  # close the feet
        return cls(
            steps=steps,
            initial_right=init["right"],
            initial_left=init["left"],
            ssp=ssp,
            dsp=dsp,
            initial_dsp=dsp if initial_dsp is None else initial_dsp,
            final_dsp=dsp if final_dsp is None else final_dsp,
            com_height=com_height,
            step_height=step_height,
            initial_hold=initial_hold,
            final_hold=final_hold,
        )

    @classmethod
    def paper(cls) -> "FootstepPlan":
        """The paper's plan: 4 footsteps over 0.20 m (R 0.0667, L 0.1333, R 0.20, L 0.20),
        feet 0.17 m apart, SSP 1 s, DSP 2 s (also the first and last transfers),
        COM height 0.78 m, 1 s standing before and after. Duration 16 s."""
        return cls.from_steps(4, 0.2 / 3, HIP_SPACING, 0.0, ssp=1.0, dsp=2.0, com_height=0.78)

    # ------------------------------------------------------------ files
    def to_dict(self) -> dict:
        return {
            "ssp": self.ssp,
            "dsp": self.dsp,
            "initial_dsp": self.initial_dsp,
            "final_dsp": self.final_dsp,
            "com_height": self.com_height,
            "step_height": self.step_height,
            "initial_hold": self.initial_hold,
            "final_hold": self.final_hold,
            "initial_right": list(self.initial_right),
            "initial_left": list(self.initial_left),
            "steps": [{"side": s.side, "x": s.x, "y": s.y, "yaw": s.yaw} for s in self.steps],
        }

    @classmethod
    def from_dict(cls, data: dict) -> "FootstepPlan":
        """From ``to_dict``'s layout (explicit ``steps``), or from the keyword arguments
        of ``from_steps`` (``n_steps`` ...), or {"preset": "paper"}."""
        if not isinstance(data, dict):
            raise ValueError(f"a footstep plan must be a table/dict, got {type(data).__name__}")
        if "preset" in data:
            if data["preset"] != "paper" or len(data) != 1:
                raise ValueError(f"the only plan preset is 'paper' (alone), got {data!r}")
            return cls.paper()
        if "n_steps" in data:
            import inspect

            allowed = set(inspect.signature(cls.from_steps).parameters)
            unknown = set(data) - allowed
            if unknown:
                raise ValueError(f"unknown plan keys {sorted(unknown)}; allowed with n_steps: {sorted(allowed)}")
            return cls.from_steps(**data)
        unknown = set(data) - set(_PLAN_KEYS)
        if unknown:
            raise ValueError(f"unknown plan keys {sorted(unknown)}; allowed: {list(_PLAN_KEYS)}")
        if "steps" not in data:
            raise ValueError("a footstep plan needs 'steps' (a list of {side, x, y, yaw}) or 'n_steps'")
        return cls(**data)

    def save(self, path) -> Path:
        """Write to ``path`` (.toml or .json), atomically."""
        path = Path(path)
        if path.suffix == ".toml":
            import tomli_w

            text = tomli_w.dumps(self.to_dict())
        elif path.suffix == ".json":
            text = json.dumps(self.to_dict(), indent=2)
        else:
            raise ValueError(f"a plan file must end in .toml or .json, got {path.name!r}")
        return write_text(path, text)

    @classmethod
    def load(cls, path) -> "FootstepPlan":
        """Read a .toml or .json plan file (layouts of ``from_dict``)."""
        path = Path(path)
        if path.suffix not in (".toml", ".json"):
            raise ValueError(f"a plan file must end in .toml or .json, got {path.name!r}")
        try:
            raw = path.read_bytes()
        except OSError as exc:
            raise ValueError(f"cannot read plan file {path}: {exc.strerror}") from None
        try:
            if path.suffix == ".toml":
                try:  # Python >= 3.11
                    import tomllib
                except ModuleNotFoundError:  # Python 3.10: the tomli backport
                    import tomli as tomllib

                data = tomllib.loads(raw.decode())
            else:
                data = json.loads(raw)
        except Exception as exc:  # noqa: BLE001 - parse errors of either format
            raise ValueError(f"{path}: not a valid {path.suffix[1:].upper()} file: {exc}") from None
        if isinstance(data, dict) and "plan" in data and len(data) == 1:
            data = data["plan"]
        try:
            return cls.from_dict(data)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"{path}: {exc}") from None


# ---------------------------------------------------------------- preview control
@dataclass
class WpgConfig:
    """Pattern-generator settings.

    dt: sampling period of the pattern (s), the controller's 5 ms.
    preview_time: preview horizon (s), Kajita's 1.6 s.
    q_e: weight on the ZMP tracking error (1/m²); r: weight on the COM jerk (s⁶/m²).
    gravity: g (m/s²).

    Online pattern (``walking_control.online_wpg``, closed loop only):

    online: True — replan at every detected touchdown (a swing ends at its touchdown,
        the rest of the walk is rebuilt from the measured feet and COM); False — the
        paper's offline pattern, on the plan's clock.
    replan_from_estimate: at a replan, restart the preview controller from the
        estimated COM position and velocity; False (default): keep the pattern's own state,
        so the COM reference stays smooth and the ZMP-COM tracker handles the estimate's
        error (restarting from the noisy estimate made Kajita's stiff preview jerk the
        reference by tens of mm/s; a 6 N·s lateral push in single support then toppled the
        robot, docs/stabilizer.md §2).
    search_speed: how fast a swing foot that has not found the ground at the end of its
        swing keeps going down (m/s).
    search_depth: how far below its planned height it goes at most (m).
    max_wait: after this long without touchdown (s) the foot is taken as landed.
    """

    dt: float = 0.005
    preview_time: float = 1.6
    q_e: float = 1.0
    r: float = 1e-6
    gravity: float = 9.81
    online: bool = True
    replan_from_estimate: bool = False
    search_speed: float = 0.05
    search_depth: float = 0.03
    max_wait: float = 0.6

    def validate(self) -> None:
        for name in ("dt", "preview_time", "q_e", "r", "gravity", "search_speed", "search_depth", "max_wait"):
            _num(f"wpg.{name}", getattr(self, name), positive=True)
        for name in ("online", "replan_from_estimate"):
            if not isinstance(getattr(self, name), bool):
                raise ValueError(f"wpg.{name} must be true or false, got {getattr(self, name)!r}")


def cart_table(dt: float, com_height: float, gravity: float = 9.81):
    """(A (3,3), B (3,), C (3,)) of the sampled cart-table model with jerk input."""
    A = np.array([[1.0, dt, dt * dt / 2.0], [0.0, 1.0, dt], [0.0, 0.0, 1.0]])
    B = np.array([dt**3 / 6.0, dt * dt / 2.0, dt])
    C = np.array([1.0, 0.0, -com_height / gravity])
    return A, B, C


def preview_gains(dt: float, com_height: float, gravity: float, preview_steps: int, q_e: float, r: float):
    """Kajita's preview-control gains (Katayama's integral-action form).

    Returns (G_i, G_x (3,), G_p (preview_steps,)) for the law
    u_k = −G_i Σ_{j≤k} (p_j − p^ref_j) − G_x x_k − Σ_{j=1}^{N} G_p[j−1] p^ref_{k+j}.
    """
    from scipy.linalg import solve_discrete_are

    A, B, C = cart_table(dt, com_height, gravity)
    At = np.zeros((4, 4))
    At[0, 0] = 1.0
    At[0, 1:] = C @ A
    At[1:, 1:] = A
    Bt = np.r_[C @ B, B][:, None]
    It = np.array([1.0, 0.0, 0.0, 0.0])
    Q = q_e * np.outer(It, It)
    R = np.array([[r]])
    P = solve_discrete_are(At, Bt, Q, R)
    S = (R + Bt.T @ P @ Bt)[0, 0]
    K = (Bt.T @ P @ At)[0] / S
    G_i, G_x = K[0], K[1:]
    Ac = At - Bt @ K[None, :]
    X = -Ac.T @ P @ It
    G_p = np.empty(preview_steps)
    G_p[0] = -G_i
    for j in range(1, preview_steps):
        G_p[j] = (Bt[:, 0] @ X) / S
        X = Ac.T @ X
    return G_i, G_x, G_p


def _quintic(tau: float):
    """s, ds/dτ, d²s/dτ² of 10τ³ − 15τ⁴ + 6τ⁵ on [0, 1] (clamped outside)."""
    if tau <= 0.0:
        return 0.0, 0.0, 0.0
    if tau >= 1.0:
        return 1.0, 0.0, 0.0
    t2 = tau * tau
    return (t2 * tau * (10.0 - 15.0 * tau + 6.0 * t2), 30.0 * t2 * (1.0 - tau) ** 2, 60.0 * tau * (1.0 - tau) * (1.0 - 2.0 * tau))


def _bump(tau: float):
    """b, db/dτ, d²b/dτ² of 64 τ³ (1 − τ)³ (0 at both ends, 1 at τ = 1/2)."""
    if tau <= 0.0 or tau >= 1.0:
        return 0.0, 0.0, 0.0
    u = 1.0 - tau
    return (
        64.0 * tau**3 * u**3,
        192.0 * tau**2 * u**2 * (u - tau),
        384.0 * tau * u * (u * u - 3.0 * tau * u + tau * tau),
    )


def swing_trajectory(start, end, height: float, duration: float, t: float):
    """Swing-foot pose (x, y, z, yaw), velocity and acceleration (4,) at time t (s)
    since lift-off; start/end: (x, y, yaw) on the ground (m, m, rad); height (m)."""
    tau = t / duration
    s, ds, dds = _quintic(tau)
    b, db, ddb = _bump(tau)
    d = np.array([end[0] - start[0], end[1] - start[1], 0.0, _wrap(end[2] - start[2])])
    p0 = np.array([start[0], start[1], 0.0, start[2]])
    pos = p0 + s * d
    vel = ds / duration * d
    acc = dds / duration**2 * d
    pos[2] = height * b
    vel[2] = height * db / duration
    acc[2] = height * ddb / duration**2
    return pos, vel, acc


@dataclass
class _Segment:
    t0: float
    t1: float
    phase: str  # "dsp" / "ssp"
    stance: str  # SSP: the stance side; DSP: the tie-break side (the next/last stance)
    swing: str | None  # SSP: the swinging side
    zmp_from: np.ndarray
    zmp_to: np.ndarray
    feet: dict  # side -> (x, y, yaw) of the feet on the ground at the segment start
    swing_to: tuple | None
    heights: dict | None = None  # side -> z (m) of the feet on the ground (None: all 0)


@dataclass
class PatternSample:
    """The references at one instant (world frame).

    t (s); phase "dsp"/"ssp"; stance: the SSP support side, in DSP the foot closer to
    the ZMP reference (on a tie, e.g. standing at the start or the end: the stance foot
    of the next SSP, or of the last one at the end); contact_right / contact_left: support flags;
    foot_right / foot_left: sole poses (x, y, z, yaw) (m, rad), foot_*_vel their rates
    (m/s, rad/s); com, comd, comdd: COM position/velocity/acceleration (2,) (m, m/s,
    m/s²) at height com_height (m); zmp: the ZMP reference (2,) (m).
    """

    t: float
    phase: str
    stance: str
    contact_right: bool
    contact_left: bool
    foot_right: np.ndarray
    foot_left: np.ndarray
    foot_right_vel: np.ndarray
    foot_left_vel: np.ndarray
    com: np.ndarray
    comd: np.ndarray
    comdd: np.ndarray
    zmp: np.ndarray
    com_height: float

    def pose(self, side: str) -> np.ndarray:
        """(x, y, yaw) of a foot's sole centre, for the distribution layer."""
        f = self.foot_right if side == "right" else self.foot_left
        return np.array([f[0], f[1], f[3]])


def _xy(pose) -> np.ndarray:
    return np.array(pose[:2], dtype=float)


def build_schedule(plan: "FootstepPlan", t: float, feet: dict, steps, lead=None, heights=None):
    """The phase segments of a walk from time ``t`` (s): feet on the ground at ``feet``
    (side -> (x, y, yaw)), ``steps`` (footsteps) still to take. Returns (segments,
    final feet).

    lead: None — the plan's start: initial hold (ZMP at the middle of the feet) and
    initial DSP (to the first stance foot); or (zmp_from (2,), landed side) — a foot has
    just touched down: the first segment is the double support that follows it, the ZMP
    from ``zmp_from`` to the landed foot's centre (to the middle of the feet, then the
    final hold, when no step is left). heights: side -> z (m) of the feet on the ground
    now (default 0); a footstep still to take lands at the height of the foot it steps
    from (terrain-blind: the ground is taken as level with the stance foot).
    """
    segs = []
    feet = dict(feet)
    z = {"right": 0.0, "left": 0.0} if heights is None else dict(heights)
    n = len(steps)
    if lead is None:
        first_stance = _other(steps[0].side)
        mid = 0.5 * (_xy(feet["right"]) + _xy(feet["left"]))
        if plan.initial_hold > 0:
            segs.append(_Segment(t, t + plan.initial_hold, "dsp", first_stance, None, mid, mid, dict(feet), None,
                                 dict(z)))
            t += plan.initial_hold
        segs.append(_Segment(t, t + plan.initial_dsp, "dsp", first_stance, None, mid, _xy(feet[first_stance]),
                             dict(feet), None, dict(z)))
        t += plan.initial_dsp
    else:
        zmp_from, landed = lead
        t = _transfer(segs, plan, t, feet, z, np.asarray(zmp_from, dtype=float), landed, last=n == 0)
    for k, step in enumerate(steps):
        stance = _other(step.side)
        c = _xy(feet[stance])
        segs.append(_Segment(t, t + plan.ssp, "ssp", stance, step.side, c, c, dict(feet), step.pose, dict(z)))
        t += plan.ssp
        feet[step.side] = step.pose
        z[step.side] = z[stance]
        t = _transfer(segs, plan, t, feet, z, c, step.side, last=k == n - 1)
    return segs, feet


def _transfer(segs: list, plan: "FootstepPlan", t: float, feet: dict, z: dict, zmp_from, landed: str,
              last: bool) -> float:
    """Append the double support after ``landed`` touched down (the final one and the
    final hold when ``last``); return the time after it."""
    if not last:
        segs.append(_Segment(t, t + plan.dsp, "dsp", landed, None, zmp_from, _xy(feet[landed]), dict(feet), None,
                             dict(z)))
        return t + plan.dsp
    end = 0.5 * (_xy(feet["right"]) + _xy(feet["left"]))
    stance = _other(landed)
    segs.append(_Segment(t, t + plan.final_dsp, "dsp", stance, None, zmp_from, end, dict(feet), None, dict(z)))
    t += plan.final_dsp
    if plan.final_hold > 0:
        segs.append(_Segment(t, t + plan.final_hold, "dsp", stance, None, end, end, dict(feet), None, dict(z)))
        t += plan.final_hold
    return t


class WalkingPattern:
    """A generated walking pattern (build with ``WalkingPattern.generate(plan)``).

    Grid arrays (n = number of samples, spacing ``dt``): ``t`` (n,), ``com``, ``comd``,
    ``comdd``, ``zmp_ref``, ``zmp_model`` (n, 2) (``zmp_model`` = c − c̈ z_c/g of the
    generated COM), ``foot_right`` / ``foot_left`` (n, 4), ``phase`` (n,) str,
    ``contact`` (n, 2) bool; ``zmp_tracking_error`` (2,) max |zmp_model − zmp_ref| (m)
    (paper plan: 0.11 mm on x, 1.6 mm on y).
    """

    def __init__(self, plan: FootstepPlan, config: WpgConfig | None = None):
        self.plan = plan
        self.config = config or WpgConfig()
        cfg = self.config
        self.dt = _num("dt", cfg.dt, positive=True)
        _num("preview_time", cfg.preview_time, positive=True)
        _num("q_e", cfg.q_e, positive=True)
        _num("r", cfg.r, positive=True)
        self.gravity = _num("gravity", cfg.gravity, positive=True)
        self.com_height = plan.com_height
        self.duration = plan.duration
        self._build_segments()
        self._starts = [s.t0 for s in self._segments]
        self._run_preview()
        self._fill_arrays()

    @classmethod
    def generate(cls, plan: FootstepPlan, config: WpgConfig | None = None) -> "WalkingPattern":
        return cls(plan, config)

    # -------------------------------------------------------------- schedule
    def _build_segments(self) -> None:
        p = self.plan
        feet = {"right": tuple(p.initial_right), "left": tuple(p.initial_left)}
        self._segments, self._final_feet = build_schedule(p, 0.0, feet, p.steps)

    def _segment(self, t: float) -> _Segment:
        i = bisect.bisect_right(self._starts, t) - 1
        return self._segments[min(max(i, 0), len(self._segments) - 1)]

    def zmp_reference(self, t: float, seg: _Segment | None = None) -> np.ndarray:
        """The ZMP reference (2,) at time t (s)."""
        seg = seg or self._segment(t)
        s = _quintic((t - seg.t0) / (seg.t1 - seg.t0))[0]
        return seg.zmp_from + s * (seg.zmp_to - seg.zmp_from)

    def feet(self, t: float, seg: _Segment | None = None):
        """(pose_R, pose_L, vel_R, vel_L, contact_R, contact_L, segment) at time t (s);
        poses (x, y, z, yaw)."""
        seg = seg or self._segment(t)
        out = {}
        for side in SIDES:
            if seg.phase == "ssp" and side == seg.swing and t <= seg.t1:
                pos, vel, _ = swing_trajectory(seg.feet[side], seg.swing_to, self.plan.step_height,
                                               seg.t1 - seg.t0, max(t - seg.t0, 0.0))
                out[side] = (pos, vel, False)
            else:
                f = seg.feet[side] if not (seg.phase == "ssp" and side == seg.swing) else seg.swing_to
                out[side] = (np.array((f[0], f[1], 0.0, f[2])), np.zeros(4), True)
        return out["right"][0], out["left"][0], out["right"][1], out["left"][1], out["right"][2], out["left"][2], seg

    # -------------------------------------------------------------- preview
    def _run_preview(self) -> None:
        cfg = self.config
        dt = self.dt
        n = int(math.floor(self.duration / dt + 1e-9)) + 1
        npv = max(1, int(round(cfg.preview_time / dt)))
        self._G = preview_gains(dt, self.com_height, self.gravity, npv, cfg.q_e, cfg.r)
        G_i, G_x, G_p = self._G
        A, B, C = cart_table(dt, self.com_height, self.gravity)
        t_all = np.arange(n + npv + 1) * dt
        ref = np.array([self.zmp_reference(min(t, self.duration)) for t in t_all])  # hold after the end
        # preview term of every tick at once: Σ_j G_p[j] ref[k+1+j]
        windows = np.lib.stride_tricks.sliding_window_view(ref[1:], npv, axis=0)  # (n+1, 2, npv)
        preview = windows[:n] @ G_p  # (n, 2)
        x = np.zeros((3, 2))
        x[0] = ref[0]  # COM at rest above the initial ZMP
        err_sum = np.zeros(2)
        states = np.empty((n, 3, 2))
        jerks = np.empty((n, 2))
        for k in range(n):
            states[k] = x
            err_sum += C @ x - ref[k]
            u = -G_i * err_sum - G_x @ x - preview[k]
            jerks[k] = u
            x = A @ x + np.outer(B, u)
        self._poly = np.concatenate([states, jerks[:, None, :]], axis=1)  # (n, 4, 2): c, ċ, c̈, jerk
        self.t = np.arange(n) * dt
        self.com, self.comd, self.comdd = states[:, 0], states[:, 1], states[:, 2]
        self.jerk = jerks
        self.zmp_ref = ref[:n]
        self.zmp_model = states[:, 0] - self.com_height / self.gravity * states[:, 2]
        #: max |ZMP of the COM − ZMP reference| over the pattern, per axis (m)
        self.zmp_tracking_error = np.abs(self.zmp_model - self.zmp_ref).max(axis=0)
        self._final_state = x  # one sample past the last

    def _fill_arrays(self) -> None:
        n = len(self.t)
        self.foot_right = np.empty((n, 4))
        self.foot_left = np.empty((n, 4))
        self.contact = np.empty((n, 2), dtype=bool)
        self.phase = np.empty(n, dtype=object)
        for k, t in enumerate(self.t):
            pR, pL, _, _, cR, cL, seg = self.feet(t)
            self.foot_right[k], self.foot_left[k] = pR, pL
            self.contact[k] = (cR, cL)
            self.phase[k] = seg.phase

    # -------------------------------------------------------------- queries
    @property
    def final_com(self) -> np.ndarray:
        """COM (x, y) at the end of the pattern (m)."""
        return self.com[-1].copy()

    def sample(self, t: float) -> PatternSample:
        """All references at time t (s); before 0 and after ``duration`` they hold."""
        try:
            t = float(t)
        except (TypeError, ValueError):
            raise ValueError(f"t must be a number (s), got {t!r}") from None
        if not math.isfinite(t):
            raise ValueError(f"t must be finite (s), got {t!r}")
        t = min(max(t, 0.0), self.duration)
        k = min(int(t / self.dt + 1e-9), len(self.t) - 1)
        s = t - k * self.dt
        # exact cubic of the held jerk between samples
        M = np.array([[1.0, s, 0.5 * s * s, s**3 / 6.0], [0.0, 1.0, s, 0.5 * s * s], [0.0, 0.0, 1.0, s]])
        com, comd, comdd = M @ self._poly[k]
        pR, pL, vR, vL, cR, cL, seg = self.feet(t)
        zmp = self.zmp_reference(t, seg)
        if seg.phase == "ssp":
            stance = seg.stance
        else:
            dR = (zmp[0] - pR[0]) ** 2 + (zmp[1] - pR[1]) ** 2
            dL = (zmp[0] - pL[0]) ** 2 + (zmp[1] - pL[1]) ** 2
            stance = seg.stance if abs(dL - dR) <= 1e-12 else ("left" if dL < dR else "right")
        return PatternSample(t, seg.phase, stance, cR, cL, pR, pL, vR, vL, com, comd, comdd, zmp, self.com_height)

    def plot(self, path) -> Path:
        """PNG of the pattern: ZMP reference, model ZMP and COM on x and y over time,
        and the footprints seen from above. Written atomically."""
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        from walking_control.distribution import foot_polygon

        path = Path(path)
        fig, axes = plt.subplots(1, 3, figsize=(15, 4.2))
        for i, name in enumerate("xy"):
            ax = axes[i]
            ax.plot(self.t, self.zmp_ref[:, i], label="ZMP reference")
            ax.plot(self.t, self.zmp_model[:, i], "--", label="ZMP of the COM (c − c̈/ω²)")
            ax.plot(self.t, self.com[:, i], label="COM")
            ax.set_xlabel("t [s]")
            ax.set_ylabel(f"{name} [m]")
            ax.grid(True, alpha=0.3)
            ax.legend(fontsize=8)
        ax = axes[2]
        feet = [("right", self.plan.initial_right), ("left", self.plan.initial_left)] + [(s.side, s.pose) for s in self.plan.steps]
        for side, pose in feet:
            poly = foot_polygon(pose[:2], pose[2], 0.224, 0.13)
            ax.fill(poly[:, 0], poly[:, 1], alpha=0.25, color="tab:red" if side == "right" else "tab:blue")
        ax.plot(self.zmp_ref[:, 0], self.zmp_ref[:, 1], label="ZMP reference")
        ax.plot(self.com[:, 0], self.com[:, 1], label="COM")
        ax.set_aspect("equal")
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        ax.legend(fontsize=8)
        ax.grid(True, alpha=0.3)
        fig.suptitle(f"Walking pattern: {len(self.plan.steps)} footsteps, {self.duration:.1f} s")
        fig.tight_layout()
        try:
            save_figure(fig, path, dpi=110)
        finally:
            plt.close(fig)
        return path


def generate_pattern(plan: FootstepPlan, config: WpgConfig | None = None) -> WalkingPattern:
    """Shorthand for ``WalkingPattern.generate(plan, config)``."""
    return WalkingPattern(plan, config)
