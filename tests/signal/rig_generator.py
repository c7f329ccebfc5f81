"""Rig-like pad/disc accelerations with exactly known stick phases (shares no detector code).

The pad is a mass ``m`` on a spring ``k`` pressed with normal force ``N`` on a disc
surface that moves at constant speed ``v_b`` (Coulomb friction, static ``mu_s`` drawn
per cycle, kinetic ``mu_k``). Every phase has a closed-form solution:

- stick: the pad moves with the disc, ``x' = v_b``, ``x'' = 0``, until the spring force
  reaches the static limit, ``k x = mu_s N`` (breakaway);
- slip: ``m x'' + k x = mu_k N``, i.e. ``x = x_k + D cos(w t) + (v_b / w) sin(w t)`` with
  ``x_k = mu_k N / k``, ``D = x_s - x_k``, ``w = sqrt(k / m)``, until ``x' = v_b`` again,
  after ``t_slip = (2 pi - 2 phi) / w`` with ``phi = atan2(D w, v_b)``, at
  ``x = x_k - D`` (the mirror image of the breakaway point);
- the next stick lasts ``(x_s' - (x_k - D)) / v_b`` for the next cycle's limit ``x_s'``.

Both sensors also see a common vibration of the whole assembly (it cancels in the
difference, as in stick pad and disc move together), offsets, a slow drift, white
noise and 16-bit quantisation over a stated full scale.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class RigTruth:
    """Exact answers of a generated recording."""

    t: np.ndarray            # sample times (s)
    pad: np.ndarray          # measured pad acceleration (m/s^2)
    disc: np.ndarray         # measured disc acceleration (m/s^2)
    rel_acc: np.ndarray      # exact relative acceleration pad - disc (m/s^2)
    stick: np.ndarray        # exact stick state per sample
    breakaways: np.ndarray   # exact breakaway times (s)
    stick_starts: np.ndarray  # exact times stick begins (s)
    fs: float
    full_scale: float        # +- full scale of the 16-bit converter (m/s^2)
    noise_rms: float         # noise RMS added to each sensor (m/s^2)


def pad_motion(*, duration: float, fs: float, m: float = 5.0, k: float = 1e5,
               normal_force: float = 1000.0, mu_k: float = 0.5,
               mu_s: tuple[float, float] = (0.6, 0.6), v_b: float = 0.05,
               t_first: float = 0.013, seed: int = 0):
    """Exact pad acceleration relative to the disc and the stick/slip event times."""
    rng = np.random.default_rng(seed)
    w = np.sqrt(k / m)
    x_k = mu_k * normal_force / k
    t = np.arange(round(duration * fs)) / fs
    acc = np.zeros_like(t)
    stick = np.ones(t.size, dtype=bool)
    breakaways, stick_starts = [], []
    t_break = t_first
    x_s = rng.uniform(*mu_s) * normal_force / k
    while t_break < duration:
        d = x_s - x_k
        phi = np.arctan2(d * w, v_b)
        t_slip = (2 * np.pi - 2 * phi) / w
        breakaways.append(t_break)
        in_slip = (t >= t_break) & (t < t_break + t_slip)
        tau = t[in_slip] - t_break
        x = x_k + d * np.cos(w * tau) + v_b / w * np.sin(w * tau)
        acc[in_slip] = -w**2 * (x - x_k)
        stick[in_slip] = False
        stick_start = t_break + t_slip
        stick_starts.append(stick_start)
        x_next = rng.uniform(*mu_s) * normal_force / k
        t_break = stick_start + (x_next - (x_k - d)) / v_b
        x_s = x_next
    # pad acceleration is x''; the disc (belt) does not accelerate: rel = pad - disc
    return t, acc, stick, np.array(breakaways), np.array(stick_starts)


def with_holds(t, acc, stick, breaks, starts, *, fs: float, holds):
    """Insert holds (the disc pauses mid-stick: longer stick, exact) before breakaways.

    ``holds`` is a sequence of ``(cycle, seconds)``: the stick phase that ends at breakaway
    number ``cycle`` is made ``seconds`` longer.
    """
    pieces_a, pieces_s, cut = [], [], 0
    original = breaks
    breaks, starts = breaks.copy(), starts.copy()
    for cycle, seconds in sorted(holds):
        at = round((original[cycle] - 0.002) * fs)  # 2 ms before the breakaway: in stick
        n = round(seconds * fs)
        pieces_a += [acc[cut:at], np.zeros(n)]
        pieces_s += [stick[cut:at], np.ones(n, dtype=bool)]
        cut = at
        breaks[cycle:] += n / fs
        starts[cycle:] += n / fs
    pieces_a.append(acc[cut:])
    pieces_s.append(stick[cut:])
    acc, stick = np.concatenate(pieces_a), np.concatenate(pieces_s)
    return np.arange(acc.size) / fs, acc, stick, breaks, starts


def rig_recording(*, duration: float = 5.0, fs: float = 10_000.0, noise_ratio: float = 0.05,
                  pad_offset: float = 0.7, disc_offset: float = -0.3, drift: float = 0.2,
                  full_scale: float = 50.0, common: float = 3.0, seed: int = 0,
                  holds=(), **motion) -> RigTruth:
    """A pad/disc accelerometer pair around :func:`pad_motion`.

    Parameters
    ----------
    noise_ratio : float
        White-noise RMS on each sensor as a share of the relative-acceleration RMS.
    pad_offset, disc_offset : float
        Sensor offsets (m/s^2).
    drift : float
        Amplitude of a slow drift (m/s^2) on each sensor (0.05 Hz sine plus a ramp).
    full_scale : float
        The 16-bit converter spans +- full_scale (m/s^2).
    common : float
        Amplitude (m/s^2) of the vibration both sensors share (37 Hz and 260 Hz).
    holds : sequence of (int, float)
        Stick phases made longer (see :func:`with_holds`): intermittent groan.
    """
    t, rel, stick, breaks, starts = pad_motion(duration=duration, fs=fs, seed=seed, **motion)
    if holds:
        t, rel, stick, breaks, starts = with_holds(t, rel, stick, breaks, starts, fs=fs,
                                                   holds=holds)
        duration = t[-1] + 1 / fs
    rng = np.random.default_rng(seed + 1)
    noise_rms = noise_ratio * float(np.sqrt(np.mean(rel**2)))
    shared = common * (np.sin(2 * np.pi * 37 * t) + 0.5 * np.sin(2 * np.pi * 260 * t + 1))
    slow = drift * (np.sin(2 * np.pi * 0.05 * t + 0.4) + t / max(duration, 1e-9))
    lsb = 2 * full_scale / 2**16

    def sensor(truth, offset, phase):
        raw = truth + shared + offset + slow * phase + rng.normal(0, noise_rms, t.size)
        return np.clip(np.round(raw / lsb) * lsb, -full_scale, full_scale - lsb)

    pad = sensor(rel, pad_offset, 1.0)
    disc = sensor(np.zeros_like(t), disc_offset, -0.6)
    return RigTruth(t=t, pad=pad, disc=disc, rel_acc=rel, stick=stick, breakaways=breaks,
                    stick_starts=starts, fs=fs, full_scale=full_scale, noise_rms=noise_rms)
