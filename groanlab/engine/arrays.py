"""A :class:`~groanlab.models.Model` in array form for numba, and its smooth vector field.

``model_arrays(model)`` packs everything the kernels need (mass-normalised matrices, the
contact geometry, law codes and coefficients) into a :class:`ModelArrays` named tuple.
``rhs`` and ``jacobian`` are numba functions of the first-order system ``z = [q, q']``
with every contact sliding (``R = mu(v_rel) N``; switch laws use ``mu_k sign(v)`` or
Stribeck's branch, i.e. the sliding vector field): the dynamics toolbox uses them for
steady states, stability and Lyapunov exponents.
"""

from __future__ import annotations

import weakref
from typing import NamedTuple

import numba
import numpy as np

from groanlab._util import kernel_cache
from groanlab.engine.contacts import contact_mu
from groanlab.errors import ParameterError
from groanlab.models.friction import LAWS, N_COEF, dmu_scalar
from groanlab.models.lumped import Model

kernel_cache.install()  # before the cache=True kernels below


class ModelArrays(NamedTuple):
    """Array form of a model (n coordinates, nc contacts); all float64 but ``law``/``switch``.

    Fields: ``Mi`` (n, n) M^-1; ``MiK``, ``MiC`` (n, n) M^-1 K, M^-1 C; ``a0`` (n)
    M^-1 f_ext; ``MiB`` (n, nc) M^-1 B; ``MiBN`` (n, nc) M^-1 B diag(N) (accelerations
    per unit friction coefficient, the smooth-law path's input matrix); ``W`` (nc, n)
    contact directions; ``vd`` (nc) drive velocities; ``N`` (nc) normal forces; ``law``
    (nc, int64) law codes; ``coef`` (nc, 4) law coefficients; ``mu0`` (nc) static
    coefficients (switch laws, else NaN); ``thr`` (nc) stick thresholds of smooth laws (0
    for switch laws); ``switch`` (nc, int64) 1 where the law uses the switch model.
    """

    Mi: np.ndarray
    MiK: np.ndarray
    MiC: np.ndarray
    a0: np.ndarray
    MiB: np.ndarray
    MiBN: np.ndarray
    W: np.ndarray
    vd: np.ndarray
    N: np.ndarray
    law: np.ndarray
    coef: np.ndarray
    mu0: np.ndarray
    thr: np.ndarray
    switch: np.ndarray


#: Packed arrays per model (models and their arrays are immutable, so packing once is safe).
_PACKED: weakref.WeakKeyDictionary[Model, ModelArrays] = weakref.WeakKeyDictionary()


def model_arrays(model: Model) -> ModelArrays:
    """Pack ``model`` for the kernels (once per model object; the result is cached).

    Models are immutable, so the packed arrays are shared by every run of the model:
    treat them as read-only.

    Raises
    ------
    ParameterError
        If a contact's friction force does not oppose its own sliding
        (``w . M^-1 B >= 0``), which would make sticking ill-posed.
    """
    packed = _PACKED.get(model)
    if packed is None:
        packed = _PACKED[model] = _pack(model)
    return packed


def _pack(model: Model) -> ModelArrays:
    Mi = np.linalg.inv(model.M)
    nc = len(model.contacts)
    n = model.n_dof
    W = np.zeros((nc, n))
    B = np.zeros((n, nc))
    vd, N, mu0, thr = (np.zeros(nc) for _ in range(4))
    law = np.zeros(nc, dtype=np.int64)
    switch = np.zeros(nc, dtype=np.int64)
    coef = np.zeros((nc, N_COEF))
    for j, c in enumerate(model.contacts):
        spec = LAWS[c.law]
        W[j], B[:, j], vd[j], N[j] = c.w, c.B, c.v_drive, c.normal_force
        coef[j] = c.packed_coefficients
        law[j] = spec.code
        switch[j] = spec.kind == "switch"
        mu0[j] = spec.static_coefficient(coef[j])
        thr[j] = spec.stick_threshold(coef[j])
        if spec.kind == "state":
            raise ParameterError(f"model {model.name!r}: state-carrying friction law "
                                 f"{c.law!r} is not supported by the engine yet")
        if float(c.w @ Mi @ c.B) >= 0.0:
            raise ParameterError(f"model {model.name!r} contact {j}: w . M^-1 B must be < 0 "
                                 "(the friction force must oppose the sliding it causes)")
    MiB = Mi @ B
    return ModelArrays(Mi, Mi @ model.K, Mi @ model.C, Mi @ model.f_ext, MiB, MiB * N, W, vd,
                       N, law, coef, mu0, thr, switch)


@numba.njit(cache=True, error_model="numpy")
def rhs(z: np.ndarray, A: ModelArrays, out: np.ndarray) -> None:
    """Sliding vector field ``out = dz/dt`` at ``z = [q, q']`` (every contact sliding).

    Parameters
    ----------
    z : ndarray (2n,)
        State.
    A : ModelArrays
        From :func:`model_arrays`.
    out : ndarray (2n,)
        Written with ``[q', q'']``.
    """
    n = A.MiK.shape[0]
    for i in range(n):
        out[i] = z[n + i]
        acc = A.a0[i]
        for k in range(n):
            acc -= A.MiK[i, k] * z[k] + A.MiC[i, k] * z[n + k]
        out[n + i] = acc
    for j in range(A.W.shape[0]):
        vr = A.vd[j]
        for k in range(n):
            vr += A.W[j, k] * z[n + k]
        force = A.N[j] * contact_mu(A, j, vr)
        for i in range(n):
            out[n + i] += A.MiB[i, j] * force


@numba.njit(cache=True, error_model="numpy")
def jacobian(z: np.ndarray, A: ModelArrays, out: np.ndarray) -> None:
    """Jacobian ``out = d(dz/dt)/dz`` (2n x 2n) of :func:`rhs` at ``z``.

    ``[[0, I], [-M^-1 K, -M^-1 C + sum_j M^-1 B_j N_j mu_j'(v_rel_j) w_j]]``.
    """
    n = A.MiK.shape[0]
    out[:, :] = 0.0
    for i in range(n):
        out[i, n + i] = 1.0
        for k in range(n):
            out[n + i, k] = -A.MiK[i, k]
            out[n + i, n + k] = -A.MiC[i, k]
    for j in range(A.W.shape[0]):
        vr = A.vd[j]
        for k in range(n):
            vr += A.W[j, k] * z[n + k]
        c = A.coef
        slope = A.N[j] * dmu_scalar(A.law[j], c[j, 0], c[j, 1], c[j, 2], c[j, 3], vr)
        for i in range(n):
            for k in range(n):
                out[n + i, n + k] += A.MiB[i, j] * slope * A.W[j, k]
