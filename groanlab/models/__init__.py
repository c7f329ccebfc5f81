"""Models as data: friction laws, lumped M-C-K models with friction contacts, presets.

See docs/architecture.md "Models (layer 2) and engine (layer 3)".
"""

from groanlab.models.friction import LAWS, dmu_dv, mu
from groanlab.models.lumped import Contact, Model, Sensor
from groanlab.models.presets import PRESETS, preset
from groanlab.models.toml import load_model, save_model

__all__ = ["LAWS", "PRESETS", "Contact", "Model", "Sensor", "dmu_dv", "load_model", "mu",
           "preset", "save_model"]
