"""One configuration object for the whole controller, loaded from / saved to TOML.

``ControllerConfig`` aggregates one dataclass per block of the paper's Fig. 2, each with
the paper's defaults and its own documentation:

=================  ==========================================  ===================
TOML section       dataclass                                   block
=================  ==========================================  ===================
``[controller]``   :class:`ControllerOptions` (this module)    composition, modes
``[wpg]``          ``walking_control.wpg.WpgConfig``           pattern generator
``[zmp_com]``      ``walking_control.zmp_com.ZmpComConfig``    ZMP-COM tracking
``[distribution]`` ``walking_control.distribution.DistributionConfig``  force split
``[admittance]``   ``walking_control.admittance.AdmittanceConfig``      foot admittance
``[observer]``     ``walking_control.observer.ObserverConfig`` state observer
``[wbc]``          ``walking_control.wbc.WbcConfig``           whole-body QP
=================  ==========================================  ===================

A TOML file may give any subset of sections and keys; missing ones keep their
defaults. An unknown section or key, or a value of the wrong type, raises
``ValueError`` naming it and listing what is allowed. ``save`` writes atomically
(temporary file in the same folder, then ``os.replace``).

Shared physical constants must agree between blocks: ``validate`` checks that the tick
(``controller.dt``, ``zmp_com.dt``, ``observer.dt``, ``wbc.dt``), the COM height
(``zmp_com.com_height``, ``distribution.com_height``) and gravity agree, and raises
``ValueError`` otherwise instead of silently using one of them. It also checks the ranges
that depend on that tick: −2/dt < ``admittance.lambda_a`` < 0 (the explicit Euler step,
docs/controller.md §4), ``admittance.leak_time_constant`` and ``tp_estimator.memory`` at
least one tick, ``tp_estimator.band_hz`` below the Nyquist frequency 1/(2 dt). ``load``
prefixes any such error with "controller configuration <file>: ".
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path

from sole_fem.atomic import write_text
from sole_fem.checks import time_step
from sole_fem.toml_file import read_toml
from walking_control.admittance import AdmittanceConfig
from walking_control.distribution import DistributionConfig
from walking_control.observer import ObserverConfig
from walking_control.odometry import OdometryConfig
from walking_control.safety import SafetyConfig
from walking_control.tp_estimator import TpEstimatorConfig
from walking_control.wbc import WbcConfig
from walking_control.wpg import WpgConfig
from walking_control.zmp_com import ZmpComConfig

__all__ = ["ControllerOptions", "ControllerConfig", "MODES", "KF_LAWS", "PRESETS", "controller_preset"]

#: named controller configurations: "default" (this package's stabilizer: leg odometry,
#: online pattern, T_p estimate, robust admittance) and "paper" (Pajon et al. 2017 exactly)
PRESETS = ("default", "paper")
PRESETS_DIR = Path(__file__).resolve().parent.parent / "data" / "controllers"

MODES = ("closed_loop", "open_loop", "rigid")
KF_LAWS = ("paper", "fitted")


@dataclass
class ControllerOptions:
    """Controller-level options.

    dt: control period (s), HRP-4's 200 Hz.
    kf_law: which F_z law of the ``SoleModel`` the admittance uses: "fitted" (default: the
        law fitted to the nonlinear FEM, close to the sole's at every load; a sole model
        built from the linear FEM has none and uses its own exact law, k_f = F_z0/F_z) or "paper"
        (k_f = F_z/F_z0 saturated in DSP, fixed in SSP; unstable at low load on a linear
        sole, docs/stabilizer.md §4).
    startup_blend_time: the COM task target moves from the half-sitting COM to the
        pattern's COM reference over this time (s), with a smooth (cosine) blend, so the
        first tick does not ask for a jump.
    reach_margin: a footstep is "beyond leg reach" if at any sample of the plan the
        hip-to-ankle distance would exceed (thigh + shank − reach_margin) (m).
    reach_check_period: plan sampling period of that check (s).
    """

    dt: float = 0.005
    kf_law: str = "fitted"
    startup_blend_time: float = 1.0
    reach_margin: float = 0.01
    reach_check_period: float = 0.05

    def __post_init__(self) -> None:
        time_step(self.dt, "controller.dt")
        if self.kf_law not in KF_LAWS:
            raise ValueError(f"controller.kf_law must be one of {KF_LAWS}, got {self.kf_law!r}")
        if not (math.isfinite(self.startup_blend_time) and self.startup_blend_time >= 0):
            raise ValueError("controller.startup_blend_time must be >= 0 s")
        if not (math.isfinite(self.reach_margin) and 0 <= self.reach_margin < 0.2):
            raise ValueError("controller.reach_margin must be in [0, 0.2) m")
        if not (math.isfinite(self.reach_check_period) and self.reach_check_period > 0):
            raise ValueError("controller.reach_check_period must be > 0 s")


def _section_types() -> dict:
    return {
        "controller": ControllerOptions,
        "wpg": WpgConfig,
        "zmp_com": ZmpComConfig,
        "distribution": DistributionConfig,
        "admittance": AdmittanceConfig,
        "observer": ObserverConfig,
        "odometry": OdometryConfig,
        "tp_estimator": TpEstimatorConfig,
        "safety": SafetyConfig,
        "wbc": WbcConfig,
    }


@dataclass
class ControllerConfig:
    """Every block's configuration (see module docstring)."""

    controller: ControllerOptions = field(default_factory=ControllerOptions)
    wpg: WpgConfig = field(default_factory=WpgConfig)
    zmp_com: ZmpComConfig = field(default_factory=ZmpComConfig)
    distribution: DistributionConfig = field(default_factory=DistributionConfig)
    admittance: AdmittanceConfig = field(default_factory=AdmittanceConfig)
    observer: ObserverConfig = field(default_factory=ObserverConfig)
    odometry: OdometryConfig = field(default_factory=OdometryConfig)
    tp_estimator: TpEstimatorConfig = field(default_factory=TpEstimatorConfig)
    safety: SafetyConfig = field(default_factory=SafetyConfig)
    wbc: WbcConfig = field(default_factory=WbcConfig)

    # ----------------------------------------------------------------- checks
    def validate(self) -> None:
        """Validate every block and the constants they share; raise ``ValueError``.

        Each block checks its own fields on construction (``__post_init__``); they are
        checked again here, as a field may have been set since.
        """
        for name in _section_types():
            dataclasses.replace(getattr(self, name))  # re-runs the block's __post_init__
        dt = self.controller.dt
        for where, v in (("zmp_com.dt", self.zmp_com.dt), ("observer.dt", self.observer.dt), ("wbc.dt", self.wbc.dt)):
            if abs(v - dt) > 1e-12:
                raise ValueError(
                    f"{where} = {v} s differs from controller.dt = {dt} s: every block must run at the control period"
                )
        self._check_tick_ranges(dt)
        if abs(self.zmp_com.com_height - self.distribution.com_height) > 1e-9:
            raise ValueError(
                f"zmp_com.com_height = {self.zmp_com.com_height} m differs from "
                f"distribution.com_height = {self.distribution.com_height} m"
            )
        if abs(self.zmp_com.gravity - self.distribution.gravity) > 1e-9:
            raise ValueError("zmp_com.gravity and distribution.gravity differ")
        for key, ref in (("dt", dt), ("gravity", self.zmp_com.gravity)):
            if abs(float(getattr(self.wpg, key)) - ref) > 1e-9:
                raise ValueError(f"wpg.{key} = {getattr(self.wpg, key)} differs from the controller's {key} = {ref}")

    def _check_tick_ranges(self, dt: float) -> None:
        """Ranges that depend on the control period dt (docs/controller.md §4, docs/stabilizer.md §3)."""
        lam = self.admittance.lambda_a
        if not -2.0 / dt < lam < 0:
            raise ValueError(
                f"admittance.lambda_a must be in ({-2.0 / dt:.4g}, 0) 1/s (|lambda_a dt| < 2, the Euler step's "
                f"stability limit at controller.dt = {dt} s), got {lam!r}"
            )
        for where, v in (
            ("admittance.leak_time_constant", self.admittance.leak_time_constant),
            ("tp_estimator.memory", self.tp_estimator.memory),
        ):
            if not v >= dt:
                raise ValueError(f"{where} must be at least one tick (>= controller.dt = {dt} s), got {v!r}")
        if not self.tp_estimator.band_hz < 0.5 / dt:
            raise ValueError(
                f"tp_estimator.band_hz must be below the Nyquist frequency 1/(2 dt) = {0.5 / dt:.4g} Hz, "
                f"got {self.tp_estimator.band_hz!r}"
            )

    # ----------------------------------------------------------------- dict / TOML
    def to_dict(self) -> dict:
        out = {}
        for name in _section_types():
            block = getattr(self, name)
            if block is None:
                continue
            out[name] = {k: _to_toml_value(v) for k, v in dataclasses.asdict(block).items()}
        return out

    @classmethod
    def from_dict(cls, data: dict) -> ControllerConfig:
        if not isinstance(data, dict):
            raise ValueError("a controller configuration must be a table of sections")
        types = _section_types()
        unknown = sorted(set(data) - set(types))
        if unknown:
            raise ValueError(f"unknown configuration section(s) {unknown}; allowed: {sorted(types)}")
        kwargs = {}
        for name, typ in types.items():
            sec = data.get(name, {})
            if not isinstance(sec, dict):
                raise ValueError(f"[{name}] must be a table of keys")
            kwargs[name] = _build(typ, sec, name)
        cfg = cls(**kwargs)
        cfg.validate()
        return cfg

    @classmethod
    def load(cls, path) -> ControllerConfig:
        """Read a TOML file (any subset of sections/keys); a bad value is a ``ValueError``
        naming the file."""
        data = read_toml(path, what="controller configuration file")
        try:
            return cls.from_dict(data)
        except ValueError as exc:
            raise ValueError(f"controller configuration {path}: {exc}") from None

    def save(self, path) -> Path:
        """Write all sections to a TOML file, atomically."""
        import tomli_w

        return write_text(path, tomli_w.dumps(self.to_dict()))


def _to_toml_value(v):
    if isinstance(v, tuple):
        return [_to_toml_value(x) for x in v]
    if isinstance(v, list):
        return [_to_toml_value(x) for x in v]
    if isinstance(v, dict):
        return {k: _to_toml_value(x) for k, x in v.items()}
    return v


def _build(typ, sec: dict, name: str):
    fields = {f.name: f for f in dataclasses.fields(typ)}
    unknown = sorted(set(sec) - set(fields))
    if unknown:
        raise ValueError(f"unknown key(s) {unknown} in [{name}]; allowed: {sorted(fields)}")
    default = typ()
    kwargs = {}
    for key, value in sec.items():
        ref = getattr(default, key)
        kwargs[key] = _coerce(value, ref, f"{name}.{key}")
    return dataclasses.replace(default, **kwargs)


def _coerce(value, ref, where: str):
    """Convert a TOML value to the type of the default ``ref``; ValueError if it cannot."""
    if isinstance(ref, bool):
        if not isinstance(value, bool):
            raise ValueError(f"{where} must be true or false, got {value!r}")
        return value
    if isinstance(ref, int) and not isinstance(ref, bool):
        if isinstance(value, bool) or not isinstance(value, int):
            raise ValueError(f"{where} must be an integer, got {value!r}")
        return value
    if isinstance(ref, float):
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ValueError(f"{where} must be a number, got {value!r}")
        return float(value)
    if isinstance(ref, str):
        if not isinstance(value, str):
            raise ValueError(f"{where} must be a string, got {value!r}")
        return value
    if isinstance(ref, (tuple, list)):
        if not isinstance(value, list):
            raise ValueError(f"{where} must be an array, got {value!r}")
        if ref and all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in ref):
            if not all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in value):
                raise ValueError(f"{where} must be an array of numbers, got {value!r}")
            value = [float(x) for x in value]
        return tuple(value) if isinstance(ref, tuple) else list(value)
    if isinstance(ref, dict):
        if not isinstance(value, dict):
            raise ValueError(f"{where} must be a table, got {value!r}")
        return value
    return value


def controller_preset(spec=None) -> tuple:
    """(ControllerConfig, name) from a preset name ("default", "paper"), a TOML file path
    or a ``ControllerConfig`` (name "custom"); None is "default"."""
    if spec is None or spec == "default":
        return ControllerConfig(), "default"
    if isinstance(spec, ControllerConfig):
        spec.validate()
        return spec, "custom"
    if spec == "paper":
        return ControllerConfig.load(PRESETS_DIR / "paper.toml"), "paper"
    path = Path(spec)
    if path.suffix == ".toml" and path.is_file():
        return ControllerConfig.load(path), str(path)
    raise ValueError(
        f"controller {spec!r} is unknown: give one of {', '.join(PRESETS)} or a .toml configuration file that exists"
    )
