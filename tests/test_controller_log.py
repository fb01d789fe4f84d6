"""The controller's packed log (``walking_control.controller_log``): every signal comes
back under its name and shape, whatever the packing order; malformed rows are refused."""

import numpy as np
import pytest

from walking_control.controller_log import LOG_KEYS, ROW, SCALAR_KEYS, VECTOR_KEYS, TickLog


def _tick_values(k: int) -> dict:
    """Distinct values for every signal at tick k (the string and bool signals as codes)."""
    out = {}
    for i, (name, shape) in enumerate(LOG_KEYS.items()):
        size = int(np.prod(shape)) if shape else 1
        vals = 1000.0 * k + 10.0 * i + np.arange(size) / 8.0
        if name in ("phase", "stance") or name.startswith("contact_"):
            vals = np.array([float((k + i) % 2)])
        out[name] = vals.reshape(shape) if shape else float(vals[0])
    return out


def _append(log: TickLog, vals: dict) -> None:
    # the vector signals as uneven pieces (a split signal, tuples and 2-D arrays raveled)
    flat = np.concatenate([np.ravel(vals[k]) for k in VECTOR_KEYS])
    pieces = (flat[:3], tuple(flat[3:4].tolist()), flat[4:50], flat[50:])
    log.append(pieces, tuple(vals[k] for k in SCALAR_KEYS))


def test_every_signal_comes_back_by_name_across_a_buffer_growth():
    log = TickLog(16)
    ticks = [_tick_values(k) for k in range(40)]  # past the first capacity: the buffer doubles
    for v in ticks:
        _append(log, v)
    assert len(log) == 40
    got = log.as_dict()
    assert set(got) == set(LOG_KEYS)
    for name, shape in LOG_KEYS.items():
        want = np.array([v[name] for v in ticks])
        if name in ("phase", "stance"):
            codes = {"phase": ("dsp", "ssp"), "stance": ("right", "left")}[name]
            want = np.array(codes)[want.astype(int)]
            assert np.array_equal(got[name], want), name
        elif name.startswith("contact_"):
            assert got[name].dtype == bool and np.array_equal(got[name], want.astype(bool)), name
        else:
            assert got[name].shape == (40, *shape), name
            assert np.array_equal(got[name], want), name


def test_the_layout_covers_the_row_once():
    sizes = [int(np.prod(s)) if s else 1 for s in LOG_KEYS.values()]
    assert ROW == sum(sizes)
    assert set(VECTOR_KEYS) | set(SCALAR_KEYS) == set(LOG_KEYS)
    assert not set(VECTOR_KEYS) & set(SCALAR_KEYS)


def test_malformed_rows_are_refused_and_not_counted():
    log = TickLog(16)
    v = _tick_values(0)
    flat = np.concatenate([np.ravel(v[k]) for k in VECTOR_KEYS])
    scalars = tuple(v[k] for k in SCALAR_KEYS)
    with pytest.raises(ValueError, match="vector signals"):
        log.append((flat[:-1],), scalars)
    with pytest.raises(ValueError, match="scalar values"):
        log.append((flat,), scalars[:-1])
    assert len(log) == 0
    log.append((flat,), scalars)
    assert len(log) == 1
