"""Role guessing: what a channel means physically, from its name and unit.

Readers call :func:`guess_role` for channels whose role the file does not state; the
roles are :data:`groanlab.recording.ROLES`.
"""

from __future__ import annotations

import re

#: (role, pattern on the lower-cased name): the first match wins.
_ROLE_PATTERNS: tuple[tuple[str, str], ...] = (
    ("stick", r"\bstick(_flag)?\b"),
    ("rel_vel", r"rel(ative)?[ _.-]?vel|v_?rel|slip[ _-]?vel"),
    ("microphone", r"(^|[^a-z])mic(rophone)?([^a-z]|$)|microphone|mikrofon|sound[ _]?press"
                   r"|\bspl\b"),
    ("temperature", r"temp|(^|[^a-z])t_?(disc|disk|rotor|pad|brake|caliper)([^a-z]|$)"),
    ("brake_pressure", r"press|\bp_?brake|\bbar\b"),
    ("wheel_speed", r"wheel.*(speed|vel|rpm)|\bn_?wheel|\brpm\b|omega"),
    ("vehicle_speed", r"vehicle[ _]?(speed|vel)|\bv_?(veh|vehicle|car|fzg)\b|car[ _]?speed"
                      r"|fahrzeug"),
    ("friction_force", r"fric|force|fnorm|torque|\bf_?b\b"),
    ("pad_vel", r"(pad|caliper|calliper).*vel|^v_?pad"),
    ("disc_vel", r"(disc|disk|rotor).*vel|^v_?disc"),
    ("pad_disp", r"(pad|caliper|calliper).*(disp|pos)|^x_?pad"),
    ("disc_disp", r"(disc|disk|rotor).*(disp|pos)|^x_?disc"),
    ("pad_accel", r"(pad|caliper|calliper).*(acc|linear_acceleration)"
                  r"|acc.*(pad|caliper|calliper)|^a_?pad"),
    ("disc_accel", r"(disc|disk|rotor).*(acc|linear_acceleration)|acc.*(disc|disk|rotor)"
                   r"|^a_?disc"),
)


#: Role -> the SI units a channel of that role can have (roles not listed: any unit).
_ROLE_UNITS: dict[str, tuple[str, ...]] = {
    "pad_accel": ("m/s^2",), "disc_accel": ("m/s^2",), "pad_vel": ("m/s",),
    "disc_vel": ("m/s",), "pad_disp": ("m",), "disc_disp": ("m",), "rel_vel": ("m/s", "rad/s"),
    "brake_pressure": ("Pa",), "wheel_speed": ("rad/s", "m/s"), "vehicle_speed": ("m/s",),
    "microphone": ("Pa",), "temperature": ("K",),
}


#: Units of raw sensor output: they fit any role (a calibration makes them SI).
_RAW_UNITS = ("", "V", "mV", "pC", "1")


def guess_role(name: str, unit: str = "") -> str | None:
    """Guess a channel's role from its name (and unit); ``None`` when unsure.

    Parameters
    ----------
    name : str
        Channel name, e.g. ``"Pad accel X"`` or ``"/pad/imu:linear_acceleration.x"``.
    unit : str
        SI unit, used to tell accelerations from velocities when the name is vague.
    """
    low = name.lower()
    if "covariance" in low:
        return None  # e.g. an IMU's angular_velocity_covariance[0] is no disc_vel
    for role, pattern in _ROLE_PATTERNS:
        expected = _ROLE_UNITS.get(role)
        if expected and unit not in (*expected, *_RAW_UNITS):
            continue  # e.g. a pad IMU's angular_velocity (rad/s) is not pad_vel (m/s)
        if re.search(pattern, low):
            return role
    if unit == "m/s^2" and re.search(r"pad|caliper|calliper", low):
        return "pad_accel"
    if unit == "m/s^2" and re.search(r"disc|disk|rotor", low):
        return "disc_accel"
    return None  # e.g. a knuckle accelerometer: name it with --pad or --disc
