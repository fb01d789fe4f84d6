"""numba compilation of the controller's kernels (numba is a declared dependency).

``compiled(fn)`` is ``numba.njit(cache=True)(fn)`` — compiled at its first call and
cached next to the module — or ``fn`` itself, plain Python with the same results, if
numba cannot be imported.
"""

from __future__ import annotations

__all__ = ["compiled"]

try:
    import numba as _numba
except Exception:  # pragma: no cover - numba is a declared dependency
    _numba = None  # type: ignore[assignment]  # numba absent: compiled() returns the function


def compiled(fn):
    """``fn`` compiled by numba (nopython, cached), or ``fn`` without numba."""
    return fn if _numba is None else _numba.njit(cache=True)(fn)
