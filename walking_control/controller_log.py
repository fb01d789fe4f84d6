"""The walking controller's log: one packed row of floats per tick.

``LOG_KEYS`` names every signal and its per-tick shape (per-foot signals have
``_right`` / ``_left`` suffixes; ``time_<block>_us`` is each block's wall time, the
blocks being ``BLOCKS``); ``TickLog`` stores the rows in a growing preallocated buffer
and returns them as a dict of arrays, the string signals (``phase``, ``stance``)
decoded and the contact flags as booleans. A row is packed as ``VECTOR_KEYS`` (the
signals with a shape) then ``SCALAR_KEYS``, each group in ``LOG_KEYS`` order.
"""

from __future__ import annotations

import numpy as np

__all__ = ["BLOCKS", "LOG_KEYS", "SCALAR_KEYS", "VECTOR_KEYS", "TickLog"]

BLOCKS = ("safety", "observer_wpg", "zmp_com", "distribution", "admittance", "wbc", "log")

#: name -> row shape (per tick) of the logged signals
LOG_KEYS = {
    "t": (),
    "phase": (),  # "dsp" / "ssp"
    "stance": (),  # "right" / "left"
    "com_ref": (3,),
    "comd_ref": (3,),
    "com_target": (3,),
    "com_meas": (3,),
    "comd_meas": (3,),
    "com_cmd": (3,),
    "zmp_ref": (2,),
    "zmp_cmd": (2,),
    "zmp_dist": (2,),
    "zmp_meas": (2,),
    "zmp_integral": (2,),
    "fz_ref_right": (),
    "fz_ref_left": (),
    "fz_meas_right": (),
    "fz_meas_left": (),
    "cop_ref_right": (2,),
    "cop_ref_left": (2,),
    "cop_meas_right": (2,),
    "cop_meas_left": (2,),
    "mu_ref_right": (6,),
    "mu_ref_left": (6,),
    "mu_meas_right": (6,),
    "mu_meas_left": (6,),
    "offset_right": (6,),
    "offset_left": (6,),
    "contact_ref_right": (),
    "contact_ref_left": (),
    "contact_meas_right": (),
    "contact_meas_left": (),
    "foot_ref_right": (4,),
    "foot_ref_left": (4,),
    "foot_target_right": (3,),
    "foot_target_left": (3,),
    "qp_com_err": (),
    "qp_right_err": (),
    "qp_left_err": (),
    "qp_res_com": (),
    "qp_res_right": (),
    "qp_res_left": (),
    "qp_res_upright": (),
    "qp_iter": (),  # ProxSuite's iterations (0 when the Cholesky step was inside the box)
    "qp_box_active": (),  # 1 if the unconstrained step left the box (ProxSuite solved the QP)
    "q_cmd": (34,),
    "anchor_weight_right": (),
    "anchor_right": (4,),
    "anchor_left": (4,),  # odometry anchors (x, y, z, yaw)
    "touchdown": (),  # 0 none, 1 right, 2 left landed this tick
    "waiting": (),  # 1 while a swing foot looks for the ground
    "tp_est": (),  # online T_p estimate (s)
    "adm_rate_right": (6,),
    "adm_rate_left": (6,),
    "adm_clamp_right": (),
    "adm_clamp_left": (),  # FootAdmittance.clamped bit masks
    "mode_code": (),  # index in walking_control.supervisor.MODES
    "sensor_flags": (),  # walking_control.safety.FLAGS mask of the bridged channels
    "qp_status": (),  # 1 if the whole-body QP step was solved, else 0 (command held)
    **{f"time_{b}_us": () for b in BLOCKS},
    "time_step_us": (),
}
#: string signals, stored as codes in the packed buffer
_STR_CODES = {"phase": ("dsp", "ssp"), "stance": ("right", "left")}
#: the packed row: first every vector signal, then every scalar one, each group in
#: ``LOG_KEYS`` order (a tick's vectors are then one ``np.concatenate`` into the row)
VECTOR_KEYS = tuple(k for k, shape in LOG_KEYS.items() if shape)
SCALAR_KEYS = tuple(k for k, shape in LOG_KEYS.items() if not shape)
_LAYOUT = {}
_w = 0
for _k in VECTOR_KEYS + SCALAR_KEYS:
    _shape = LOG_KEYS[_k]
    _size = int(np.prod(_shape)) if _shape else 1
    _LAYOUT[_k] = (_w, _w + _size, _shape)
    _w += _size
#: floats per row, and how many of them are the vector signals'
ROW = _w
VECTOR_SIZE = ROW - len(SCALAR_KEYS)
del _k, _shape, _size, _w


class TickLog:
    """Rows in ``LOG_KEYS`` order (``ROW`` floats each); ``capacity``: rows preallocated
    (the buffer doubles when full)."""

    def __init__(self, capacity: int):
        self._n = 0
        self._alloc(max(16, int(capacity)))

    def _alloc(self, n: int) -> None:
        self._cap = n
        self._buf = np.full((n, ROW), np.nan)

    def __len__(self) -> int:
        return self._n

    def append(self, vectors, scalars) -> None:
        """Store one tick's row: ``vectors``, a sequence of 1-D pieces (arrays or tuples
        of floats) whose concatenation is the ``VECTOR_KEYS`` signals flattened in order
        (``VECTOR_SIZE`` floats), and ``scalars``, the ``SCALAR_KEYS`` values in order."""
        if self._n >= self._cap:
            old = self._buf
            self._alloc(2 * self._cap)
            self._buf[: self._n] = old[: self._n]
        if len(scalars) != len(SCALAR_KEYS):
            raise ValueError(f"a log row has {len(SCALAR_KEYS)} scalar values, got {len(scalars)}")
        row = self._buf[self._n]
        try:
            np.concatenate(vectors, out=row[:VECTOR_SIZE])
        except ValueError as exc:
            row[:] = np.nan
            raise ValueError(f"a log row's vector signals are {VECTOR_SIZE} values ({exc})") from None
        row[VECTOR_SIZE:] = scalars
        self._n += 1

    def as_dict(self) -> dict:
        """Every signal, one row per tick (copies)."""
        buf = self._buf[: self._n]
        out = {}
        for k, (a, b, shape) in _LAYOUT.items():
            col = buf[:, a:b].reshape((self._n,) + shape) if shape else buf[:, a].copy()
            if k in _STR_CODES:
                names = np.array(_STR_CODES[k])
                col = names[col.astype(int)]
            elif k.startswith("contact_"):
                col = col.astype(bool)
            out[k] = col.copy() if shape else col
        return out
