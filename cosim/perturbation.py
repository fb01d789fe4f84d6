"""Disturbances and model errors of one walk: what a robustness campaign varies.

A :class:`Perturbation` changes a scenario's walk away from the nominal one. Every
field has a neutral default (no push, scale 1, no payload, no bias), so
``Perturbation()`` is the nominal walk. Fields (SI units unless stated):

=========================  =========================================================
``stone_max``              [m] largest stone diameter of the gravel (the scenario's
                           ``[terrain] stone_max``; gravel terrains only), in (0, 0.05]
``push_impulse``           [N·s] horizontal push on the pelvis (at its centre of
                           mass), a constant force of ``impulse / 0.1 s`` for 0.1 s;
                           in [0, 100] (100 N·s would move the 39 kg robot at 2.6 m/s)
``push_direction``         [deg] of the push in the ground plane: 0 = forward (+x),
                           90 = to the left (+y); in [-360, 360]
``push_phase``             when the push is centred: a fraction in [0, 1] of the gait
                           cycle of the plan's middle footstep (footstep ⌈n/2⌉: 0 =
                           the swing foot lifts off, the cycle is that step's SSP and
                           the DSP after it), or ``"ssp"`` (mid-swing) / ``"dsp"``
                           (the middle of the double support that follows)
``sole_stiffness_scale``   the simulated sole's Young's modulus over the one the
                           controller's ``SoleModel`` assumes, in (0, 10]: the bed
                           sole is calibrated (same rule) to ``scale × K6``; the FFRF
                           foam gets ``scale × E``; not for the rigid sole
``tp_scale``               the controller's ZMP lag time constant T_p
                           (``ControllerConfig().zmp_com.tp``) over its configured
                           value, in (0, 10]; the simulated robot is unchanged
``payload``                [kg] a point mass at the simulated torso's centre of mass
                           (the controller's model is unchanged), in [0, 20]
``joint_stiffness_scale``  the simulated servos' stiffness Kp over the scenario's,
                           in (0, 10] (``full_torque_error`` divided by it; Kd keeps
                           its damping ratio)
``ft_bias``                [N] constant bias added to the vertical force (sensor z)
                           of both F/T sensors, in [-100, 100]
=========================  =========================================================

A bad value raises a one-line ``ValueError`` naming the field and what is allowed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace

import numpy as np

from sole_fem.gait import PHASES, Phase

#: duration of the pelvis push [s]
PUSH_DURATION = 0.1
PUSH_PHASES = PHASES  # sole_fem.gait.PHASES: "ssp", "dsp"

# field -> (low, high, low inclusive, unit); all floats
_BOUNDS = {
    "stone_max": (0.0, 0.05, False, "m"),
    "push_impulse": (0.0, 100.0, True, "N·s"),
    "push_direction": (-360.0, 360.0, True, "deg"),
    "sole_stiffness_scale": (0.0, 10.0, False, ""),
    "tp_scale": (0.0, 10.0, False, ""),
    "payload": (0.0, 20.0, True, "kg"),
    "joint_stiffness_scale": (0.0, 10.0, False, ""),
    "ft_bias": (-100.0, 100.0, True, "N"),
}


def allowed_text(name: str) -> str:
    """What values ``name`` allows, as text for error messages."""
    if name == "push_phase":
        return 'a number in [0, 1] (fraction of the gait cycle) or "ssp" or "dsp"'
    lo, hi, lo_in, unit = _BOUNDS[name]
    unit = f" {unit}" if unit else ""
    return f"a number in {'[' if lo_in else '('}{lo:g}, {hi:g}]{unit}"


def check_value(name: str, value):
    """``value`` checked (and made float) for field ``name``; one-line ValueError if bad."""
    if name == "push_phase":
        if isinstance(value, str) and value in PUSH_PHASES:
            return value
        ok = isinstance(value, (int, float, np.floating, np.integer)) and not isinstance(value, bool)
        if ok and math.isfinite(float(value)) and 0.0 <= float(value) <= 1.0:
            return float(value)
        raise ValueError(f"push_phase = {value!r} is invalid; allowed: {allowed_text(name)}")
    if name not in _BOUNDS:
        raise ValueError(f"perturbation {name!r} is unknown; allowed: {', '.join(FIELDS)}")
    lo, hi, lo_in, _ = _BOUNDS[name]
    ok = isinstance(value, (int, float, np.floating, np.integer)) and not isinstance(value, bool)
    v = float(value) if ok else float("nan")
    if not (ok and math.isfinite(v) and (v >= lo if lo_in else v > lo) and v <= hi):
        raise ValueError(f"{name} = {value!r} is invalid; allowed: {allowed_text(name)}")
    return v


@dataclass(frozen=True)
class PelvisPush:
    """A constant world force ``force`` [N] (3,) on the pelvis over
    ``[t_start, t_start + duration)`` [s] of the simulation clock (the plan's time)."""

    t_start: float
    duration: float
    force: tuple

    def force_over(self, t0: float, h: float) -> np.ndarray:
        """The force to apply over the step [t0, t0 + h]: the push times the fraction
        of the step it overlaps, so the impulse is exact whatever the step size."""
        overlap = min(t0 + h, self.t_start + self.duration) - max(t0, self.t_start)
        if overlap <= 0.0 or h <= 0.0:
            return np.zeros(3)
        return np.asarray(self.force, float) * (overlap / h)

    @property
    def impulse(self) -> np.ndarray:
        return np.asarray(self.force, float) * self.duration


@dataclass(frozen=True)
class Perturbation:
    """One walk's disturbances and model errors (see the module docstring)."""

    stone_max: float | None = None
    push_impulse: float = 0.0
    push_direction: float = 0.0
    push_phase: float | Phase = "ssp"
    sole_stiffness_scale: float = 1.0
    tp_scale: float = 1.0
    payload: float = 0.0
    joint_stiffness_scale: float = 1.0
    ft_bias: float = 0.0

    def __post_init__(self):
        for f in fields(self):
            v = getattr(self, f.name)
            if f.name == "stone_max" and v is None:
                continue
            object.__setattr__(self, f.name, check_value(f.name, v))

    @classmethod
    def from_dict(cls, values: dict) -> Perturbation:
        bad = sorted(set(values) - set(FIELDS))
        if bad:
            raise ValueError(f"perturbation {bad[0]!r} is unknown; allowed: {', '.join(FIELDS)}")
        return cls(**values)

    def changes(self) -> dict:
        """The fields that differ from the nominal walk (for summaries)."""
        nominal = Perturbation()
        out = {f.name: getattr(self, f.name) for f in fields(self) if getattr(self, f.name) != getattr(nominal, f.name)}
        if self.push_impulse:  # a push has a direction and a phase
            out["push_direction"] = self.push_direction
            out["push_phase"] = self.push_phase
        else:  # which mean nothing without one
            out.pop("push_direction", None)
            out.pop("push_phase", None)
        return out

    # ------------------------------------------------------------ applied to a walk
    def apply_to_scenario(self, sc):
        """The scenario with this perturbation's terrain, sensor and servo changes."""
        where = str(sc.path) if sc.path else f"scenario {sc.name!r}"
        changes = {}
        if self.stone_max is not None:
            if sc.terrain_kind == "flat":
                raise ValueError(f"stone_max needs a gravel terrain; {where} is flat")
            lo = sc.terrain.get("stone_min", 0.010)
            if self.stone_max < lo:
                raise ValueError(
                    f"stone_max = {self.stone_max} m is below the scenario's stone_min = "
                    f"{lo} m; allowed: stone_max >= stone_min"
                )
            changes["terrain"] = {**sc.terrain, "stone_max": self.stone_max}
        if self.ft_bias:
            noise = dict(sc.noise)
            bias = np.asarray(noise.get("ft_force_bias", (0.0, 0.0, 0.0)), float)
            noise["ft_force_bias"] = (float(bias[0]), float(bias[1]), float(bias[2]) + self.ft_bias)
            changes["noise"] = noise
        if self.joint_stiffness_scale != 1.0:
            from cosim.servos import ServoGains

            fte = sc.servo.get("full_torque_error", ServoGains().full_torque_error)
            changes["servo"] = {**sc.servo, "full_torque_error": fte / self.joint_stiffness_scale}
        return replace(sc, **changes) if changes else sc

    def controller_config(self, config=None):
        """The controller configuration with T_p scaled (None: unchanged / default)."""
        if self.tp_scale == 1.0:
            return config
        from walking_control.config import ControllerConfig

        cfg = config if config is not None else ControllerConfig()
        return replace(cfg, zmp_com=replace(cfg.zmp_com, tp=cfg.zmp_com.tp * self.tp_scale))

    def push(self, plan) -> PelvisPush | None:
        """The pelvis push on the plan's clock (None without a push)."""
        if not self.push_impulse:
            return None
        t_mid = push_time(plan, self.push_phase)
        a = math.radians(self.push_direction)
        f = self.push_impulse / PUSH_DURATION
        return PelvisPush(
            t_start=t_mid - 0.5 * PUSH_DURATION, duration=PUSH_DURATION, force=(f * math.cos(a), f * math.sin(a), 0.0)
        )


FIELDS = tuple(f.name for f in fields(Perturbation))


def push_cycle(plan) -> tuple[float, float, float]:
    """(start [s], SSP [s], DSP after it [s]) of the gait cycle of footstep ⌈n/2⌉
    (see ``walking_control.wpg``'s timeline)."""
    n = len(plan.steps)
    k = (n + 1) // 2  # 1-based footstep
    start = plan.initial_hold + plan.initial_dsp + (k - 1) * (plan.ssp + plan.dsp)
    dsp = plan.dsp if k < n else plan.final_dsp
    return start, plan.ssp, dsp


def push_time(plan, phase) -> float:
    """Plan time [s] at which a push of ``phase`` is centred."""
    start, ssp, dsp = push_cycle(plan)
    if phase == "ssp":
        return start + 0.5 * ssp
    if phase == "dsp":
        return start + ssp + 0.5 * dsp
    return start + float(phase) * (ssp + dsp)


def scaled_sole_model(sole_model, scale: float):
    """``sole_model`` of a foam ``scale`` times as stiff (K6 and J times ``scale``,
    the nominal deformation divided by it)."""
    if scale == 1.0:
        return sole_model
    return replace(
        sole_model,
        K6=np.asarray(sole_model.K6) * scale,
        J=np.asarray(sole_model.J) * scale,
        delta0=np.asarray(sole_model.delta0) / scale,
    )
