"""The channels an analysis uses: picked by name or role, checked, on one time base.

:func:`pick_inputs` turns a Recording into :class:`Inputs`: uniformly sampled Signals in
SI for the pad and disc (accelerations or velocities, on the same samples), and, when
present, the pad displacement, friction force, relative velocity, stick flag and a
microphone (sound pressure, Pa). Bad
channels raise :class:`~groanlab.errors.GroanlabError` naming the channel (NaN-filled,
constant pad or force, too short) or add a line to ``notes`` (some NaN samples, which
are interpolated; clipping; resampling; a constant disc, which is then left out).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from groanlab._util.units import is_si, to_si
from groanlab.errors import ChannelError, GroanlabError
from groanlab.io.quality import value_problems
from groanlab.recording import Recording, Signal
from groanlab.signal.filters import fill_nonfinite, highpass

#: Fewest samples a channel needs to be analysed.
MIN_SAMPLES = 64

#: Unit -> kind of a pad/disc channel.
KINDS = {"m/s^2": "accel", "m/s": "vel"}

#: Role -> kind of a pad/disc channel.
ROLE_KINDS = {"pad_accel": "accel", "pad_vel": "vel", "disc_accel": "accel",
              "disc_vel": "vel"}


@dataclass(frozen=True)
class Inputs:
    """Checked, uniformly sampled channels for one analysis (``None`` where absent)."""

    pad: Signal | None = None
    pad_kind: str | None = None
    disc: Signal | None = None
    pad_disp: Signal | None = None
    force: Signal | None = None
    rel_vel: Signal | None = None
    stick_flag: Signal | None = None
    microphone: Signal | None = None
    channels: dict[str, str] = field(default_factory=dict)

    @property
    def fs(self) -> float | None:
        """Sample rate (Hz) of the main channel."""
        main = self.pad or self.stick_flag or self.rel_vel or self.force or self.pad_disp
        return None if main is None else main.fs

    def pad_filtered(self, highpass_hz: float, order: int) -> np.ndarray | None:
        """The pad channel high-passed (offset and drift removed), or ``None``."""
        if self.pad is None:
            return None
        return highpass(self.pad.values, self.pad.fs, highpass_hz, order=order,
                        edges="mirror")


def _find(rec: Recording, name: str | None, roles: tuple[str, ...]) -> Signal | None:
    if name is not None:
        return rec[name]
    for role in roles:
        try:
            return rec.by_role(role)
        except ChannelError:
            continue
    return None


def _in_si(sig: Signal | None) -> Signal | None:
    """A pad/disc channel in a unit that converts to m/s² or m/s (g, mm/s ...), in SI."""
    if sig is None or sig.unit in KINDS:
        return sig
    values, unit = to_si(np.asarray(sig.values, dtype=np.float64), sig.unit)
    if unit not in KINDS:
        return sig
    return sig.derive(values, f"{sig.unit} -> {unit}", unit=unit)


def _kind(sig: Signal, what: str) -> str:
    """``"accel"`` or ``"vel"`` from the unit (from the role only if the unit is empty)."""
    kind = KINDS.get(sig.unit) or (ROLE_KINDS.get(sig.role or "") if not sig.unit else None)
    if kind is None:
        raise GroanlabError(f"{what} channel {sig.name!r}: unit {sig.unit!r} is neither "
                            "m/s^2 nor m/s (calibrate it with a channel mapping)")
    return kind


def _require_si(sig: Signal | None, where: str) -> Signal | None:
    """``sig`` unless its unit is one groanlab could not convert to SI (then an error)."""
    if sig is not None and sig.unit and not is_si(sig.unit):
        raise GroanlabError(f"{where}: channel {sig.name!r} is in {sig.unit!r}, which "
                            "groanlab cannot convert to SI; give its unit in a channel "
                            "mapping (--channels) or correct the header")
    return sig


def _prepared(sig: Signal, *, where: str, notes: list[str], required: bool) -> Signal | None:
    """``sig`` checked and uniform; ``None`` (with a note) if unusable and not required."""
    values = np.asarray(sig.values, dtype=np.float64)
    finite = np.isfinite(values)
    problems = value_problems(sig.name, values, sig.t, where=where)
    label = f"{where}: channel {sig.name!r}"
    if sig.n < MIN_SAMPLES or finite.sum() < MIN_SAMPLES:
        raise GroanlabError(f"{label}: {int(finite.sum())} finite samples in the window are "
                            f"too few to analyse (need at least {MIN_SAMPLES})")
    usable = values[finite]
    if usable.min() == usable.max():
        if required:
            raise GroanlabError(f"{label} is constant ({usable[0]:g}): no motion to analyse")
        notes.append(f"{label} is constant ({usable[0]:g}): left out of the analysis")
        return None
    notes.extend(problems)
    if not finite.all():
        sig = sig.derive(fill_nonfinite(values, sig.t),
                         f"{int((~finite).sum())} NaN/inf samples interpolated")
    if not sig.is_uniform:
        notes.append(f"{label}: non-uniform time base resampled to {sig.rate:.6g} Hz")
        sig = sig.resample(sig.rate)
    return sig


def pick_inputs(rec: Recording, *, pad: str | None = None, disc: str | None = None,
                force: str | None = None, notes: list[str]) -> Inputs:
    """Pick and check the channels of an analysis (see the module docstring).

    Parameters
    ----------
    rec : Recording
        The recording, already restricted to the analysis window.
    pad, disc, force : str, optional
        Channel names; default by role.
    notes : list of str
        Warnings are appended here.
    """
    where = str(rec.meta.get("source") or "recording")
    found = {"pad": _find(rec, pad, ("pad_accel", "pad_vel")),
             "force": _find(rec, force, ("friction_force",)),
             "pad_disp": _find(rec, None, ("pad_disp",)),
             "rel_vel": _find(rec, None, ("rel_vel",)),
             "stick": _find(rec, None, ("stick",)),
             "microphone": _find(rec, None, ("microphone",))}
    pad_sig = found["pad"] = _in_si(found["pad"])
    for sig in found.values():
        _require_si(sig, where)
    pad_kind = None if pad_sig is None else _kind(pad_sig, "pad")
    disc_roles = ("disc_accel", "disc_vel") if pad_kind != "vel" else ("disc_vel", "disc_accel")
    disc_sig = _require_si(_in_si(_find(rec, disc, disc_roles)), where)
    if disc_sig is not None and pad_sig is not None and _kind(disc_sig, "disc") != pad_kind:
        raise GroanlabError(f"disc channel {disc_sig.name!r} is a {_kind(disc_sig, 'disc')} "
                            f"but pad channel {pad_sig.name!r} a {pad_kind}")
    checked: dict[str, Signal | None] = {}
    for key, sig in {**found, "disc": disc_sig}.items():
        required = key == "pad" or (key == "force" and force is not None)
        checked[key] = None if sig is None else _prepared(sig, where=where, notes=notes,
                                                          required=required)
    pad_sig, disc_sig = checked["pad"], checked["disc"]
    if pad_sig is not None and disc_sig is None and pad_kind is not None:
        notes.append("no disc channel: the disc is taken to move at constant speed")
    if pad_sig is not None and disc_sig is not None and (
            disc_sig.n != pad_sig.n or disc_sig.fs != pad_sig.fs or disc_sig.t0 != pad_sig.t0):
        notes.append(f"channel {disc_sig.name!r} resampled onto the samples of "
                     f"{pad_sig.name!r}")
        disc_sig = disc_sig.resample(t=pad_sig.t)
    kind = pad_kind or "accel"
    used = {f"pad_{kind}": pad_sig, f"disc_{kind}": disc_sig,
            "friction_force": checked["force"], "pad_disp": checked["pad_disp"],
            "rel_vel": checked["rel_vel"], "stick": checked["stick"],
            "microphone": checked["microphone"]}
    channels = {role: sig.name for role, sig in used.items() if sig is not None}
    if not channels:
        raise GroanlabError(f"{where}: no channel to analyse (no pad, disc, rel_vel, stick or "
                            "friction-force channel by role; name them with --pad/"
                            "--friction-force)")
    return Inputs(pad=pad_sig, pad_kind=pad_kind if pad_sig is not None else None,
                  disc=disc_sig, pad_disp=checked["pad_disp"], force=checked["force"],
                  rel_vel=checked["rel_vel"], stick_flag=checked["stick"],
                  microphone=checked["microphone"], channels=channels)
