"""Building blocks shared by the preset builders and the TOML loader.

:class:`Structure` is what a builder returns (everything of a :class:`Model` except the
friction law); :func:`connect` adds a spring or damper between two coordinates (or one
coordinate and its frame) to a matrix.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from groanlab.models.lumped import Sensor


@dataclass(frozen=True)
class PresetParam:
    """A structural preset parameter: name, default, SI unit, bound and meaning.

    ``chosen`` marks a default the source paper does not give (chosen here).
    """

    name: str
    default: float
    unit: str
    doc: str
    minimum: float = 0.0
    strict: bool = False
    chosen: bool = False


@dataclass(frozen=True)
class ContactGeometry:
    """Where a contact sits: ``v_rel = w.q' + v_drive``; force ``R`` along ``B``."""

    w: np.ndarray
    v_drive: float
    B: np.ndarray
    normal_force: float
    velocity_unit: str = "m/s"


@dataclass(frozen=True)
class Structure:
    """A model without its friction law (what preset builders return)."""

    dof_names: tuple[str, ...]
    M: np.ndarray
    C: np.ndarray
    K: np.ndarray
    f_ext: np.ndarray
    contacts: tuple[ContactGeometry, ...]
    sensors: Mapping[str, Sensor]


def connect(mat: np.ndarray, i: int, j: int | None, value: float) -> None:
    """Add an element of ``value`` between coordinates ``i`` and ``j`` (None: the frame)."""
    mat[i, i] += value
    if j is not None:
        mat[j, j] += value
        mat[i, j] -= value
        mat[j, i] -= value


def unit_vector(n: int, i: int, scale: float = 1.0) -> np.ndarray:
    """``scale`` times the i-th unit vector of length n."""
    e = np.zeros(n)
    e[i] = scale
    return e


def body_sensors(prefix: str, n: int, i: int, *, scale: float = 1.0, frame_velocity: float = 0.0,
                 roles: bool = True, unit: str = "m") -> dict[str, Sensor]:
    """``<prefix>_accel``, ``_vel`` (absolute: adds the frame velocity) and ``_disp``.

    Parameters
    ----------
    prefix : str
        ``pad``/``disc`` (channels get the roles ``pad_accel`` ...) or another body name.
    n, i : int
        Number of coordinates and the coordinate read.
    scale : float
        Factor from the coordinate to the channel (e.g. the friction radius r_b for a
        tangential acceleration r_b theta'').
    frame_velocity : float
        Velocity of the coordinate's frame, added to the velocity channel.
    roles : bool
        Give the channels the roles ``<prefix>_accel`` ... (else no role).
    unit : str
        Unit of the displacement channel (``m`` or ``rad``).
    """
    per_s = {"m": ("m/s", "m/s^2"), "rad": ("rad/s", "rad/s^2")}[unit]
    e = unit_vector(n, i, scale)
    role = (lambda kind: f"{prefix}_{kind}") if roles else (lambda kind: None)
    return {
        f"{prefix}_accel": Sensor(role("accel"), per_s[1], a=e),
        f"{prefix}_vel": Sensor(role("vel"), per_s[0], v=e, offset=frame_velocity),
        f"{prefix}_disp": Sensor(role("disp"), unit, q=e),
    }


def contact_sensors(geometry: ContactGeometry, *, scale: float = 1.0, n_contacts: int = 1,
                    torque_arm: float | None = None) -> dict[str, Sensor]:
    """``rel_vel`` (times ``scale``, in m/s) and ``friction_force`` (N) of contact 0.

    ``torque_arm`` adds ``friction_torque`` = arm x R (N m) for torsional presets.
    """
    first = np.zeros(n_contacts)
    first[0] = 1.0
    out = {
        "rel_vel": Sensor("rel_vel", "m/s", v=geometry.w * scale,
                          offset=geometry.v_drive * scale),
        "friction_force": Sensor("friction_force", "N", force=first),
    }
    if torque_arm is not None:
        out["friction_torque"] = Sensor(None, "N m", force=first * torque_arm)
    return out
