"""The fallback supervisor: nominal → degraded → recovered, degraded → safe stop, QP
failures, a forced stop, the events it records."""

import pytest

from walking_control.safety import FLAGS, SafetyConfig
from walking_control.supervisor import MODES, Supervisor

DT = 0.005


def test_supervisor_degrades_recovers_and_stops():
    cfg = SafetyConfig(hold_time=0.05, recover_time=0.1, degraded_time=0.5, qp_failures=3)
    sup = Supervisor(cfg, DT)
    t = 0.0
    for _ in range(8):  # 40 ms bridged: still nominal
        assert sup.update(t, FLAGS["ft_right"]) == "nominal"
        t += DT
    for _ in range(4):
        sup.update(t, FLAGS["ft_right"])
        t += DT
    assert sup.mode == "degraded"
    for _ in range(25):
        sup.update(t, 0)
        t += DT
    assert sup.mode == "nominal"
    modes = [e["mode"] for e in sup.events if e["event"] == "mode"]
    assert modes == ["degraded", "nominal"]
    while t < 2.0 and sup.mode != "safe_stop":
        sup.update(t, FLAGS["imu"])
        t += DT
    assert sup.mode == "safe_stop"
    assert sup.update(t + 1.0, 0) == "safe_stop"  # latched
    sup = Supervisor(cfg, DT)
    for k in range(3):
        sup.update(k * DT, 0, qp_ok=False)
    assert sup.mode == "safe_stop" and "QP" in sup.events[-1]["reason"]


def test_a_forced_stop_latches_and_every_new_rejection_is_recorded_once():
    sup = Supervisor(SafetyConfig(), DT)
    sup.update(0.0, FLAGS["gyro"], reasons=("gyro not finite",))
    sup.update(DT, FLAGS["gyro"], reasons=("gyro not finite",))  # the same set: not again
    sup.update(2 * DT, FLAGS["gyro"] | FLAGS["ft_left"])
    rejected = [e for e in sup.events if e["event"] == "sensor_rejected"]
    assert [e["reason"] for e in rejected] == ["gyro not finite", f"flags {FLAGS['gyro'] | FLAGS['ft_left']}"]
    assert sup.mode == "nominal"  # 10 ms bridged is far below hold_time
    assert sup.update(3 * DT, 0, force_stop="operator stop") == "safe_stop"
    assert sup.events[-1] == {"t": 3 * DT, "event": "mode", "mode": "safe_stop", "reason": "operator stop"}
    assert sup.update(10.0, 0) == "safe_stop" and MODES.index(sup.mode) == 2


def test_the_old_import_path_gives_the_same_objects():
    from walking_control import safety, supervisor

    assert safety.Supervisor is supervisor.Supervisor and safety.MODES is supervisor.MODES
    with pytest.raises(AttributeError, match="no attribute 'Nope'"):
        _ = safety.Nope


def test_clean_ticks_reset_the_failure_count_and_the_rejection_memory():
    """A clean, solved tick between QP failures breaks the run ("in a row"), and a
    channel rejected again after clean ticks is recorded again."""
    sup = Supervisor(SafetyConfig(qp_failures=2), DT)
    for k, ok in enumerate((False, True, False, True, False)):
        assert sup.update(k * DT, 0, qp_ok=ok) == "nominal"
    assert sup.update(5 * DT, 0, qp_ok=False) == "safe_stop"  # two in a row
    sup = Supervisor(SafetyConfig(), DT)
    for k, flags in enumerate((FLAGS["gyro"], 0, 0, FLAGS["gyro"])):
        sup.update(k * DT, flags)
    assert [e["event"] for e in sup.events] == ["sensor_rejected", "sensor_rejected"]
    assert sup._bridged_since == {"gyro": 3 * DT}  # bridged anew since its second rejection
