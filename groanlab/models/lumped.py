"""A lumped friction-oscillator model as data: ``M q'' + C q' + K q = f_ext + sum_j B_j R_j``.

Contact ``j`` slides at ``v_rel_j = w_j . q' + v_drive_j`` (signed so that steady sliding
is positive) and transmits ``R_j = mu_j(v_rel_j) N_j`` (or, in stick under a switch law,
the constraint force) into the generalised forces along ``B_j``. Drives appear only in
``v_drive``: a degree of freedom attached to a frame moving at constant velocity is
measured relative to that frame (which is inertial), so the model is time-invariant.

Sensors are linear read-outs ``y = q.cq + q'.cv + q''.ca + R.cf + offset`` named like
channels, each with its role (docs/design.md "Data model") and SI unit.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np

from groanlab.errors import ParameterError
from groanlab.models.friction import law_spec
from groanlab.recording import ROLES

#: Operating conditions a model can declare parameters for.
OPERATING_CONDITIONS = ("normal_force", "sliding_speed")


def _frozen(values: Any, shape: tuple[int, ...], what: str) -> np.ndarray:
    arr = np.array(values, dtype=np.float64)
    if arr.shape != shape:
        raise ParameterError(f"{what} must have shape {shape}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ParameterError(f"{what} must be finite")
    arr.flags.writeable = False
    return arr


@dataclass(frozen=True, eq=False)
class Contact:
    """One friction contact.

    Parameters
    ----------
    w : array_like (n,)
        ``v_rel = w . q' + v_drive``.
    v_drive : float
        Sliding velocity contributed by the drives (m/s or rad/s).
    B : array_like (n,)
        Generalised-force direction of the friction force ``R``.
    normal_force : float
        N (newton), >= 0.
    law : str
        Friction law name (:data:`groanlab.models.friction.LAWS`).
    coefficients : mapping
        The law's coefficients (name -> value).
    velocity_unit : str
        Unit of ``v_rel`` (``m/s``, or ``rad/s`` for an angular contact such as Wei's).
    """

    w: np.ndarray
    v_drive: float
    B: np.ndarray
    normal_force: float
    law: str
    coefficients: Mapping[str, float]
    velocity_unit: str = "m/s"

    def checked(self, n: int, where: str) -> Contact:
        """This contact validated for a model with ``n`` degrees of freedom."""
        spec = law_spec(self.law)
        spec.coefficients(self.coefficients, where=where)
        normal = float(self.normal_force)
        if not math.isfinite(normal) or normal < 0:
            raise ParameterError(f"{where}: normal force {normal:g} N must be finite and >= 0")
        drive = float(self.v_drive)
        if not math.isfinite(drive):
            raise ParameterError(f"{where}: v_drive must be finite")
        return Contact(_frozen(self.w, (n,), f"{where}: w"), drive,
                       _frozen(self.B, (n,), f"{where}: B"), normal, self.law,
                       MappingProxyType({k: float(v) for k, v in self.coefficients.items()}),
                       self.velocity_unit)

    @property
    def packed_coefficients(self) -> np.ndarray:
        """The law's coefficient vector in kernel order."""
        return law_spec(self.law).coefficients(self.coefficients)

    @property
    def law_kind(self) -> str:
        """How the law treats stick: ``"switch"``, ``"smooth"`` or ``"state"`` (LawSpec.kind)."""
        return law_spec(self.law).kind

    @property
    def stick_threshold(self) -> float:
        """|v_rel| below which a smooth law counts as stuck (0: switch-model state)."""
        return law_spec(self.law).stick_threshold(self.packed_coefficients)


@dataclass(frozen=True, eq=False)
class Sensor:
    """Linear read-out ``y = q.q + q'.v + q''.a + R.force + offset`` of a model.

    Parameters
    ----------
    role : str or None
        One of :data:`groanlab.recording.ROLES`, or None for an extra channel.
    unit : str
        SI unit of the read-out.
    q, v, a : array_like (n,), optional
        Weights on displacements, velocities, accelerations (default 0).
    force : array_like (n_contacts,), optional
        Weights on the contact forces R (default 0).
    offset : float
        Constant (e.g. a drive velocity in an absolute velocity).
    """

    role: str | None
    unit: str
    q: Any = None
    v: Any = None
    a: Any = None
    force: Any = None
    offset: float = 0.0

    def checked(self, n: int, n_contacts: int, where: str) -> Sensor:
        """This sensor with arrays filled and validated."""
        if self.role is not None and self.role not in ROLES:
            raise ParameterError(f"{where}: unknown role {self.role!r} (roles: {', '.join(ROLES)})")
        def fill(x, size, what):
            return _frozen(np.zeros(size) if x is None else x, (size,), f"{where}: {what}")
        offset = float(self.offset)
        if not math.isfinite(offset):
            raise ParameterError(f"{where}: offset must be finite")
        return Sensor(self.role, self.unit, fill(self.q, n, "q"), fill(self.v, n, "v"),
                      fill(self.a, n, "a"), fill(self.force, n_contacts, "force"), offset)


@dataclass(frozen=True, eq=False)
class Model:
    """A lumped friction-oscillator model (validated on construction).

    Parameters
    ----------
    name : str
        Preset name or the model's own name.
    dof_names : sequence of str
        Names of the generalised coordinates q (unique).
    M, C, K : array_like (n, n)
        Mass/inertia (symmetric positive definite), damping and stiffness matrices (SI).
    f_ext : array_like (n,)
        Constant external generalised forces.
    contacts : sequence of Contact
        Friction contacts.
    sensors : mapping of str to Sensor
        Channel name -> read-out.
    params : mapping
        Parameters (paper symbols, SI) the model was built from.
    operating : mapping
        ``{"normal_force": PARAM, "sliding_speed": PARAM}``: which parameters carry the
        operating conditions.
    friction : str
        Name of the friction law of the contacts.
    rebuild : callable, optional
        ``rebuild(params, friction) -> Model`` used by :meth:`with_params`.
    """

    name: str
    dof_names: tuple[str, ...]
    M: np.ndarray
    C: np.ndarray
    K: np.ndarray
    f_ext: np.ndarray
    contacts: tuple[Contact, ...]
    sensors: Mapping[str, Sensor]
    params: Mapping[str, float] = field(default_factory=dict)
    operating: Mapping[str, str] = field(default_factory=dict)
    friction: str = ""
    rebuild: Callable[[Mapping[str, float], str], Model] | None = field(default=None,
                                                                           repr=False)

    def __post_init__(self) -> None:
        where = f"model {self.name!r}"
        names = tuple(str(d) for d in self.dof_names)
        n = len(names)
        if n == 0 or len(set(names)) != n:
            raise ParameterError(f"{where}: dof_names must be non-empty and unique")
        set_ = lambda k, v: object.__setattr__(self, k, v)  # noqa: E731
        set_("dof_names", names)
        for key in ("M", "C", "K"):
            set_(key, _frozen(getattr(self, key), (n, n), f"{where}: {key}"))
        set_("f_ext", _frozen(self.f_ext, (n,), f"{where}: f_ext"))
        if not np.allclose(self.M, self.M.T, rtol=1e-12, atol=0.0):
            raise ParameterError(f"{where}: mass matrix M must be symmetric")
        try:
            np.linalg.cholesky(self.M)
        except np.linalg.LinAlgError:
            raise ParameterError(f"{where}: mass matrix M must be positive definite "
                                 "(every mass and inertia > 0)") from None
        contacts = tuple(c.checked(n, f"{where} contact {i}")
                         for i, c in enumerate(self.contacts))
        set_("contacts", contacts)
        sensors = {str(k): s.checked(n, len(contacts), f"{where} sensor {k!r}")
                   for k, s in self.sensors.items()}
        set_("sensors", MappingProxyType(sensors))
        set_("params", MappingProxyType({k: float(v) for k, v in self.params.items()}))
        for cond, param in self.operating.items():
            if cond not in OPERATING_CONDITIONS:
                raise ParameterError(f"{where}: unknown operating condition {cond!r} "
                                     f"(known: {', '.join(OPERATING_CONDITIONS)})")
            if param not in self.params:
                raise ParameterError(f"{where}: operating condition {cond} names "
                                     f"parameter {param!r}, which the model does not have")
        set_("operating", MappingProxyType(dict(self.operating)))
        if not self.friction and contacts:
            set_("friction", contacts[0].law)

    @property
    def n_dof(self) -> int:
        """Number of degrees of freedom n (the state has 2n entries: q then q')."""
        return len(self.dof_names)

    def with_params(self, *, friction: str | None = None, **params: float) -> Model:
        """The same model rebuilt with other parameters (and/or another friction law).

        Raises
        ------
        ParameterError
            If a name is unknown, a value is invalid, or the model has no builder.
        """
        if self.rebuild is None:
            if params or friction:
                raise ParameterError(f"model {self.name!r} was not built from parameters; "
                                     "edit its matrices instead")
            return self
        return self.rebuild({**params}, friction or self.friction)

    def conditions(self) -> dict[str, float]:
        """Operating conditions: ``normal_force`` (N) and ``sliding_speed`` (m/s).

        ``sliding_speed`` is the steady sliding speed of the first contact as read by
        the ``rel_vel`` sensor at rest (its offset), so angular contacts report m/s at the
        friction radius.
        """
        if not self.contacts:
            return {}
        rel = next((s for s in self.sensors.values() if s.role == "rel_vel"), None)
        speed = self.contacts[0].v_drive if rel is None else rel.offset
        return {"normal_force": self.contacts[0].normal_force, "sliding_speed": speed}

    def with_conditions(self, *, normal_force: float | None = None,
                        sliding_speed: float | None = None) -> Model:
        """The model rebuilt so that :meth:`conditions` equals the given values.

        Parameters
        ----------
        normal_force : float, optional
            Normal force at the contact (N), e.g. brake pressure x piston area.
        sliding_speed : float, optional
            Steady sliding speed at the contact (m/s), e.g. wheel speed x friction radius.
            The ``sliding_speed`` parameter is scaled in proportion (drives are linear).
        """
        changes: dict[str, Any] = {}  # parameter name -> value (SI)
        now = self.conditions()
        if normal_force is not None:
            changes[self._operating_param("normal_force")] = float(normal_force)
        if sliding_speed is not None:
            param = self._operating_param("sliding_speed")
            if now.get("sliding_speed", 0.0) == 0.0:
                raise ParameterError(f"model {self.name!r}: sliding speed is 0, cannot scale "
                                     f"{param}")
            changes[param] = self.params[param] * float(sliding_speed) / now["sliding_speed"]
        return self.with_params(**changes)

    def _operating_param(self, condition: str) -> str:
        try:
            return self.operating[condition]
        except KeyError:
            raise ParameterError(f"model {self.name!r} declares no parameter for the "
                                 f"operating condition {condition}") from None
