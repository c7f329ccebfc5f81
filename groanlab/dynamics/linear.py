"""Linearised friction oscillators as matrices: steady sliding, the stuck system, modes.

A model ``M q'' + C q' + K q = f_ext + sum_j B_j R_j`` with ``R_j = mu_j(v_rel_j) N_j`` and
``v_rel_j = w_j . q' + v_drive_j`` slides steadily at ``q' = 0``, ``v_rel_j = v_drive_j``,
with ``K q0 = f_ext + sum_j B_j mu_j(v_drive_j) N_j``. Around it, with the friction slope
``rho_j = dmu_j/dv_rel`` at ``v_drive_j``, the friction adds a damping-like term:

    M eta'' + C* eta' + K eta = 0,   C* = C - sum_j N_j rho_j B_j w_j^T,

and the state matrix of ``z = (eta, eta')`` is ``A = [[0, I], [-M^-1 K, -M^-1 C*]]``.

Stuck, every contact obeys ``w_j . q' = -v_drive_j`` and its friction force is a
constraint force along ``B_j``. With ``P`` a basis of the velocities allowed by the
constraints (``W P = 0``) and ``L`` a basis orthogonal to all ``B_j`` (``B L = 0``), the
stuck dynamics is ``(L^T M P) xi'' + (L^T C P) xi' + (L^T K P) xi = 0``: one degree of
freedom fewer per contact.

All functions accept stacks of matrices (leading batch axes) so that stability maps
over a parameter grid are single numpy calls.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg

from groanlab.errors import ParameterError

#: Relative residual above which ``K q0 = f`` has no solution (singular K, f off its range).
STEADY_STATE_RESIDUAL = 1e-8


def steady_state(K: np.ndarray, load: np.ndarray) -> np.ndarray:
    """Static deflection ``q0`` with ``K q0 = load`` (minimum-norm if K is singular).

    Parameters
    ----------
    K : array (n, n)
        Stiffness matrix (N/m or N m/rad).
    load : array (n,)
        ``f_ext + sum_j B_j mu_j(v_drive_j) N_j`` (N or N m).

    Returns
    -------
    array (n,)
        Displacements (m or rad). A rigid-body mode (null space of K) is left at zero.

    Raises
    ------
    ParameterError
        The load has a component along a rigid-body mode: the model accelerates without
        bound and has no steady sliding state.
    """
    K = np.asarray(K, dtype=float)
    load = np.asarray(load, dtype=float)
    q0, *_ = np.linalg.lstsq(K, load, rcond=1e-12)
    residual = np.linalg.norm(K @ q0 - load)
    if residual > STEADY_STATE_RESIDUAL * max(float(np.linalg.norm(load)), 1e-300):
        raise ParameterError(
            "no steady sliding state: the static load pushes a rigid-body mode of K "
            f"(residual {residual:.3g} of {np.linalg.norm(load):.3g})")
    return q0


def effective_damping(C: np.ndarray, W: np.ndarray, B: np.ndarray, normal_force: np.ndarray,
                      slope: np.ndarray) -> np.ndarray:
    """``C* = C - sum_j N_j rho_j B_j w_j^T``, batched.

    Parameters
    ----------
    C : array (..., n, n)
        Viscous damping (N s/m).
    W, B : arrays (..., c, n)
        Contact velocity directions ``w_j`` and force directions ``B_j`` (rows).
    normal_force : array (..., c)
        ``N_j`` (N).
    slope : array (..., c)
        Friction slopes ``rho_j = dmu_j/dv_rel`` at steady sliding (s/m).
    """
    gain = np.asarray(normal_force, float) * np.asarray(slope, float)
    friction = np.einsum("...j,...jn,...jm->...nm", gain, np.asarray(B, float),
                         np.asarray(W, float))
    return np.asarray(C, dtype=float) - friction


def state_matrix(M: np.ndarray, C: np.ndarray, K: np.ndarray) -> np.ndarray:
    """``[[0, I], [-M^-1 K, -M^-1 C]]`` for stacks of ``M, C, K`` (n x n) -> (2n x 2n)."""
    M, C, K = (np.asarray(x, dtype=float) for x in (M, C, K))
    batch = np.broadcast_shapes(M.shape[:-2], C.shape[:-2], K.shape[:-2])
    n = M.shape[-1]
    try:
        MinvK = np.linalg.solve(np.broadcast_to(M, (*batch, n, n)),
                                np.broadcast_to(K, (*batch, n, n)))
        MinvC = np.linalg.solve(np.broadcast_to(M, (*batch, n, n)),
                                np.broadcast_to(C, (*batch, n, n)))
    except np.linalg.LinAlgError:
        raise ParameterError("the mass matrix M is singular") from None
    A = np.zeros((*batch, 2 * n, 2 * n))
    A[..., :n, n:] = np.eye(n)
    A[..., n:, :n] = -MinvK
    A[..., n:, n:] = -MinvC
    return A


def sliding_matrix(M, C, K, W, B, normal_force, slope) -> np.ndarray:
    """State matrix of the system linearised about steady sliding, batched (1/s)."""
    return state_matrix(M, effective_damping(C, W, B, normal_force, slope), K)


def stuck_projection(W: np.ndarray, B: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Bases ``P`` (W P = 0) and ``L`` (B L = 0), each n x (n - c), of one stuck model."""
    W = np.atleast_2d(np.asarray(W, dtype=float))
    B = np.atleast_2d(np.asarray(B, dtype=float))
    P = scipy.linalg.null_space(W)
    L = scipy.linalg.null_space(B)
    if P.shape[1] != L.shape[1]:
        raise ParameterError(
            f"stuck system: contact directions w have rank {W.shape[1] - P.shape[1]} but "
            f"force directions B rank {B.shape[1] - L.shape[1]}: the constraints are "
            "degenerate")
    return P, L


def stuck_matrices(M, C, K, W, B) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Reduced ``(L^T M P, L^T C P, L^T K P)`` of the system with every contact stuck."""
    P, L = stuck_projection(W, B)
    reduced = tuple(L.T @ np.asarray(X, dtype=float) @ P for X in (M, C, K))
    if reduced[0].size and abs(np.linalg.det(reduced[0])) <= 1e-14 * np.linalg.norm(M) ** len(P.T):
        raise ParameterError("stuck system: the constrained mass matrix is singular")
    return reduced


def modes(eigenvalues: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Damped natural frequencies and damping ratios of eigenvalues, one per mode.

    Complex-conjugate pairs count once (the member with ``Im > 0``); real eigenvalues
    are modes of frequency 0.

    Parameters
    ----------
    eigenvalues : array (m,) complex
        Eigenvalues of a state matrix (1/s).

    Returns
    -------
    eigenvalues : array complex
        The representative eigenvalue of each mode, sorted by frequency then decay.
    frequency_hz : array
        ``|Im lambda| / (2 pi)`` (Hz).
    damping_ratio : array
        ``-Re lambda / |lambda|`` (1; negative for growing modes; NaN for lambda = 0).
    """
    lam = np.asarray(eigenvalues, dtype=complex)
    scale = max(np.max(np.abs(lam), initial=0.0), 1e-300)
    keep = lam.imag >= -1e-12 * scale
    lam = lam[keep]
    lam = np.where(np.abs(lam.imag) <= 1e-12 * scale, lam.real + 0j, lam)
    order = np.lexsort((lam.real, np.abs(lam.imag)))
    lam = lam[order]
    magnitude = np.abs(lam)
    with np.errstate(invalid="ignore", divide="ignore"):
        zeta = np.where(magnitude > 0, -lam.real / np.where(magnitude > 0, magnitude, 1), np.nan)
    return lam, np.abs(lam.imag) / (2 * np.pi), zeta
