"""Assemble M, C, K, f_ext and contacts from named masses, springs, dampers and contacts.

Used by the TOML element form (:mod:`groanlab.models.toml`). Each mass is one
coordinate measured relative to its frame (``frame_velocity``, constant, default 0);
springs and dampers "to ground" attach a mass to its own frame. A damper between
masses in frames of different velocity adds a constant force; a spring between them
would stretch without bound and is refused.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from groanlab.errors import ParameterError
from groanlab.models.friction import law_spec
from groanlab.models.parts import ContactGeometry, Structure, body_sensors, connect, contact_sensors

_CONTACT_KEYS = {"a", "b", "v_drive", "normal_force", "law"}


def _number(x: Any, values: Mapping[str, float], what: str) -> float:
    if x is None:
        raise ParameterError(f"{what}: missing (a number or a name in [params])")
    if isinstance(x, str):
        try:
            return float(values[x])
        except KeyError:
            raise ParameterError(f"{what}: {x!r} is not a number nor a parameter in [params] "
                                 f"(known: {', '.join(values) or 'none'})") from None
    try:
        return float(x)
    except (TypeError, ValueError):
        raise ParameterError(f"{what}: {x!r} is not a number") from None


def _index(names: list[str], body: Any, what: str) -> int | None:
    if body is None or body == "ground":
        return None
    try:
        return names.index(str(body))
    except ValueError:
        raise ParameterError(f"{what}: unknown mass {body!r} (masses: {', '.join(names)})") \
            from None


def build_elements(doc: Mapping[str, Any], values: Mapping[str, float],
                   friction: str | None) -> tuple[Structure, list[tuple[str, dict]]]:
    """The :class:`Structure` and ``(law, coefficients)`` per contact of an element model.

    Parameters
    ----------
    doc : mapping
        The parsed TOML document (``masses``, ``springs``, ``dampers``, ``forces``,
        ``contacts``).
    values : mapping
        Parameter values that element entries may name.
    friction : str, optional
        Replace every contact's law (its coefficients then default to the law's).
    """
    masses = list(doc.get("masses", []))
    if not masses:
        raise ParameterError("element model needs at least one [[masses]] entry")
    names = [str(m.get("name", f"m{i}")) for i, m in enumerate(masses)]
    n = len(names)
    mass = np.array([_number(m.get("m"), values, f"mass {names[i]!r}: m")
                     for i, m in enumerate(masses)])
    frame = np.array([_number(m.get("frame_velocity", 0.0), values,
                              f"mass {names[i]!r}: frame_velocity") for i, m in enumerate(masses)])
    C, K, f_ext = np.zeros((n, n)), np.zeros((n, n)), np.zeros(n)
    for kind, mat, key in (("springs", K, "k"), ("dampers", C, "c")):
        for e in doc.get(kind, []):
            what = f"{kind[:-1]} {e.get('a')}-{e.get('b', 'ground')}"
            i, j = _index(names, e.get("a"), what), _index(names, e.get("b"), what)
            if i is None:
                raise ParameterError(f"{what}: needs a mass 'a'")
            value = _number(e.get(key), values, f"{what}: {key}")
            if value < 0:
                raise ParameterError(f"{what}: {key} = {value:g} must be >= 0")
            connect(mat, i, j, value)
            dv = frame[i] - (frame[j] if j is not None else frame[i])
            if dv != 0.0 and kind == "springs":
                raise ParameterError(f"{what}: masses in frames of different velocity cannot "
                                     "share a spring (it would stretch without bound)")
            if dv != 0.0:
                f_ext[i] -= value * dv
                f_ext[j] += value * dv
    for e in doc.get("forces", []):
        i = _index(names, e.get("on"), "force")
        if i is None:
            raise ParameterError("force: needs 'on' (a mass)")
        f_ext[i] += _number(e.get("f", 0.0), values, f"force on {names[i]}: f")
    contacts, laws = [], []
    for k, c in enumerate(doc.get("contacts", [])):
        what = f"contact {k}"
        a, b = _index(names, c.get("a"), what), _index(names, c.get("b"), what)
        w, B = np.zeros(n), np.zeros(n)
        drive = _number(c.get("v_drive", 0.0), values, f"{what}: v_drive")
        if a is not None:
            w[a], B[a], drive = 1.0, -1.0, drive + frame[a]
        if b is not None:
            w[b], B[b], drive = w[b] - 1.0, B[b] + 1.0, drive - frame[b]
        normal = _number(c.get("normal_force", 0.0), values, f"{what}: normal_force")
        law = friction or str(c.get("law", "coulomb"))
        spec = law_spec(law)
        given = {key: _number(v, values, f"{what}: {key}") for key, v in c.items()
                 if key not in _CONTACT_KEYS}
        if friction and friction != c.get("law", "coulomb"):
            given = {key: v for key, v in given.items() if key in spec.param_names}
        laws.append((law, {**spec.defaults(), **given}))
        contacts.append(ContactGeometry(w, drive, B, normal))
    if any(mass <= 0):
        bad = names[int(np.argmin(mass))]
        raise ParameterError(f"mass {bad!r}: m = {mass.min():g} must be > 0")
    sensors: dict = {}
    for i, m in enumerate(masses):
        role = m.get("role")
        if role not in (None, "pad", "disc"):
            raise ParameterError(f"mass {names[i]!r}: role must be 'pad' or 'disc', got {role!r}")
        sensors.update(body_sensors(role or names[i], n, i, frame_velocity=frame[i],
                                    roles=role is not None))
    if contacts:
        sensors.update(contact_sensors(contacts[0], n_contacts=len(contacts)))
    structure = Structure(tuple(names), np.diag(mass), C, K, f_ext, tuple(contacts), sensors)
    return structure, laws
