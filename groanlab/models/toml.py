"""Models as TOML files: ``load_model(path)`` and ``save_model(model, path)``.

Two forms are read.

*Element form* (what users write): masses, springs, dampers, forces and contacts
between named bodies; values are numbers or names of entries in ``[params]`` (so
``model.with_params(k1=...)`` works)::

    name = "pad-on-disc"
    [params]
    k1 = 1e4
    F = 10.0
    [[masses]]                     # one coordinate each; x positive in the direction of travel
    name = "pad"                   # role "pad"/"disc" gives channels pad_accel ... (optional)
    m = 5.0                        # kg (or kg m^2 for a rotational coordinate)
    role = "pad"
    frame_velocity = 0.001         # m/s: measured relative to a frame moving at this speed
    [[springs]]                    # between a and b; without b, to a's own frame
    a = "pad"
    k = "k1"
    [[dampers]]
    a = "pad"
    c = 1.0
    [[contacts]]                   # rel_vel = v_a - v_b + v_drive (absolute velocities);
    b = "pad"                      # force -R on a, +R on b; a or b may be omitted (ground)
    v_drive = 0.002                # e.g. a belt speed
    normal_force = "F"
    law = "coulomb"
    mu_s = 0.6
    mu_k = 0.4
    [operating]
    normal_force = "F"

*Matrix form* (what :func:`save_model` writes, exact round trip): ``dof_names``, ``M``,
``C``, ``K``, ``f_ext``, ``[[contacts]]`` with ``w``, ``v_drive``, ``B``,
``normal_force``, ``law``, ``[contacts.coefficients]``, and ``[sensors.NAME]`` read-outs.
A file with ``preset = NAME`` rebuilds through that preset on ``with_params``.
"""

from __future__ import annotations

import functools
import math
import os
import tomllib
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from groanlab._util.atomic import atomic_open
from groanlab.errors import GroanlabError, ParameterError
from groanlab.models.elements import _CONTACT_KEYS, build_elements
from groanlab.models.friction import law_spec
from groanlab.models.lumped import Contact, Model, Sensor
from groanlab.models.presets import PRESETS, preset


def load_model(path: str | os.PathLike) -> Model:
    """Read a model from a TOML file (element or matrix form, see the module docstring).

    Raises
    ------
    GroanlabError
        If the file is missing or not TOML; ParameterError for bad model content.
    """
    path = Path(path)
    try:
        doc = tomllib.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise GroanlabError(f"{path}: no such file") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise GroanlabError(f"{path}: not a valid TOML model ({exc})") from None
    except RecursionError:
        raise GroanlabError(f"{path}: not a valid TOML model (nested too deeply)") from None
    except OSError as exc:
        raise GroanlabError(f"{path}: cannot read ({exc.strerror or exc})") from None
    doc.setdefault("name", path.stem)
    try:
        check_size(doc)
        if "M" in doc:
            return _from_matrices(doc)
        return _from_elements(doc)
    except ParameterError as exc:
        raise ParameterError(f"{path}: {exc}") from None
    except (TypeError, ValueError, KeyError, AttributeError, RecursionError) as exc:
        # a value of the wrong kind (a string or table where a number belongs ...)
        what = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise ParameterError(f"{path}: malformed model ({what[:200]})") from None


#: Largest model the engine runs: its n x n work arrays live on the stack (65,536
#: elements, ``groanlab.engine.stack.MAX_ELEMENTS``), so n <= 256 degrees of freedom.
MAX_DOF = 256
#: Largest number of friction contacts of a model.
MAX_CONTACTS = 64


def _count(value: Any) -> int:
    return len(value) if isinstance(value, list | dict) else 0


def check_size(doc: Mapping[str, Any]) -> None:
    """Refuse a model beyond :data:`MAX_DOF` or :data:`MAX_CONTACTS` from the parsed
    document alone, before any matrix is built (a small file must not cost gigabytes)."""
    n = max(_count(doc.get("masses")), _count(doc.get("dof_names")), _count(doc.get("M")))
    if n > MAX_DOF:
        raise ParameterError(f"model {str(doc.get('name'))!r}: {n} degrees of freedom, "
                             f"more than the engine's limit of {MAX_DOF}")
    contacts = _count(doc.get("contacts"))
    if contacts > MAX_CONTACTS:
        raise ParameterError(f"model {str(doc.get('name'))!r}: {contacts} contacts, more "
                             f"than the limit of {MAX_CONTACTS}")


def _from_elements(doc: Mapping[str, Any]) -> Model:
    doc, params = promote_contact_coefficients(doc)
    return _rebuild_elements(doc, params, {}, str(doc.get("friction", "")))


def promote_contact_coefficients(doc: Mapping[str, Any]) -> tuple[dict[str, Any],
                                                                  dict[str, float]]:
    """Friction coefficients written as numbers in a contact, made parameters.

    ``mu_s = 0.6`` in a ``[[contacts]]`` table becomes the parameter ``mu_s`` (so
    ``with_params(mu_s=...)``, ``--set`` and ``groanlab fit`` reach it like a
    ``[params]`` entry), when no ``[params]`` entry has that name and every contact that
    writes it gives the same value; otherwise the parameter of contact ``i`` is
    ``NAME_i``.

    Returns
    -------
    doc : dict
        The document with those coefficients referring to their parameters.
    params : dict
        ``[params]`` plus the promoted coefficients (name -> value).
    """
    params = {k: float(v) for k, v in doc.get("params", {}).items()}
    contacts = [dict(c) for c in doc.get("contacts", []) if isinstance(c, Mapping)]
    if len(contacts) != len(doc.get("contacts", [])):
        return dict(doc), params  # malformed: the builder says what is wrong
    literal: dict[str, list[tuple[int, float]]] = {}
    for i, c in enumerate(contacts):
        for key, value in c.items():
            if (key not in _CONTACT_KEYS and isinstance(value, int | float)
                    and not isinstance(value, bool)):
                literal.setdefault(key, []).append((i, float(value)))
    for key, written in literal.items():
        shared = key not in params and len({v for _, v in written}) == 1
        for i, value in written:
            name = key if shared else f"{key}_{i}"
            if name in params and not shared:
                continue  # the name is taken: the coefficient stays a number
            params[name] = value
            contacts[i][key] = name
    return {**doc, "contacts": contacts}, params


def _rebuild_elements(doc: Mapping[str, Any], params: Mapping[str, float],
                      changes: Mapping[str, float], friction: str) -> Model:
    unknown = [k for k in changes if k not in params]
    if unknown:
        raise ParameterError(f"model {doc['name']!r}: unknown parameter {unknown[0]!r} "
                             f"(known: {', '.join(params) or 'none'})")
    values = {**params, **{k: float(v) for k, v in changes.items()}}
    structure, laws = build_elements(doc, values, friction or None)
    contacts = tuple(Contact(g.w, g.v_drive, g.B, g.normal_force, law, coefficients)
                     for g, (law, coefficients) in zip(structure.contacts, laws))
    return Model(name=str(doc["name"]), dof_names=structure.dof_names, M=structure.M,
                 C=structure.C, K=structure.K, f_ext=structure.f_ext, contacts=contacts,
                 sensors=structure.sensors, params=values,
                 operating=dict(doc.get("operating", {})),
                 friction=laws[0][0] if laws else "",
                 rebuild=functools.partial(_rebuild_elements, doc, values))


def _array(doc: Mapping[str, Any], key: str, where: str) -> np.ndarray:
    try:
        return np.array(doc[key], dtype=np.float64)
    except KeyError:
        raise ParameterError(f"{where}: missing {key!r}") from None
    except (TypeError, ValueError):
        raise ParameterError(f"{where}: {key!r} must be numbers") from None


def _from_matrices(doc: Mapping[str, Any]) -> Model:
    where = f"model {doc['name']!r}"
    contacts = []
    for i, c in enumerate(doc.get("contacts", [])):
        cw = f"{where} contact {i}"
        law = str(c.get("law", "coulomb"))
        law_spec(law)
        contacts.append(Contact(_array(c, "w", cw), float(c.get("v_drive", 0.0)),
                                _array(c, "B", cw), float(c.get("normal_force", 0.0)), law,
                                dict(c.get("coefficients", {})),
                                str(c.get("velocity_unit", "m/s"))))
    sensors = {}
    for name, s in doc.get("sensors", {}).items():
        sensors[name] = Sensor(s.get("role"), str(s.get("unit", "")), s.get("q"), s.get("v"),
                               s.get("a"), s.get("force"), float(s.get("offset", 0.0)))
    rebuild = None
    name = doc.get("preset")
    if name is not None:
        if name not in PRESETS:
            raise ParameterError(f"{where}: unknown preset {name!r}")
        current = dict(doc.get("params", {}))
        rebuild = functools.partial(_rebuild_preset, name, current,
                                    str(doc.get("friction", "")))
    n = len(doc.get("dof_names", []))
    return Model(name=str(doc["name"]), dof_names=tuple(doc.get("dof_names", [])),
                 M=_array(doc, "M", where), C=_array(doc, "C", where),
                 K=_array(doc, "K", where),
                 f_ext=np.array(doc.get("f_ext", np.zeros(n)), dtype=np.float64),
                 contacts=tuple(contacts), sensors=sensors, params=doc.get("params", {}),
                 operating=doc.get("operating", {}), friction=str(doc.get("friction", "")),
                 rebuild=rebuild)


def _rebuild_preset(name: str, current: Mapping[str, float], current_law: str,
                    changes: Mapping[str, float], friction: str) -> Model:
    return preset(name, friction=current_law, **current).with_params(friction=friction,
                                                                     **changes)


def save_model(model: Model, path: str | os.PathLike) -> Path:
    """Write ``model`` in matrix form (atomically); :func:`load_model` reads it back exactly.

    Returns
    -------
    Path
        The path written.
    """
    lines = ["# groanlab model", f"name = {_value(model.name)}",
             f"friction = {_value(model.friction)}"]
    if model.name in PRESETS and model.rebuild is not None:
        lines.append(f"preset = {_value(model.name)}")
    lines += [f"dof_names = {_value(list(model.dof_names))}"]
    for key in ("M", "C", "K", "f_ext"):
        lines.append(f"{key} = {_value(getattr(model, key))}")
    lines += ["", "[params]", *(f"{_key(k)} = {_value(v)}" for k, v in model.params.items())]
    lines += ["", "[operating]", *(f"{k} = {_value(v)}" for k, v in model.operating.items())]
    for c in model.contacts:
        lines += ["", "[[contacts]]", f"w = {_value(c.w)}", f"v_drive = {_value(c.v_drive)}",
                  f"B = {_value(c.B)}", f"normal_force = {_value(c.normal_force)}",
                  f"law = {_value(c.law)}", f"velocity_unit = {_value(c.velocity_unit)}",
                  "[contacts.coefficients]",
                  *(f"{_key(k)} = {_value(v)}" for k, v in c.coefficients.items())]
    for name, s in model.sensors.items():
        lines += ["", f"[sensors.{_key(name)}]"]
        if s.role:
            lines.append(f"role = {_value(s.role)}")
        lines += [f"unit = {_value(s.unit)}", f"q = {_value(s.q)}", f"v = {_value(s.v)}",
                  f"a = {_value(s.a)}", f"force = {_value(s.force)}",
                  f"offset = {_value(s.offset)}"]
    path = Path(path)
    with atomic_open(path, "w", encoding="utf-8") as fh:
        fh.write("\n".join(lines) + "\n")
    return path


def _key(name: str) -> str:
    bare = name.replace("_", "").replace("-", "").isalnum() and name.isascii()
    return name if bare else _value(name)


#: TOML's short escapes; every other control character is written as ``\uXXXX``.
_TOML_ESCAPES = {'"': '\\"', "\\": "\\\\", "\b": "\\b", "\t": "\\t", "\n": "\\n",
                 "\f": "\\f", "\r": "\\r"}


def _toml_string(text: str) -> str:
    """``text`` as a TOML basic string: quote, backslash and every control character
    (U+0000..U+001F, U+007F..U+009F) escaped, so that any name reads back exactly."""
    return '"' + "".join(
        _TOML_ESCAPES.get(ch) or (f"\\u{ord(ch):04x}" if ord(ch) < 0x20 or 0x7F <= ord(ch) <= 0x9F
                                  else ch) for ch in text) + '"'


def _value(x: Any) -> str:
    if isinstance(x, str):
        return _toml_string(x)
    if isinstance(x, np.ndarray):
        return _value(x.tolist())
    if isinstance(x, list | tuple):
        return "[" + ", ".join(_value(v) for v in x) + "]"
    value = float(x)
    if math.isnan(value):
        return "nan"
    if math.isinf(value):
        return "inf" if value > 0 else "-inf"
    return repr(value)
