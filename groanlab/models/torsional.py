"""Torsional presets: Seemann-Hetzler's 2-DOF pad/disc-tyre oscillator and Wei's 4-DOF model.

Both expose ``pad_accel``/``disc_accel`` (and velocities, displacements) as tangential
quantities at the friction radius in m/s^2 (comparable with accelerometers) beside the
angular channels ``*_ang_accel`` (rad/s^2); ``rel_vel`` is the sliding velocity at the
friction radius in m/s.
"""

from __future__ import annotations

import numpy as np

from groanlab.models.lumped import Sensor
from groanlab.models.parts import (
    ContactGeometry,
    PresetParam,
    Structure,
    body_sensors,
    connect,
    contact_sensors,
)

_P = PresetParam


def seemann_hetzler_2dof(p) -> Structure:
    """Two pads on a disc tied to the tyre tread (Seemann & Hetzler, 2-DOF friction oscillator).

    Per pad ``m x'' + d2 x' + c2 x = R``; disc and rim ``J α'' + d1 α' + c1 α = -2 b R``;
    ``R = mu(v_rel) N``, ``v_rel = b (α' + ψ') - x'`` (disc contact point minus pad:
    positive in steady sliding), ``ψ' = v_car / r`` (tread, eq. 1). Coordinates: x, both
    pads (m) relative to the car, which moves at constant v_car (an inertial frame); α
    (rad), the disc angle relative to the tread, which turns at constant ψ'. Linearised
    about steady sliding this gives the characteristic polynomial of eq. 13 term by term
    (ω1² = c1/J, 2 D1 ω1 = d1/J, ω2² = c2/m, 2 D2 ω2 = d2/m, ρ = dmu/dv_rel).
    Friction: Coulomb or Stribeck (eq. 9) with structure switching (eqs. 7-8).

    Parameters (SI): from the paper d1 = 50 N m s/rad, b = 0.15 m; chosen: m = 0.5 kg
    (pad and reduced caliper mass per pad), c2 = 1e6 N/m, d2 = 20 N s/m (pad mode near
    225 Hz, 1.4 % damping), J = 1.2 kg m² (disc, rim, wheel), c1 = 3e4 N m/rad (tyre
    torsion, ~25 Hz), r = 0.3 m (rolling radius), v_car = 0.1 m/s (the paper's lower
    speed, Fig. 4), N = 3000 N per pad; mu_s = 0.6, mu_k = 0.4 (Coulomb), Stribeck
    mu_H = 0.6, mu_G = 0.4, c_mu = 20 s/m. Channels: pad accel/vel/disp (x), disc
    tangential accel/vel/disp (b α), disc_ang_* (α), rel_vel, friction_force (per pad).
    """
    M = np.diag([p["m"], p["J"]])
    C = np.diag([p["d2"], p["d1"]])
    K = np.diag([p["c2"], p["c1"]])
    b, psi_dot = p["b"], p["v_car"] / p["r"]
    contact = ContactGeometry(np.array([-1.0, b]), b * psi_dot, np.array([1.0, -2.0 * b]),
                              p["N"])
    sensors = {**body_sensors("pad", 2, 0),
               **body_sensors("disc", 2, 1, scale=b, frame_velocity=b * psi_dot),
               **body_sensors("disc_ang", 2, 1, frame_velocity=psi_dot, roles=False, unit="rad"),
               **contact_sensors(contact)}
    return Structure(("x", "alpha"), M, C, K, np.zeros(2), (contact,), sensors)


def wei_4dof(p) -> Structure:
    """Driveline and brake torsional model under pure braking (Wei et al. 2015, eqs. 3-8).

    ``J1 θ1'' + d1 θ1' + c1 (θ1' - θ2') + k1 (θ1 - θ2) = 0`` (final drive, half axle);
    ``J2 θ2'' + c1 (θ2' - θ1') + c2 (θ2' - θ3') + k1 (θ2 - θ1) + k2 (θ2 - θ3) = T_r`` (rotor,
    hub, rim); ``J3 θ3'' + c2 (θ3' - θ2') + k2 (θ3 - θ2) = T_t`` (tyre and vehicle);
    ``J4 θ4'' + c3 θ4' + k3 θ4 = T_b`` (brake: caliper, knuckle, suspension), with
    ``T_b = -T_r = T_t = F_N mu(δ0') r_b`` (eqs. 7-8) and ``δ0' = ω + θ2' - θ4'``,
    ``ω = V / R`` (eqs. 5-6): θ1..θ3 are measured in the frame turning at ω, θ4 absolute.
    mu is Wei's eq. 4 in rad/s (``tanh-exp``). The driveline has no stiffness to ground,
    so one eigenvalue is exactly 0. ``rel_vel = r_b δ0'`` (m/s); ``rel_ang_vel = δ0'``.

    Parameters (SI, Table 1): J1 = 0.0018, J2 = 0.1094, J3 = 6.25, J4 = 0.0625 kg m²;
    k1 = 5.31e4, k2 = 1.41e6, k3 = 2e5 N m/rad; c1 = 1, c2 = 3, c3 = 20, d1 = 30
    N m s/rad; F_N = 1000 N (bifurcation parameter, 300-2000 N in the paper); R = 0.35 m;
    r_b = 0.13 m; V = 0.05 m/s; friction mu_s = 0.6, mu_k = 0.65 mu_s = 0.39, xi = 0.65,
    alpha = 2 s/rad, sigma = 50 s/rad. Channels: pad (J4) and disc (J2) tangential
    accel/vel/disp at r_b and angular ``*_ang_*``, rel_vel, rel_ang_vel, friction_force
    (F_N mu, N), friction_torque (N m).
    """
    M = np.diag([p["J1"], p["J2"], p["J3"], p["J4"]])
    C, K = np.zeros((4, 4)), np.zeros((4, 4))
    connect(C, 0, None, p["d1"])
    connect(C, 0, 1, p["c1"])
    connect(K, 0, 1, p["k1"])
    connect(C, 1, 2, p["c2"])
    connect(K, 1, 2, p["k2"])
    connect(C, 3, None, p["c3"])
    connect(K, 3, None, p["k3"])
    r_b, omega = p["r_b"], p["V"] / p["R"]
    contact = ContactGeometry(np.array([0.0, 1.0, 0.0, -1.0]), omega,
                              np.array([0.0, -r_b, r_b, r_b]), p["F_N"], velocity_unit="rad/s")
    sensors = {**body_sensors("pad", 4, 3, scale=r_b),
               **body_sensors("disc", 4, 1, scale=r_b, frame_velocity=r_b * omega),
               **body_sensors("pad_ang", 4, 3, roles=False, unit="rad"),
               **body_sensors("disc_ang", 4, 1, frame_velocity=omega, roles=False, unit="rad"),
               **contact_sensors(contact, scale=r_b, torque_arm=r_b),
               "rel_ang_vel": Sensor(None, "rad/s", v=contact.w, offset=omega)}
    return Structure(("theta1", "theta2", "theta3", "theta4"), M, C, K, np.zeros(4),
                     (contact,), sensors)


def _inertias(*names_defaults: tuple[str, float, str]) -> tuple[PresetParam, ...]:
    return tuple(_P(n, d, "kg m^2", doc, strict=True) for n, d, doc in names_defaults)


def _torsion(kind: str, *names_defaults: tuple[str, float, str]) -> tuple[PresetParam, ...]:
    unit = {"k": "N m/rad", "c": "N m s/rad"}[kind]
    return tuple(_P(n, d, unit, doc) for n, d, doc in names_defaults)


PRESET_INFO = {
    "seemann-hetzler-2dof": dict(
        build=seemann_hetzler_2dof, run=(1.0, 20000.0),
        params=(_P("m", 0.5, "kg", "pad + reduced caliper mass, per pad", strict=True,
                   chosen=True),
                _P("c2", 1e6, "N/m", "pad support stiffness", chosen=True),
                _P("d2", 20.0, "N s/m", "pad support damping", chosen=True),
                _P("J", 1.2, "kg m^2", "disc and rim inertia", strict=True, chosen=True),
                _P("c1", 3e4, "N m/rad", "tyre torsional stiffness", chosen=True),
                _P("d1", 50.0, "N m s/rad", "tyre torsional damping (paper: ~50)"),
                _P("b", 0.15, "m", "friction radius (paper: ~0.15)", strict=True),
                _P("r", 0.3, "m", "rolling radius", strict=True, chosen=True),
                _P("v_car", 0.1, "m/s", "car speed", minimum=-np.inf, chosen=True),
                _P("N", 3000.0, "N", "normal force per pad", chosen=True)),
        default_law="coulomb",
        law_defaults={"stribeck": {"c_mu": 20.0},
                      "tanh-exp": {"mu_k": 0.4, "xi": 2.0 / 3.0, "alpha": 20.0, "sigma": 1e3},
                      "linear": {"mu_s": 0.6, "alpha": 4.0, "v_eps": 1e-3}},
        chosen_law_values=("mu_s", "mu_k"),
        operating={"normal_force": "N", "sliding_speed": "v_car"},
        source="W. Seemann, H. Hetzler, Vehicle brake vibrations at very low driving "
               "velocities (Univ. Karlsruhe)"),
    "wei-4dof": dict(
        build=wei_4dof, run=(0.5, 20000.0),
        params=_inertias(("J1", 0.0018, "final drive and half axle"),
                         ("J2", 0.1094, "brake rotor, hubs, rims"),
                         ("J3", 6.25, "tyre and vehicle mass"),
                         ("J4", 0.0625, "brake: caliper, knuckle, suspension"))
        + _torsion("k", ("k1", 5.31e4, "half axle"), ("k2", 1.41e6, "tyre"),
                   ("k3", 2e5, "brake"))
        + _torsion("c", ("c1", 1.0, "half axle"), ("c2", 3.0, "tyre"), ("c3", 20.0, "brake"),
                   ("d1", 30.0, "final drive and differential"))
        + (_P("F_N", 1000.0, "N", "brake (normal) force, the bifurcation parameter"),
           _P("R", 0.35, "m", "wheel rolling radius", strict=True),
           _P("r_b", 0.13, "m", "mean friction radius", strict=True),
           _P("V", 0.05, "m/s", "vehicle speed", minimum=-np.inf)),
        default_law="tanh-exp",
        law_defaults={"tanh-exp": {"mu_k": 0.39, "xi": 0.65, "alpha": 2.0, "sigma": 50.0},
                      "coulomb": {"mu_s": 0.6, "mu_k": 0.39},
                      "stribeck": {"mu_H": 0.6, "mu_G": 0.39, "c_mu": 2.0},
                      "linear": {"mu_s": 0.6, "alpha": 1.0, "v_eps": 0.02}},
        operating={"normal_force": "F_N", "sliding_speed": "V"},
        source="D. Wei et al., Effects of brake pressures on stick-slip bifurcation and "
               "chaos of the vehicle brake system, JVE 17 (2015), paper 1710"),
}
