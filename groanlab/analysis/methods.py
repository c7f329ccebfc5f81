"""How an analysis finds its stick phases: one name per method."""

from __future__ import annotations

from enum import StrEnum


class StickMethod(StrEnum):
    """Where the stick phases of an :class:`~groanlab.analysis.Analysis` came from.

    A ``str`` enum: the value is what ``settings["stick_method"]`` holds in the JSON of
    ``groanlab analyze``. In order of preference (the first the recording allows wins):
    """

    PAD_ACCEL = "pad-disc relative acceleration"
    """Pad (and disc) accelerations: the relative acceleration vanishes in stick."""
    PAD_VEL = "pad-disc relative velocity"
    """Pad (and disc) velocities, differentiated."""
    STICK_CHANNEL = "stick channel"
    """A recorded stick flag (a model run's ``stick`` channel)."""
    REL_VEL = "rel_vel threshold"
    """A recorded relative velocity below ``rel_vel_threshold``."""
    FORCE_DROPS = "friction-force drops"
    """Breakaways as drops of a recorded friction force."""
    NONE = "none"
    """No channel to find stick phases in."""

    @property
    def from_pad(self) -> bool:
        """Found from the pad (and disc) motion."""
        return self in (StickMethod.PAD_ACCEL, StickMethod.PAD_VEL)
