"""``groanlab simulate PRESET|MODEL.toml``: run a model, print its stick-slip features."""

from __future__ import annotations

import argparse
from collections.abc import Mapping
from typing import Any

from groanlab.cli.common import add_set_args, emit, finite_float, fmt, parse_sets

#: ``engine.simulate.METHODS`` (not imported here: the command line starts without numba).
METHOD_NAMES = ("auto", "dopri5", "rodas5p", "dop853")

HELP = "simulate a preset or a TOML model; print stick-slip frequency, stick fraction, spectrum"
#: Default (duration s, fs Hz) of a TOML model (presets declare their own).
DEFAULT_RUN = (2.0, 10000.0)


def add_arguments(p: argparse.ArgumentParser) -> None:
    """``MODEL``, ``--set``, ``--friction``, ``--duration``, ``--fs``, ``--transient``,
    ``--method``, ``--rtol``, ``--atol``, ``-o``."""
    p.add_argument("model", metavar="PRESET|MODEL.toml",
                   help="a preset name (groanlab models lists them) or a TOML model file")
    add_set_args(p)
    p.add_argument("--friction", metavar="LAW", default=None,
                   help="friction law: coulomb, stribeck, tanh-exp or linear "
                        "(default: the model's own)")
    p.add_argument("--duration", type=finite_float, default=None, metavar="S",
                   help="simulated time in seconds (default: the preset's default run, "
                        f"{DEFAULT_RUN[0]:g} s for TOML models)")
    p.add_argument("--fs", type=finite_float, default=None, metavar="HZ",
                   help="output sample rate in Hz (default: the preset's, "
                        f"{DEFAULT_RUN[1]:g} Hz for TOML models); events are located exactly")
    p.add_argument("--transient", type=finite_float, default=None, metavar="S",
                   help="initial time left out of the features (default: a quarter of --duration)")
    p.add_argument("--method", choices=METHOD_NAMES, default="auto",
                   help="integrator: auto (Dormand-Prince 5(4), or DOP853 at rtol <= 5e-9; "
                        "Rodas5P where a smooth law makes the run stiff), dopri5, or "
                        "rodas5p, dop853 (smooth laws only)")
    p.add_argument("--rtol", type=float, default=None, metavar="TOL",
                   help="relative tolerance of the integrator (default 1e-8)")
    p.add_argument("--atol", type=float, default=None, metavar="TOL",
                   help="absolute tolerance in SI state units (default 1e-12)")
    p.add_argument("-o", "--output", metavar="OUT", default=None,
                   help="write the simulated recording (.csv, .mcap ...) via groanlab.write")


def build_model(spec: str, params: Mapping[str, float], friction: str | None):
    """The model named by ``spec`` (preset name or ``.toml`` path) with ``params`` set."""
    from groanlab.models.presets import preset
    from groanlab.models.toml import load_model

    if spec.lower().endswith(".toml"):
        return load_model(spec).with_params(friction=friction, **params)
    return preset(spec, friction=friction, **params)


def result(model, rec, *, duration: float, fs: float, transient: float,
           output: str | None) -> dict[str, Any]:
    """The JSON document of ``groanlab simulate``."""
    sim = rec.meta["simulation"]
    return {"model": model.name, "friction": model.friction, "params": dict(model.params),
            "conditions": model.conditions(), "duration_s": duration, "fs_hz": fs,
            "transient_s": transient, **sim["features"], "method": sim["method"],
            "rtol": sim["rtol"], "atol": sim["atol"], "steps": sim["steps"],
            "rodas_steps": sim["rodas_steps"], "rejected_steps": sim["rejected_steps"],
            "rhs_evaluations": sim["rhs_evaluations"], "output": output}


def human(d: Mapping[str, Any]) -> str:
    """The readable summary."""
    cond = d["conditions"]
    return "\n".join([
        f"{d['model']} ({d['friction']}), {fmt(d['duration_s'], 's')} at {fmt(d['fs_hz'], 'Hz')}",
        f"  features after         {fmt(d['transient_s'], 's')} (transient left out)",
        f"  normal force           {fmt(cond.get('normal_force'), 'N')}",
        f"  sliding speed          {fmt(cond.get('sliding_speed'), 'm/s')}",
        f"  stick-slip frequency   {fmt(d['stick_slip_frequency_hz'], 'Hz')}",
        f"  stick fraction         {fmt(d['stick_fraction'])}",
        f"  stick phases           {d['n_stick_phases']}",
        f"  groan                  {'yes' if d['groan'] else 'no'}"
        + ("" if d["groan"] else f" ({d['stick_fraction_reason']})"),
        f"  groan frequency        {fmt(d['groan_frequency_hz'], 'Hz')} (pad acceleration)",
        f"  level                  {fmt(d['level_rms_m_s2'], 'm/s^2')} RMS "
        f"({fmt(d['level_rms_g'], 'g')})",
        f"  integrator             {d['method']}, {d['steps']} steps "
        f"({d['rodas_steps']} Rodas5P), rtol {d['rtol']:g}",
        f"  written                {d['output'] or '-'}",
    ])


def run(args: argparse.Namespace) -> int:
    """Simulate, optionally write the recording, print the features."""
    from groanlab.engine.simulate import simulate
    from groanlab.io import write
    from groanlab.models.presets import PRESETS

    model = build_model(args.model, parse_sets(args.params), args.friction)
    spec = PRESETS.get(args.model)
    run_duration, run_fs = spec.run if spec is not None else DEFAULT_RUN
    duration = run_duration if args.duration is None else args.duration
    fs = run_fs if args.fs is None else args.fs
    transient = duration / 4 if args.transient is None else args.transient
    tolerances = {k: v for k, v in (("rtol", args.rtol), ("atol", args.atol)) if v is not None}
    rec = simulate(model, duration=duration, fs=fs, transient=transient, method=args.method,
                   **tolerances)
    output = None
    if args.output:
        output = str(write(rec, args.output))
    emit(args, result(model, rec, duration=duration, fs=fs, transient=transient,
                      output=output), human)
    return 0
