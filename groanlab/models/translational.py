"""Translational presets of the student creep-groan project (Sakdaprayoon, Hsu, Suci; TUM).

The paper gives the parameters of the 1-DOF + 1-DOF model only (m1 = m2 = 5 kg,
k1 = 10000 N/m, k2 = 2000 N/m, c1 = c2 = 1 N s/m, v_belt = 0.001 m/s, F = 10 N) and no
friction coefficients. Values marked *chosen* below are ours: Coulomb mu_s = 0.6,
mu_k = 0.4 (a typical rusty-pad static/kinetic pair; they give stick-slip with every
default here), the other bodies of the wheel models sized like the paper's m1/m2, k1/k2.
x is positive in the direction of travel; the chassis creeps at v_belt over the road.
"""

from __future__ import annotations

import numpy as np

from groanlab.models.parts import (
    ContactGeometry,
    PresetParam,
    Structure,
    body_sensors,
    connect,
    contact_sensors,
    unit_vector,
)

_P = PresetParam
_STUDENT = "Sakdaprayoon, Hsu, Suci (sup. C. Dietz), creep groan student project, TUM"
#: Law coefficient defaults at creep speeds ~1e-3 m/s (chosen; the paper gives none).
_CREEP_LAWS = {
    "stribeck": {"c_mu": 1000.0},
    "tanh-exp": {"mu_k": 0.4, "xi": 2.0 / 3.0, "alpha": 1000.0, "sigma": 1e4},
    "linear": {"mu_s": 0.6, "alpha": 200.0, "v_eps": 1e-5},
}
_CREEP_DRIVE = (_P("v_belt", 0.001, "m/s", "creep speed of the chassis over the road"),
                _P("F", 10.0, "N", "normal (brake) force"))


def _structure(names, M, C, K, contact: ContactGeometry, sensors) -> Structure:
    n = len(names)
    return Structure(tuple(names), M, C, K, np.zeros(n), (contact,),
                     {**sensors, **contact_sensors(contact)})


def minimal_1dof(p) -> Structure:
    """Mass on a belt: ``m x'' + c x' + k x = mu(v_rel) F``, belt at V, ``v_rel = V - x'``.

    The student project's minimal model (eq. 1) in the classic form: the pad/caliper mass
    m on spring k and damper c to the fixed frame, pressed with F on a belt (the disc
    surface) moving at V. Coordinate x (m, fixed frame); ``rel_vel = V - x'`` (belt minus
    pad: positive in steady sliding); friction force +R on the mass.

    Parameters (SI): m = 5 kg, k = 10000 N/m, c = 1 N s/m, F = 10 N, V = 0.001 m/s (all
    chosen: the student values of the caliper in the 1-DOF + 1-DOF model). Channels: pad
    accel/vel/disp, rel_vel, friction_force. Closed form (c = 0, Coulomb): stick 2Δ/V,
    slip (π + 2 atan(V/(ωΔ)))/ω with Δ = (mu_s - mu_k) F / k, ω² = k/m.
    """
    M, C, K = (np.array([[p[s]]]) for s in ("m", "c", "k"))
    contact = ContactGeometry(np.array([-1.0]), p["V"], np.array([1.0]), p["F"])
    return _structure(["x"], M, C, K, contact, body_sensors("pad", 1, 0))


def caliper_disc_2dof(p) -> Structure:
    """Caliper/axle and disc/wheel/tyre coupled by friction (student 1-DOF + 1-DOF, eqs. 4-7).

    ``m1 x1'' + c1 x1' + k1 x1 = -R`` (caliper, wheel carrier and axle on k1, c1 to the
    chassis, which creeps at v_belt; x1 measured relative to the chassis, eq. 4);
    ``m2 x2'' + c2 x2' + k2 x2 = +R`` (brake disc, wheel and tyre on k2, c2 to the road;
    x2 absolute); ``R = mu(v_rel) F`` with ``rel_vel = v_belt + x1' - x2'`` (pad minus
    disc, positive when the chassis drags the caliper over the disc; the paper's eq. 7
    has the opposite sign).

    Parameters (SI, from the paper): m1 = m2 = 5 kg, k1 = 10000 N/m, k2 = 2000 N/m,
    c1 = c2 = 1 N s/m, v_belt = 0.001 m/s, F = 10 N; friction coefficients chosen (module
    docstring). Channels: pad (m1, velocity absolute) and disc (m2) accel/vel/disp,
    rel_vel, friction_force.
    """
    M = np.diag([p["m1"], p["m2"]])
    C = np.diag([p["c1"], p["c2"]])
    K = np.diag([p["k1"], p["k2"]])
    contact = ContactGeometry(np.array([1.0, -1.0]), p["v_belt"], np.array([-1.0, 1.0]), p["F"])
    sensors = {**body_sensors("pad", 2, 0, frame_velocity=p["v_belt"]),
               **body_sensors("disc", 2, 1)}
    return _structure(["x1", "x2"], M, C, K, contact, sensors)


def wheel_2dof(p) -> Structure:
    """Wheel model (student 2-DOF): rim on the tyre, disc and inner wheel on the spokes.

    ``m1 x1'' + c1 x1' + k1 x1 + c2 (x1' - x2') + k2 (x1 - x2) = 0`` (rim, on tyre k1, c1
    to the road); ``m2 x2'' + c2 (x2' - x1') + k2 (x2 - x1) = +R`` (brake disc and inner
    wheel on spokes k2, c2 to the rim); the pad is rigid on the chassis creeping at
    v_belt: ``rel_vel = v_belt - x2'`` (pad minus disc), ``R = mu(v_rel) F``. x1, x2 are
    absolute (road frame).

    Parameters (SI, all chosen: the paper gives no values for this model): m1 = 8 kg
    (rim), k1 = 2000 N/m and c1 = 1 N s/m (tyre, as k2, c2 of the 1+1 model), m2 = 5 kg,
    k2 = 50000 N/m, c2 = 1 N s/m (spokes, stiffer than the tyre), v_belt = 0.001 m/s,
    F = 10 N. Channels: disc accel/vel/disc, rim accel/vel/disp (no role), rel_vel,
    friction_force.
    """
    M = np.diag([p["m1"], p["m2"]])
    C, K = np.zeros((2, 2)), np.zeros((2, 2))
    connect(C, 0, None, p["c1"])
    connect(K, 0, None, p["k1"])
    connect(C, 0, 1, p["c2"])
    connect(K, 0, 1, p["k2"])
    contact = ContactGeometry(np.array([0.0, -1.0]), p["v_belt"], unit_vector(2, 1), p["F"])
    sensors = {**body_sensors("rim", 2, 0, roles=False), **body_sensors("disc", 2, 1)}
    return _structure(["x1", "x2"], M, C, K, contact, sensors)


def caliper_wheel_3dof(p) -> Structure:
    """Caliper on the chassis, disc on the rim/tyre chain (student 1-DOF + 2-DOF).

    ``m1 x1'' + c1 x1' + k1 x1 = -R`` (caliper, wheel carrier, axle on k1, c1 to the
    chassis creeping at v_belt; x1 relative to the chassis);
    ``m2 x2'' + c2 (x2' - x3') + k2 (x2 - x3) = +R`` (brake disc on the rim k2, c2 to the
    tyre); ``m3 x3'' + c2 (x3' - x2') + k2 (x3 - x2) + c3 x3' + k3 x3 = 0`` (tyre on k3,
    c3 to the road); ``rel_vel = v_belt + x1' - x2'`` (pad minus disc), R = mu(v_rel) F.

    Parameters (SI): m1 = 5 kg, k1 = 10000 N/m, c1 = 1 N s/m, v_belt = 0.001 m/s, F = 10 N
    (the 1+1 model's values); chosen: m2 = 5 kg, k2 = 50000 N/m, c2 = 1 N s/m (disc on
    the rim), m3 = 8 kg, k3 = 2000 N/m, c3 = 1 N s/m (tyre). Channels: pad (m1), disc
    (m2) accel/vel/disp, tyre accel/vel/disp (no role), rel_vel, friction_force.
    """
    M = np.diag([p["m1"], p["m2"], p["m3"]])
    C, K = np.zeros((3, 3)), np.zeros((3, 3))
    connect(C, 0, None, p["c1"])
    connect(K, 0, None, p["k1"])
    connect(C, 1, 2, p["c2"])
    connect(K, 1, 2, p["k2"])
    connect(C, 2, None, p["c3"])
    connect(K, 2, None, p["k3"])
    contact = ContactGeometry(np.array([1.0, -1.0, 0.0]), p["v_belt"],
                              np.array([-1.0, 1.0, 0.0]), p["F"])
    sensors = {**body_sensors("pad", 3, 0, frame_velocity=p["v_belt"]),
               **body_sensors("disc", 3, 1), **body_sensors("tyre", 3, 2, roles=False)}
    return _structure(["x1", "x2", "x3"], M, C, K, contact, sensors)


def _masses(*specs: tuple[str, float, str, bool]) -> tuple[PresetParam, ...]:
    units = {"m": ("kg", True), "k": ("N/m", False), "c": ("N s/m", False)}
    out = []
    for name, default, doc, chosen in specs:
        unit, strict = units[name[0]]
        out.append(_P(name, default, unit, doc, strict=strict, chosen=chosen))
    return tuple(out)


PRESET_INFO = {
    "minimal-1dof": dict(
        build=minimal_1dof, run=(10.0, 1000.0),
        params=(_P("m", 5.0, "kg", "pad/caliper mass", strict=True, chosen=True),
                _P("k", 10000.0, "N/m", "support stiffness", chosen=True),
                _P("c", 1.0, "N s/m", "support damping", chosen=True),
                _P("F", 10.0, "N", "normal force", chosen=True),
                _P("V", 0.001, "m/s", "belt (disc surface) speed", chosen=True)),
        operating={"normal_force": "F", "sliding_speed": "V"}),
    "caliper-disc-2dof": dict(
        build=caliper_disc_2dof, run=(40.0, 1000.0),
        params=_masses(("m1", 5.0, "caliper, wheel carrier, axle", False),
                       ("m2", 5.0, "brake disc, wheel, tyre", False),
                       ("k1", 10000.0, "stiffness of system I (to the chassis)", False),
                       ("k2", 2000.0, "stiffness of system II (to the road)", False),
                       ("c1", 1.0, "damping of system I", False),
                       ("c2", 1.0, "damping of system II", False))
        + _CREEP_DRIVE,
        operating={"normal_force": "F", "sliding_speed": "v_belt"}),
    "wheel-2dof": dict(
        build=wheel_2dof, run=(40.0, 1000.0),
        params=_masses(("m1", 8.0, "rim", True), ("m2", 5.0, "brake disc and inner wheel", True),
                       ("k1", 2000.0, "tyre stiffness", True),
                       ("k2", 50000.0, "spoke stiffness", True),
                       ("c1", 1.0, "tyre damping", True), ("c2", 1.0, "spoke damping", True))
        + _CREEP_DRIVE,
        operating={"normal_force": "F", "sliding_speed": "v_belt"}),
    "caliper-wheel-3dof": dict(
        build=caliper_wheel_3dof, run=(40.0, 1000.0),
        params=_masses(("m1", 5.0, "caliper, wheel carrier, axle", False),
                       ("m2", 5.0, "brake disc", True), ("m3", 8.0, "tyre", True),
                       ("k1", 10000.0, "axle stiffness", False),
                       ("k2", 50000.0, "rim stiffness", True),
                       ("k3", 2000.0, "tyre stiffness", True),
                       ("c1", 1.0, "axle damping", False), ("c2", 1.0, "rim damping", True),
                       ("c3", 1.0, "tyre damping", True))
        + _CREEP_DRIVE,
        operating={"normal_force": "F", "sliding_speed": "v_belt"}),
}
for _info in PRESET_INFO.values():
    _info.update(default_law="coulomb", law_defaults=_CREEP_LAWS, source=_STUDENT,
                 chosen_law_values=("mu_s", "mu_k"))
