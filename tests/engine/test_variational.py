"""The switch model's Jacobians and event normals against central differences of the
engine's own vector field and event functions (engine/variational.py)."""

from __future__ import annotations

import numpy as np
import pytest

from groanlab.engine.arrays import model_arrays
from groanlab.engine.contacts import EV_STICK, contact_event, forces, rel_vel, stick_gain
from groanlab.engine.loop import Plane
from groanlab.engine.variational import event_normal, mode_jacobian
from groanlab.models import preset

STEP = 1e-6


def _setup(mode_value: int):
    model = preset("caliper-disc-2dof", friction="stribeck")  # a slope while sliding
    A = model_arrays(model)
    n, nc = A.Mi.shape[0], A.W.shape[0]
    rng = np.random.default_rng(7)
    y = np.concatenate([rng.normal(0, 1e-3, n), rng.normal(0, 1e-2, n)])
    if mode_value == 2:  # on the stick constraint: w . q' = -v_drive (mass-weighted)
        y[n:] -= A.Mi @ A.W[0] * rel_vel(A, y, 0) / (A.W[0] @ A.Mi @ A.W[0])
    mode = np.full(nc, mode_value, dtype=np.int64)
    gain = np.zeros((nc, n))
    stick_gain(A, mode, gain)
    return A, y, mode, gain, n, nc


def _field(A, y, mode, gain, n, nc):
    acc, R = np.empty(n), np.empty(nc)
    forces(A, y, mode, acc, R, gain)
    return np.concatenate([y[n:], acc])


def _central(fn, y):
    scale = np.maximum(np.abs(y), 1e-3 * np.max(np.abs(y)))
    columns = []
    for i in range(y.size):
        dy = np.zeros(y.size)
        dy[i] = STEP * scale[i]
        columns.append((np.asarray(fn(y + dy)) - np.asarray(fn(y - dy))) / (2 * dy[i]))
    return np.column_stack(columns)


@pytest.mark.parametrize("mode_value", [1, -1, 2])
def test_mode_jacobian_is_the_derivative_of_the_engine_field(mode_value):
    A, y, mode, gain, n, nc = _setup(mode_value)
    if mode_value != 2:  # slide in the mode's direction
        y[n:] += A.Mi @ A.W[0] * (mode_value * 0.05 - rel_vel(A, y, 0)) / (
            A.W[0] @ A.Mi @ A.W[0])
    J, Jl = np.empty((2 * n, 2 * n)), np.empty((n, 2 * n))
    trace = mode_jacobian(A, y, mode, gain, Jl, J)
    expected = _central(lambda z: _field(A, z, mode, gain, n, nc), y)
    np.testing.assert_allclose(J, expected, rtol=1e-5, atol=1e-6 * np.abs(expected).max())
    assert trace == pytest.approx(np.trace(expected), rel=1e-6)
    if mode_value == 2:  # stuck: the constraint's velocity is a conserved linear form
        np.testing.assert_allclose(np.concatenate([np.zeros(n), A.W[0]]) @ J, 0.0,
                                   atol=1e-9 * np.abs(J).max())


def test_stick_event_normal_is_the_gradient_of_the_engine_event_function():
    A, y, mode, gain, n, nc = _setup(2)
    plane = Plane(np.zeros(2 * n), 0.0, 0)
    acc, R = np.empty(n), np.empty(nc)
    normal, Jl = np.empty(2 * n), np.empty((n, 2 * n))
    event_normal(A, y, 0, mode, gain, Jl, normal)
    expected = _central(lambda z: [contact_event(A, 0, EV_STICK, z, mode, plane, acc, R,
                                                 gain)], y)[0]
    np.testing.assert_allclose(normal, expected, rtol=1e-5,
                               atol=1e-6 * np.abs(expected).max())
