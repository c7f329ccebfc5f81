"""Stack work arrays of the kernel (groanlab.engine.stack) and the model-size guard."""

import numba
import numpy as np
import pytest

from groanlab.engine.kernel import sizes_of
from groanlab.engine.stack import MAX_ELEMENTS, stack_array
from groanlab.errors import ParameterError


@numba.njit(_nrt=False)
def _fill(shape, x):
    a = stack_array(shape, 4, np.float64)
    before = 0.0
    for i in range(a.shape[0]):
        for j in range(a.shape[1]):
            before += abs(a[i, j])
            a[i, j] = x[j] * (i + 1)
    total = 0.0
    for i in range(a.shape[0]):
        for j in range(a.shape[1]):
            total += a[i, j]
    flags = stack_array(1, shape, np.bool_)[0]
    return a.shape[0], a.shape[1], before, total, flags.size, flags.sum()


def test_stack_array_has_the_tuple_length_and_literal_shape_and_starts_zeroed():
    rows, cols, before, total, nflags, set_flags = _fill((0, 0, 0), np.arange(4.0))
    assert (rows, cols, nflags) == (3, 4, 3)
    assert before == 0.0 and set_flags == 0
    assert total == pytest.approx(6.0 * (1 + 2 + 3))


def test_stack_array_takes_run_time_sizes_zeroed_and_distinct():
    @numba.njit(_nrt=False)
    def runtime_size(k, x):
        a = stack_array(k, 2, np.float64)
        b = stack_array(1, k, np.int64)[0]
        before = 0.0
        for i in range(k):
            before += abs(a[i, 0]) + abs(a[i, 1]) + abs(b[i])
            a[i, 0], a[i, 1], b[i] = x, 2.0 * x, i
        total = 0.0
        for i in range(k):
            total += a[i, 0] + a[i, 1] + b[i]
        empty = stack_array(0, k, np.float64)
        return a.shape[0], a.shape[1], b.size, before, total, empty.shape[0]

    assert runtime_size(5, 1.5) == (5, 2, 5, 0.0, 5 * 4.5 + 10, 0)
    assert runtime_size(1, 1.0) == (1, 2, 1, 0.0, 3.0, 0)


def test_stack_array_refuses_sizes_that_are_neither_constants_nor_integers():
    @numba.njit(_nrt=False)
    def float_size(k):
        return stack_array(k, 2, np.float64).shape[0]

    with pytest.raises(numba.core.errors.TypingError):
        float_size(3.0)


def test_too_large_a_model_is_refused_by_name_before_compiling():
    n = int(np.sqrt(MAX_ELEMENTS)) + 1
    with pytest.raises(ParameterError, match="degrees of freedom"):
        sizes_of(2 * n, 1)
    assert sizes_of(8, 1) == (8, 4, 1)
    assert sizes_of(8, 1, specialised=True) == ((0,) * 8, (0,) * 4, (0,))

