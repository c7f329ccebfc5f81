"""Every model of the source papers as a preset: one table, :data:`PRESETS`.

``preset(name, friction=None, **params)`` builds a validated :class:`Model`. Each preset
uses its own paper's symbols (SI units); the builders and their docstrings (equations,
coordinates, sign of ``rel_vel``, source, parameters with units and defaults, values
*chosen* where the paper leaves them open) are in :mod:`groanlab.models.translational`
and :mod:`groanlab.models.torsional`.
"""

from __future__ import annotations

import functools
import inspect
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

from groanlab.errors import ParameterError
from groanlab.models import torsional, translational
from groanlab.models.friction import LAWS, law_spec
from groanlab.models.lumped import Contact, Model
from groanlab.models.parts import PresetParam


@dataclass(frozen=True)
class Preset:
    """A preset in :data:`PRESETS`.

    Attributes
    ----------
    name : str
        Preset name.
    build : callable
        ``build(values) -> Structure`` (dof names, matrices, contact geometry, sensors).
    params : tuple of PresetParam
        Structural parameters (not the friction law's coefficients).
    default_law : str
        Friction law used unless ``friction=`` is given.
    law_defaults : mapping
        Law name -> coefficient defaults overriding :data:`LAWS` defaults for this preset.
    chosen_law_values : tuple of str
        Law coefficients whose defaults are chosen here (the paper gives none).
    operating : mapping
        ``normal_force`` / ``sliding_speed`` -> parameter name.
    source : str
        Paper the preset comes from.
    run : tuple of float
        Default run ``(duration s, output rate Hz)`` showing several stick-slip cycles
        (used by ``groanlab simulate`` when not given).
    """

    name: str
    build: Callable[[Mapping[str, float]], Any]
    params: tuple[PresetParam, ...]
    default_law: str
    law_defaults: Mapping[str, Mapping[str, float]]
    operating: Mapping[str, str]
    source: str
    run: tuple[float, float]
    chosen_law_values: tuple[str, ...] = field(default=())

    @property
    def doc(self) -> str:
        """The builder's docstring (equations, coordinates, parameters)."""
        return inspect.getdoc(self.build) or ""

    def law_coefficients(self, law: str) -> dict[str, float]:
        """Default coefficients of ``law`` in this preset."""
        return {**law_spec(law).defaults(), **self.law_defaults.get(law, {})}

    def defaults(self, law: str | None = None) -> dict[str, float]:
        """Every default parameter (structure, then the law's coefficients)."""
        return {**{p.name: p.default for p in self.params},
                **self.law_coefficients(law or self.default_law)}


def _preset(module, name: str) -> Preset:
    info = module.PRESET_INFO[name]
    return Preset(name=name, **info)


#: Preset name -> specification. The one list of presets (``groanlab models``, docs).
PRESETS: dict[str, Preset] = {p.name: p for p in (
    _preset(translational, "minimal-1dof"),
    _preset(translational, "caliper-disc-2dof"),
    _preset(translational, "wheel-2dof"),
    _preset(translational, "caliper-wheel-3dof"),
    _preset(torsional, "seemann-hetzler-2dof"),
    _preset(torsional, "wei-4dof"),
)}


def preset_spec(name: str) -> Preset:
    """The :class:`Preset` called ``name``, or a ParameterError listing the presets."""
    try:
        return PRESETS[name]
    except KeyError:
        raise ParameterError(f"unknown preset {name!r} (known: {', '.join(PRESETS)})") from None


def _check_structural(spec: Preset, values: Mapping[str, float]) -> None:
    for p in spec.params:
        x = values[p.name]
        ok = math.isfinite(x) and (x > p.minimum if p.strict else x >= p.minimum)
        if not ok:
            rel = ">" if p.strict else ">="
            raise ParameterError(f"preset {spec.name}: parameter {p.name} = {x:g} {p.unit} "
                                 f"must be finite and {rel} {p.minimum:g} ({p.doc})")


def preset(name: str, *, friction: str | None = None, **params: float) -> Model:
    """Build the preset ``name`` with ``params`` overriding its defaults.

    Parameters
    ----------
    name : str
        A preset in :data:`PRESETS` (``groanlab models`` lists them).
    friction : str, optional
        Friction law (:data:`groanlab.models.friction.LAWS`); default: the preset's own.
    **params : float
        Structural parameters and coefficients of the friction law (SI, paper symbols).

    Returns
    -------
    Model

    Raises
    ------
    ParameterError
        On an unknown preset, law or parameter name, or an invalid value (negative mass,
        ``mu_k > mu_s`` ...); the message names the parameter.

    Examples
    --------
    >>> m = preset("caliper-disc-2dof", F=15.0)          # doctest: +SKIP
    >>> m2 = m.with_params(k1=2e4)                        # doctest: +SKIP
    """
    spec = preset_spec(name)
    law = friction or spec.default_law
    lspec = law_spec(law)
    defaults = spec.defaults(law)
    unknown = [k for k in params if k not in defaults]
    if unknown:
        raise ParameterError(f"preset {name}: unknown parameter {unknown[0]!r} with friction "
                             f"law {law} (known: {', '.join(defaults)})")
    values: dict[str, float] = {}
    for key, default in defaults.items():
        x = params.get(key, default)
        try:
            values[key] = float(x)
        except (TypeError, ValueError):
            raise ParameterError(f"preset {name}: parameter {key} = {x!r} is not a number") \
                from None
    _check_structural(spec, values)
    coefficients = {k: values[k] for k in lspec.param_names}
    lspec.coefficients(coefficients, where=f"preset {name}")
    structure = spec.build(values)
    contacts = tuple(Contact(g.w, g.v_drive, g.B, g.normal_force, law, coefficients,
                             g.velocity_unit) for g in structure.contacts)
    return Model(name=name, dof_names=structure.dof_names, M=structure.M, C=structure.C,
                 K=structure.K, f_ext=structure.f_ext, contacts=contacts,
                 sensors=structure.sensors, params=values, operating=dict(spec.operating),
                 friction=law, rebuild=functools.partial(_rebuild, name, values, law))


def _rebuild(name: str, current: Mapping[str, float], current_law: str,
             changes: Mapping[str, float], friction: str) -> Model:
    spec = PRESETS[name]
    keep = {p.name: current[p.name] for p in spec.params}
    if friction == current_law:
        keep.update({k: current[k] for k in LAWS[friction].param_names})
    return preset(name, friction=friction, **{**keep, **changes})


def describe(name: str) -> dict[str, Any]:
    """JSON-ready description of a preset (the entry of ``groanlab models --json``)."""
    spec = preset_spec(name)
    doc = spec.doc
    return {
        "name": spec.name,
        "summary": doc.splitlines()[0] if doc else "",
        "source": spec.source,
        "friction": spec.default_law,
        "operating": dict(spec.operating),
        "default_run": {"duration_s": spec.run[0], "fs_hz": spec.run[1]},
        "params": [{"name": p.name, "default": p.default, "unit": p.unit, "doc": p.doc,
                    "chosen": p.chosen} for p in spec.params],
        "friction_params": {
            law: [{"name": lp.name, "default": spec.law_coefficients(law)[lp.name],
                   "unit": lp.unit, "doc": lp.doc,
                   "chosen": law != spec.default_law or lp.name in spec.chosen_law_values}
                  for lp in LAWS[law].params]
            for law in LAWS},
    }
