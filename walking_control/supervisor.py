"""The controller's modes: nominal → degraded → safe stop (docs/stabilizer.md §5).

A sensor channel that ``SensorGuard`` still bridges after ``hold_time`` leaves the
nominal mode for **degraded**; ``recover_time`` of clean readings returns to nominal;
degraded for ``degraded_time``, ``qp_failures`` whole-body QP failures in a row, or a
forced stop latch a **safe stop**. Every mode change and every new set of rejected
channels is recorded in ``Supervisor.events`` (time, event, mode, reason).

Public API: ``MODES``; ``Supervisor(config, dt)``: ``update(t, flags, qp_ok, reasons,
force_stop) -> mode``, ``mode``, ``events``.
"""

from __future__ import annotations

from walking_control.safety import FLAGS, SafetyConfig

__all__ = ["MODES", "Supervisor"]

#: controller modes, in order of severity (their index is the logged code)
MODES = ("nominal", "degraded", "safe_stop")


class Supervisor:
    """Nominal → degraded → safe stop (see module docstring)."""

    def __init__(self, config: SafetyConfig | None = None, dt: float = 0.005):
        self.config = config or SafetyConfig()
        self.dt = float(dt)
        self.mode = "nominal"
        self.events: list[dict] = []
        self._bridged_since: dict[str, float] = {}
        self._clean_since: float | None = None
        self._degraded_since: float | None = None
        self._qp_fail = 0
        self._last_flags = 0

    def update(self, t: float, flags: int, qp_ok: bool = True, reasons=(), force_stop: str | None = None) -> str:
        """Advance with this tick's sensor ``flags`` (``FLAGS`` mask) and the previous
        QP solve's status; returns the mode."""
        if not flags and qp_ok and not force_stop and self.mode == "nominal" and not self._bridged_since:
            # the common tick: nothing bridged, nothing to count, nothing to switch to
            self._last_flags = 0
            self._qp_fail = 0
            return self.mode
        cfg = self.config
        if flags != self._last_flags and flags:
            self.events.append(
                {
                    "t": t,
                    "event": "sensor_rejected",
                    "mode": self.mode,
                    "reason": "; ".join(reasons) or f"flags {flags}",
                }
            )
        self._last_flags = flags
        for name, bit in FLAGS.items():
            if flags & bit:
                self._bridged_since.setdefault(name, t)
            else:
                self._bridged_since.pop(name, None)
        self._qp_fail = 0 if qp_ok else self._qp_fail + 1
        if self.mode == "safe_stop":
            return self.mode
        if force_stop:
            return self._enter(t, "safe_stop", force_stop)
        if self._qp_fail >= cfg.qp_failures:
            return self._enter(t, "safe_stop", f"{self._qp_fail} whole-body QP failures in a row")
        long = [n for n, t0 in self._bridged_since.items() if t - t0 >= cfg.hold_time - 1e-9]
        if self.mode == "nominal" and long:
            self._enter(t, "degraded", f"{', '.join(long)} bridged for more than {cfg.hold_time} s")
        if self.mode == "degraded":
            if flags:
                self._clean_since = None
            elif self._clean_since is None:
                self._clean_since = t
            if self._clean_since is not None and t - self._clean_since >= cfg.recover_time - 1e-9:
                self._enter(t, "nominal", f"clean readings for {cfg.recover_time} s")
            elif self._degraded_since is not None and t - self._degraded_since >= cfg.degraded_time - 1e-9:
                self._enter(t, "safe_stop", f"degraded for {cfg.degraded_time} s")
        return self.mode

    def _enter(self, t: float, mode: str, reason: str) -> str:
        if mode != self.mode:
            self.events.append({"t": t, "event": "mode", "mode": mode, "reason": reason})
            self.mode = mode
            self._degraded_since = t if mode == "degraded" else None
            self._clean_since = None
        return mode
