"""numba compilation of the controller's kernels: compiled, and the same as plain Python."""

import numpy as np

from walking_control.jit import compiled


def _dot(a, b):
    s = 0.0
    for i in range(a.shape[0]):
        s += a[i] * b[i]
    return s


def test_compiled_kernel_is_numba_and_equals_the_python_function():
    import numba

    f = compiled(_dot)
    assert isinstance(f, numba.core.registry.CPUDispatcher)
    a, b = np.arange(5.0), np.linspace(0.0, 1.0, 5)
    assert f(a, b) == _dot(a, b) == 7.5
