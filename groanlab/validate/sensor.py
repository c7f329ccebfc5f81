"""The sensor view: what accelerometers on the pad and the disc record of a simulation.

A simulated recording carries the model's full state (displacements, velocities,
``rel_vel``, the stick flag ...). A rig records only accelerations at the sensor
locations, with sensor errors. :func:`sensor_view` keeps the simulated absolute
accelerations of the sensor locations (the ``pad_accel`` and ``disc_accel`` roles) and
adds, per channel,

``a_rec(t) = Q(clip(a(t) + offset + drift · (t - t0) + n(t), ±full_scale))``

with ``n`` white Gaussian noise of RMS ``noise_rms`` and ``Q`` rounding to the step
``2 · full_scale / 2**bits`` of a ``bits``-bit converter. Validation runs the model
through this view without errors; with errors it makes rig-like synthetic recordings.
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping

import numpy as np

from groanlab.errors import DataQualityWarning, GroanlabError
from groanlab.recording import Recording, Signal

#: Roles an accelerometer-equipped rig records.
SENSOR_ROLES: tuple[str, ...] = ("pad_accel", "disc_accel")

ErrorValue = float | Mapping[str, float]


def _per_role(value: ErrorValue, role: str, what: str) -> float:
    if isinstance(value, Mapping):
        unknown = set(value) - set(SENSOR_ROLES)
        if unknown:
            raise GroanlabError(f"sensor {what}: unknown role(s) {sorted(unknown)} "
                                f"(sensor roles: {', '.join(SENSOR_ROLES)})")
        value = value.get(role, 0.0)
    value = float(value)
    if not np.isfinite(value):
        raise GroanlabError(f"sensor {what} must be finite, got {value}")
    return value


def sensor_errors(x: np.ndarray, t: np.ndarray, *, noise_rms: float = 0.0,
                  offset: float = 0.0, drift: float = 0.0, bits: int | None = None,
                  full_scale: float | None = None,
                  rng: np.random.Generator | None = None) -> tuple[np.ndarray, int]:
    """Add sensor errors to one channel (formula in the module docstring).

    Parameters
    ----------
    x : ndarray
        True acceleration (m/s²).
    t : ndarray
        Sample times (s); the drift ramp starts at ``t[0]``.
    noise_rms : float
        RMS of white Gaussian noise (m/s²).
    offset : float
        Constant offset (m/s²).
    drift : float
        Linear drift rate (m/s² per s).
    bits : int, optional
        Converter resolution; needs ``full_scale``.
    full_scale : float, optional
        Clipping level (m/s²): values beyond ±full_scale are clipped.
    rng : numpy.random.Generator, optional
        Noise source (needed when ``noise_rms > 0``).

    Returns
    -------
    values : ndarray
        The recorded values (m/s²).
    n_clipped : int
        How many samples were clipped.
    """
    if noise_rms < 0:
        raise GroanlabError(f"sensor noise_rms must be >= 0, got {noise_rms}")
    y = np.asarray(x, dtype=float) + offset + drift * (np.asarray(t) - t[0])
    if noise_rms > 0:
        if rng is None:
            raise GroanlabError("sensor noise needs a random generator")
        y = y + rng.normal(0.0, noise_rms, size=y.size)
    n_clipped = 0
    if full_scale is not None:
        if not full_scale > 0:
            raise GroanlabError(f"sensor full_scale must be > 0, got {full_scale}")
        n_clipped = int(np.count_nonzero(np.abs(y) > full_scale))
        y = np.clip(y, -full_scale, full_scale)
    if bits is not None:
        if full_scale is None:
            raise GroanlabError("sensor bits needs full_scale (the converter's range)")
        if not 1 <= int(bits) <= 32:
            raise GroanlabError(f"sensor bits must be 1..32, got {bits}")
        step = 2.0 * full_scale / 2 ** int(bits)
        y = np.round(y / step) * step
    return y, n_clipped


def sensor_view(sim_rec: Recording, *, noise_rms: ErrorValue = 0.0, offset: ErrorValue = 0.0,
                drift: ErrorValue = 0.0, bits: int | None = None,
                full_scale: float | None = None, seed: int | None = None,
                roles: tuple[str, ...] = SENSOR_ROLES) -> Recording:
    """What the pad and disc accelerometers record of a simulated recording.

    Parameters
    ----------
    sim_rec : Recording
        A simulated recording with role-named channels (``groanlab.simulate``).
    noise_rms, offset, drift : float or mapping role -> float
        Sensor errors (m/s², m/s², m/s² per s), one value for every sensor or one per
        role.
    bits : int, optional
        Converter resolution over ``±full_scale``.
    full_scale : float, optional
        Sensor range (m/s²); larger values are clipped with a
        :class:`~groanlab.errors.DataQualityWarning`.
    seed : int, optional
        Seed of the noise (each sensor draws independent noise).
    roles : tuple of str
        The sensor roles to keep.

    Returns
    -------
    Recording
        Only the sensor channels, with the recording's metadata plus ``sensor`` (the
        errors applied).
    """
    rng = np.random.default_rng(seed)
    signals: list[Signal] = []
    for role in roles:
        sig = sim_rec.by_role(role)
        errors = {"noise_rms": _per_role(noise_rms, role, "noise_rms"),
                  "offset": _per_role(offset, role, "offset"),
                  "drift": _per_role(drift, role, "drift")}
        values, clipped = sensor_errors(sig.values, sig.t, **errors, bits=bits,
                                        full_scale=full_scale, rng=rng)
        if clipped:
            warnings.warn(f"sensor {role}: {clipped} samples clipped at "
                          f"±{full_scale:g} m/s^2", DataQualityWarning, stacklevel=2)
        step = ("sensor view: " + ", ".join(f"{k} {v:g}" for k, v in errors.items())
                + (f", {bits} bits over ±{full_scale:g}" if bits else ""))
        signals.append(sig.derive(values, step, meta={**sig.meta, "role": role}))
    sensor = {"noise_rms": noise_rms, "offset": offset, "drift": drift, "bits": bits,
              "full_scale": full_scale, "seed": seed}
    return Recording(signals, {**sim_rec.meta, "sensor": sensor})
