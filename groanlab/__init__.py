"""groanlab: brake creep groan — recordings, stick-slip analysis, friction-oscillator models.

The public API is re-exported here and loaded on first use, so that the command line
starts fast::

    import groanlab as gl
    rec = gl.read("rig.mcap")
    pad = rec.by_role("pad_accel").highpass(5.0)
"""

from __future__ import annotations

import importlib
import importlib.metadata
from typing import Any

try:
    __version__ = importlib.metadata.version("groanlab")
except importlib.metadata.PackageNotFoundError:  # a source tree that is not installed
    __version__ = "0+unknown"

#: Public name -> module that defines it. The one list of the public API.
_API: dict[str, str] = {
    "GroanlabError": "groanlab.errors",
    "ChannelError": "groanlab.errors",
    "FormatError": "groanlab.errors",
    "ParameterError": "groanlab.errors",
    "RecoveryWarning": "groanlab.errors",
    "DataQualityWarning": "groanlab.errors",
    "ROLES": "groanlab.recording",
    "Signal": "groanlab.recording",
    "Recording": "groanlab.recording",
    "Channel": "groanlab.io.channels",
    "apply_mapping": "groanlab.io.channels",
    "read": "groanlab.io",
    "write": "groanlab.io",
    "inspect": "groanlab.io",
    "Model": "groanlab.models.lumped",
    "preset": "groanlab.models.presets",
    "PRESETS": "groanlab.models.presets",
    "LAWS": "groanlab.models.friction",
    "load_model": "groanlab.models.toml",
    "save_model": "groanlab.models.toml",
    "simulate": "groanlab.engine.simulate",
    "trajectory": "groanlab.engine.simulate",
    "Trajectory": "groanlab.engine.simulate",
    "Hyperplane": "groanlab.engine.ensemble",
    "Ensemble": "groanlab.engine.ensemble",
    "simulate_ensemble": "groanlab.engine.ensemble",
    "analyze": "groanlab.analysis",
    "Analysis": "groanlab.analysis",
    "StickMethod": "groanlab.analysis.methods",
    "write_rrd": "groanlab.viz.rerun_log",
    "write_report": "groanlab.viz.report",
    "validate_model": "groanlab.validate.compare",
    "Validation": "groanlab.validate.compare",
    "fit": "groanlab.validate.calibrate",
    "load_spec": "groanlab.validate.spec",
    "ValidationSpec": "groanlab.validate.spec",
    "sensor_view": "groanlab.validate.sensor",
    "validate_batch": "groanlab.validate.batch",
    "parallel_map": "groanlab._util.parallel",
    "stability": "groanlab.dynamics.stability",
    "stability_map": "groanlab.dynamics.stability",
    "classify_period": "groanlab.dynamics.poincare",
    "Section": "groanlab.dynamics.sections",
    "section_run": "groanlab.dynamics.sections",
    "RunSettings": "groanlab.dynamics.runs",
    "bifurcation": "groanlab.dynamics.bifurcation",
    "lyapunov_spectrum": "groanlab.dynamics.lyapunov",
    "model_lyapunov": "groanlab.dynamics.model_lyapunov",
    "switch_lyapunov": "groanlab.dynamics.switch_lyapunov",
    "check_period": "groanlab.dynamics.convergence",
    "check_chaos": "groanlab.dynamics.convergence",
    "parameter_study": "groanlab.dynamics.study",
}

__all__ = ["__version__", *_API]


def __getattr__(name: str) -> Any:
    try:
        module = _API[name]
    except KeyError:
        raise AttributeError(f"module 'groanlab' has no attribute {name!r}") from None
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(__all__)
