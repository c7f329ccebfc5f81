"""What a measurement chain adds to a stick-slip signal, found and taken out before detection.

A rig accelerometer does not deliver the contact's acceleration: mains hum adds lines at
50 or 60 Hz and their odd harmonics, the mounting resonance and the logger's anti-alias
filter ring after every jump of the acceleration (breakaway, stick onset), white noise
covers the rest. Stick detection needs quiet stick phases, so:

1. hum: in stick the contact's relative acceleration is zero, so a tone at a multiple of
   the mains frequency that the stick samples hold is hum (:func:`hum_tones` fits it
   there; :func:`folded_hum` gives a first estimate before stick phases are known) and
   is subtracted (:func:`remove_hum`): unlike a notch, this leaves the groan's own
   lines alone, however close to a mains multiple;
2. :func:`resonance_hz`: the mounting resonance shows as a bump of the spectrum above the
   groan's harmonics; a zero-phase Gaussian smoothing below it (:func:`smoothing_cutoff`,
   :func:`lowpass`) removes the ringing without shifting edges (the half-way point of a
   smoothed jump stays on the jump) and without ringing of its own;
3. the white-noise sigma measured before the low-pass scales by the filter's noise gain
   (:func:`noise_gain`).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from scipy import ndimage

from groanlab.signal.intervals import mask_from_runs, run_medians, runs
from groanlab.signal.spectral import welch_psd

#: Mains frequencies looked for (Hz).
MAINS_HZ = (50.0, 60.0)

#: Harmonics of the mains frequency looked for (1 = the fundamental).
HUM_HARMONICS = 7

#: Relative clock error searched around each hum frequency.
HUM_CLOCK_TOLERANCE = 1e-3

#: A hum tone's fitted amplitude stands this many standard errors above zero.
HUM_SIGMAS = 5.0

#: A hum tone's amplitude is at least this many noise sigmas (weaker tones do not
#: disturb detection).
HUM_MIN_SIGMA = 0.3

#: Length (s) of the chunks whose sums the mains-frequency search works on.
HUM_CHUNK_S = 0.005

#: Phase bins of one mains period in :func:`folded_hum`.
FOLD_BINS = 64

#: Detection bandwidth in multiples of the stick-slip frequency, at least
#: :data:`MIN_CUTOFF_HZ` (a slow stick-slip still slips at the contact's own, higher
#: frequencies).
CYCLE_BANDWIDTH = 20.0
MIN_CUTOFF_HZ = 1000.0
MAX_CUTOFF_SHARE = 0.15

#: Lowest resonance looked for, as a share of the sample rate (a sensor's mounting
#: resonance lies in the kHz; below, a spectral bump is more likely the groan's own).
MIN_RESONANCE_SHARE = 0.1

#: Length (s) of the blocks :func:`folded_hum` folds.
FOLD_BLOCK_S = 0.4

#: Length (s) of the blocks hum is fitted in.
HUM_BLOCK_S = 2.0

#: Fewest quiet samples a hum fit uses.
MIN_QUIET_SAMPLES = 256

#: Bins of the running median that smooths the PSD a resonance is looked for in (wider
#: than a harmonic line of the stick-slip, narrower than a mounting resonance's bump).
RESONANCE_MEDIAN_BINS = 9

#: Smoothing cutoff as a share of the sample rate when no resonance is seen (above the
#: groan, a quarter of the anti-alias filter's band edge).
DEFAULT_CUTOFF_SHARE = 0.1

#: The wider look's smoothing cutoff, as a share of the sample rate, and its cap on the
#: detection cutoff: half the anti-alias filter's band edge (0.4 fs, 12 dB down there),
#: for slips a few samples long that the default smoothing flattens.
WIDE_CUTOFF_SHARE = 0.2


@dataclass(frozen=True)
class Conditioned:
    """What :func:`condition` found in a detection signal, and how to take it out.

    Attributes
    ----------
    hum : ndarray
        The fitted hum on the signal's samples (unit of the signal).
    hum_hz : tuple of float
        Frequencies of the hum tones (Hz).
    lowpass_hz : float
        Cutoff of the zero-phase detection low-pass (Hz).
    resonance_hz : float or None
        Sensor resonance seen in the spectrum (Hz).
    noise_gain : float
        RMS of white noise after the low-pass over its RMS before.
    """

    hum: np.ndarray
    hum_hz: tuple[float, ...]
    lowpass_hz: float
    resonance_hz: float | None
    noise_gain: float

    def filter(self, x: np.ndarray, fs: float) -> np.ndarray:
        """``x`` (on the same samples) without the hum, low-passed."""
        return lowpass(np.asarray(x, dtype=np.float64) - self.hum, fs, self.lowpass_hz)


def _tone(x: np.ndarray, c: np.ndarray, s: np.ndarray) -> tuple[float, float]:
    """Least-squares ``(a, b)`` of ``a c + b s`` fitted to ``x``, with ``c`` and ``s`` the
    cosine and sine of the tone on the samples of ``x``."""
    cc, cs, ss = float(np.sum(c * c)), float(np.sum(c * s)), float(np.sum(s * s))
    xc, xs = float(np.sum(x * c)), float(np.sum(x * s))
    det = cc * ss - cs * cs
    if det <= 0:
        return 0.0, 0.0
    return (ss * xc - cs * xs) / det, (cc * xs - cs * xc) / det


def _eroded(quiet: np.ndarray) -> np.ndarray:
    """``quiet`` without the outer fifth (and 3 samples) of each run: off the transitions."""
    bounds = runs(quiet)
    margin = 3 + (bounds[:, 1] - bounds[:, 0]) // 5
    inner = np.column_stack([bounds[:, 0] + margin, bounds[:, 1] - margin])
    return mask_from_runs(inner[inner[:, 1] > inner[:, 0]], quiet.size)


def _is_groan_line(f0: float, cycle_hz: float | None, width: float) -> bool:
    """Whether ``f0`` lies within ``width`` (Hz) of a harmonic of the stick-slip."""
    if not cycle_hz:
        return False
    order = max(1, round(f0 / cycle_hz))
    return abs(order * cycle_hz - f0) <= width


def _mains_frequency(xq: np.ndarray, t: np.ndarray, mains: float, fs: float,
                     clock_tolerance: float, cycle_hz: float | None) -> float:
    """Mains frequency (Hz) near ``mains`` maximising the summed power of its fundamental
    and third harmonic in the quiet samples (a clock error scales all harmonics alike);
    harmonics on a groan line are left out (the stick phases sample the signal at the
    stick-slip rate, and its residues alias onto them); ``mains`` if none is left."""
    chunk = max(1, round(HUM_CHUNK_S * fs))
    key = np.arange(t.size) // chunk
    t_chunk = np.bincount(key, t) / np.bincount(key)
    span = max(float(t[-1] - t[0]), 1.0 / fs)
    orders = [k for k in (1, 3) if k * mains <= 0.45 * fs
              and not _is_groan_line(k * mains, cycle_hz, 2.0 / span)]
    if not orders:
        return mains
    step = 0.05 / (span * HUM_HARMONICS * mains)  # a 7th harmonic within 0.05 / span Hz
    grid = np.arange(-clock_tolerance, clock_tolerance + step, step)
    power = np.zeros(grid.size)
    turn = np.exp(-2j * np.pi * mains * t)
    for k in orders:
        z = xq * turn**k
        sums = np.bincount(key, z.real) + 1j * np.bincount(key, z.imag)
        phase = np.exp(-2j * np.pi * k * mains * np.outer(grid, t_chunk))
        power += np.abs(phase @ sums) ** 2
    return mains * (1.0 + float(grid[int(np.argmax(power))]))


def hum_tones(x: np.ndarray, fs: float, quiet: np.ndarray, sigma: float, *,
              cycle_hz: float | None = None,
              clock_tolerance: float = HUM_CLOCK_TOLERANCE) -> tuple[tuple, ...]:
    """Mains-hum tones of ``x``, fitted on its quiet (stick) samples only.

    In stick the contact's relative acceleration is zero, so whatever periodic signal
    the stick samples hold at a multiple of the mains frequency is hum; fitting there
    leaves the groan's own harmonics untouched, however close to a mains multiple. A
    tone counts when its amplitude stands :data:`HUM_SIGMAS` standard errors above zero
    and above :data:`HUM_MIN_SIGMA` noise sigmas, and the two halves of the quiet
    samples agree on it (a stationary tone, not leakage of the motion).

    Parameters
    ----------
    x : ndarray
        Samples (offset removed).
    fs : float
        Sample rate (Hz).
    quiet : ndarray of bool
        Samples in stick (or otherwise free of the contact's motion).
    sigma : float
        Noise sigma of ``x`` (same unit).
    cycle_hz : float, optional
        Stick-slip frequency: mains multiples on one of its harmonics do not set the
        mains frequency.
    clock_tolerance : float
        Relative clock error searched around each nominal frequency.

    Returns
    -------
    tuple of (f_hz, a, b)
        Tones ``a cos(2 pi f t) + b sin(2 pi f t)`` (``t`` from the first sample).
    """
    return tuple(line[:3] for line in _hum_fit(x, fs, quiet, sigma, cycle_hz=cycle_hz,
                                               clock_tolerance=clock_tolerance))


def _hum_fit(x: np.ndarray, fs: float, quiet: np.ndarray, sigma: float, *,
             cycle_hz: float | None, clock_tolerance: float) -> list[tuple]:
    """The tones of :func:`hum_tones` as ``(f_hz, a, b, mains_hz, order)``."""
    x = np.asarray(x, dtype=np.float64)
    idx = np.flatnonzero(_eroded(np.asarray(quiet, dtype=bool)))
    if idx.size < MIN_QUIET_SAMPLES:
        return []
    t = idx / fs
    xq = x[idx] - np.mean(x[idx])
    error = sigma * np.sqrt(2.0 / idx.size)  # standard error of a fitted amplitude
    half = idx.size // 2
    found = []
    for mains in MAINS_HZ:
        f_mains = _mains_frequency(xq, t, mains, fs, clock_tolerance, cycle_hz)
        base = np.exp(2j * np.pi * f_mains * t)
        phasor = np.ones_like(base)
        for k in range(1, HUM_HARMONICS + 1):
            f0 = k * f_mains
            if f0 > 0.45 * fs:
                break
            phasor *= base  # exp(2 pi i k f t): the k-th harmonic, without a cos per tone
            c, s = phasor.real.copy(), phasor.imag.copy()
            a, b = _tone(xq, c, s)
            amp = np.hypot(a, b)
            if amp < max(HUM_SIGMAS * error, HUM_MIN_SIGMA * sigma):
                continue
            a1, b1 = _tone(xq[:half], c[:half], s[:half])
            a2, b2 = _tone(xq[half:], c[half:], s[half:])
            if np.hypot(a1 - a2, b1 - b2) > 0.5 * amp:
                continue
            if all(abs(f0 - g[0]) > 1.0 for g in found):
                found.append((float(f0), a, b, f_mains, k))
    span = max(float(t[-1] - t[0]), 1.0 / fs)
    return _without_gating_ghosts(found, cycle_hz, 2.0 / span)


def _without_gating_ghosts(tones: list[tuple], cycle_hz: float | None,
                           width: float) -> list[tuple]:
    """``tones`` (``(f_hz, a, b, mains_hz, order)``) without those a stronger tone of the
    other mains frequency puts there on samples gated at the stick-slip rate
    ``cycle_hz``: within ``width`` (Hz) of ``g + k cycle_hz`` (``k != 0``) for a
    stronger tone at ``g``.

    The quiet samples repeat at the stick-slip rate, so a tone at ``g`` fitted on them
    leaks into every ``g + k cycle_hz`` (a 50 Hz hum gated at 35 Hz shows at 120 Hz, a
    60 Hz multiple); a weaker tone there cannot be told from that leakage, and
    subtracting it would write a tone of its own into the stick phases. A recording
    has one mains frequency, so only the other family's tones are dropped: a harmonic
    of the same mains (150 Hz beside 50 Hz gated at 100 Hz) is hum in its own right.
    """
    if not cycle_hz or len(tones) < 2:
        return list(tones)
    kept: list[tuple] = []
    for tone in sorted(tones, key=lambda line: -np.hypot(line[1], line[2])):
        ghost = any(g[3] != tone[3]
                    and abs(order := round((tone[0] - g[0]) / cycle_hz)) >= 1
                    and abs(tone[0] - g[0] - order * cycle_hz) <= width for g in kept)
        if not ghost:
            kept.append(tone)
    return sorted(kept)


def remove_hum(x: np.ndarray, fs: float, quiet: np.ndarray, sigma: float, *,
               cycle_hz: float | None = None) -> tuple[np.ndarray, tuple[float, ...]]:
    """``x`` minus its hum, fitted by :func:`hum_tones` in blocks of :data:`HUM_BLOCK_S`
    (mains frequency and phase wander over minutes); also the frequencies removed (Hz,
    those of the first block that had them)."""
    x = np.asarray(x, dtype=np.float64)
    out = x.copy()
    block = max(MIN_QUIET_SAMPLES, round(HUM_BLOCK_S * fs))
    found: list[float] = []
    for lo in range(0, x.size, block):
        hi = min(x.size, lo + block)
        if hi - lo < block // 2 and lo > 0:  # a short tail joins the previous block
            continue
        if x.size - hi < block // 2:
            hi = x.size
        lines = _hum_fit(x[lo:hi], fs, quiet[lo:hi], sigma, cycle_hz=cycle_hz,
                         clock_tolerance=HUM_CLOCK_TOLERANCE)
        out[lo:hi] -= _tones(lines, np.arange(hi - lo) / fs)
        for f0, *_ in lines:
            if all(abs(f0 - g) > 1.0 for g in found):
                found.append(round(f0, 3))
        if hi == x.size:
            break
    return out, tuple(sorted(found))


def _tones(lines: list[tuple], t: np.ndarray) -> np.ndarray:
    """Sum of the tones ``a cos(2 pi f t) + b sin(2 pi f t)`` of :func:`_hum_fit`'s lines,
    each harmonic from the powers of its mains fundamental's phasor."""
    total = np.zeros(t.size)
    for mains in sorted({line[3] for line in lines}):
        orders = {line[4]: line for line in lines if line[3] == mains}
        base = np.exp(2j * np.pi * mains * t)
        phasor = np.ones_like(base)
        for k in range(1, max(orders) + 1):
            phasor *= base
            if k in orders:
                _, a, b, _, _ = orders[k]
                total += a * phasor.real + b * phasor.imag
    return total


def folded_hum(x: np.ndarray, fs: float) -> np.ndarray:
    """A first estimate of the hum: ``x`` folded at each mains period, the median of each
    phase bin over the periods of a block of :data:`FOLD_BLOCK_S` (short enough for a
    clock error of 0.1 % to shift the phase by 2 % of a period at most).

    The stick-slip is not locked to the mains, so across periods its contributions to a
    phase bin scatter while the hum stays; the median keeps the hum (and the stick
    phases' zero) as long as the pad sticks in most periods' bin, and is a start for
    :func:`remove_hum` otherwise.
    """
    x = np.asarray(x, dtype=np.float64)
    hum = np.zeros_like(x)
    block = max(MIN_QUIET_SAMPLES, round(FOLD_BLOCK_S * fs))
    starts = np.arange(0, x.size, block)
    starts = starts[(starts == 0) | (x.size - starts >= block)]  # a short tail joins
    sizes = np.diff(np.append(starts, x.size))
    which = np.repeat(np.arange(starts.size), sizes)  # block of each sample
    t = (np.arange(x.size) - starts[which]) / fs
    for mains in MAINS_HZ:
        if fs < 8 * mains:
            continue
        cycles = (t * mains % 1.0) * FOLD_BINS
        label = which * FOLD_BINS + np.floor(cycles).astype(np.int64)
        small = label.astype(np.uint16) if starts.size * FOLD_BINS < 2**16 else label
        order = np.argsort(small, kind="stable")  # a radix sort for 16-bit labels
        edges = np.searchsorted(label[order], np.arange(starts.size * FOLD_BINS + 1))
        medians = run_medians((x - hum)[order], np.column_stack([edges[:-1], edges[1:]]))
        medians = np.nan_to_num(medians).reshape(starts.size, FOLD_BINS)
        for k, (lo, n) in enumerate(zip(starts, sizes, strict=True)):
            profile = np.interp(cycles[lo:lo + n] - 0.5, np.arange(FOLD_BINS), medians[k],
                                period=FOLD_BINS)  # linear between bin centres
            hum[lo:lo + n] += profile - np.median(medians[k])
    return hum


def resonance_hz(x: np.ndarray, fs: float, *, f_min: float) -> float | None:
    """The sensor's mounting resonance: the highest local maximum of the smoothed PSD
    above ``f_min`` (Hz) standing 6 dB over the PSD at 0.6 times its frequency and over
    the PSD near fs/2; ``None`` if there is none.

    The PSD is smoothed by a running median over :data:`RESONANCE_MEDIAN_BINS` bins: a
    mounting resonance is a broad bump, while a harmonic line of the stick-slip (a few
    bins wide) would otherwise pass for one and pull the detection smoothing down to a
    few times the stick-slip frequency, blurring every stick edge.
    """
    nperseg = int(min(x.size, 2 ** int(np.ceil(np.log2(max(fs / 50.0, 64))))))
    f, S = welch_psd(np.asarray(x, dtype=np.float64) - np.median(x), fs, nperseg=nperseg)
    S = ndimage.median_filter(S, size=RESONANCE_MEDIAN_BINS, mode="nearest")
    band = np.flatnonzero((f >= f_min) & (f <= 0.45 * fs))
    if band.size < 5:
        return None
    k = int(band[np.argmax(S[band])])
    if k == band[0] or k == band[-1]:
        return None
    below = float(np.interp(0.6 * f[k], f, S))
    edge = float(np.median(S[f >= 0.45 * fs])) if np.any(f >= 0.45 * fs) else 0.0
    if S[k] >= 4.0 * below and S[k] >= 4.0 * edge:
        return float(f[k])
    return None


def smoothing_cutoff(fs: float, resonance: float | None,
                     cycle_hz: float | None = None, *, wide: bool = False) -> float:
    """Cutoff (Hz, -3 dB) of the detection smoothing: a quarter of the resonance (48 dB
    down there); with a known stick-slip frequency :data:`CYCLE_BANDWIDTH` times it, not
    below :data:`MIN_CUTOFF_HZ` nor above :data:`MAX_CUTOFF_SHARE` of the sample rate (the
    noise falls with the bandwidth; edges stay on the jumps), else
    :data:`DEFAULT_CUTOFF_SHARE` of the sample rate. ``wide``: the look for slips of a few
    samples, :data:`WIDE_CUTOFF_SHARE` of the sample rate in place of both shares."""
    top = WIDE_CUTOFF_SHARE if wide else MAX_CUTOFF_SHARE
    cutoff = (WIDE_CUTOFF_SHARE if wide else DEFAULT_CUTOFF_SHARE) * fs
    if cycle_hz:
        cutoff = min(max(CYCLE_BANDWIDTH * cycle_hz, MIN_CUTOFF_HZ), top * fs)
    if resonance:
        cutoff = min(cutoff, 0.25 * resonance)
    return cutoff


def kernel_width(fs: float, cutoff: float) -> float:
    """Sigma (samples) of :func:`lowpass`'s Gaussian kernel, -3 dB at ``cutoff`` (Hz)."""
    return float(np.sqrt(np.log(2.0) / 2.0) / (np.pi * cutoff) * fs)


def lowpass(x: np.ndarray, fs: float, cutoff: float) -> np.ndarray:
    """Zero-phase Gaussian smoothing, -3 dB at ``cutoff`` (Hz).

    A Gaussian's step response rises monotonically (no overshoot, no ringing), so the
    stick phases next to a jump stay quiet, and its half-way point stays on the jump.
    """
    width = kernel_width(fs, cutoff)
    return ndimage.gaussian_filter1d(np.asarray(x, dtype=np.float64), width, mode="nearest")


#: Length of the windows :func:`quiet_noise_sigma` measures local RMS in, in kernel
#: sigmas of the smoothing, and the share of the quietest windows it reads.
QUIET_WINDOW_WIDTHS = 6.0
QUIET_SHARE = 0.1


def _quiet_level(y: np.ndarray, fs: float, cutoff: float) -> float:
    """The :data:`QUIET_SHARE` quantile of the RMS of ``y`` over consecutive windows of
    :data:`QUIET_WINDOW_WIDTHS` kernel sigmas of :func:`lowpass` at ``cutoff``."""
    width = kernel_width(fs, cutoff)
    window = max(8, round(QUIET_WINDOW_WIDTHS * width))
    n = y.size // window
    if n < 10:
        return float("inf")
    rms = np.sqrt(np.mean(y[:n * window].reshape(n, window) ** 2, axis=1))
    return float(np.quantile(rms, QUIET_SHARE))


@lru_cache(maxsize=64)
def _quiet_level_of_white_noise(fs: float, cutoff: float) -> float:
    """:func:`_quiet_level` of unit white noise after :func:`lowpass` (a fixed seed)."""
    noise = lowpass(np.random.default_rng(0).standard_normal(2**16), fs, cutoff)
    return _quiet_level(noise, fs, cutoff) / float(np.std(noise))


def quiet_noise_sigma(y: np.ndarray, fs: float, cutoff: float) -> float:
    """Noise sigma of a signal ``y`` smoothed by :func:`lowpass` at ``cutoff`` (Hz), read in
    its quietest stretches: the low decile of its local RMS, scaled by what that decile
    is for white noise through the same smoothing.

    The second differences a white-noise sigma is usually taken from also take in what
    the smoothing removes: at a few samples per slip, the anti-alias filter's ringing
    near 0.4 fs fills every stick phase (16.3 m/s^2 from second differences against the
    noise's 1.15 m/s^2 on a 5 kHz field IMU recording of 189 Hz stick-slip). The quiet
    stretches of the smoothed signal are stick phases or plain noise.
    """
    return _quiet_level(np.asarray(y, dtype=np.float64), fs, cutoff) \
        / _quiet_level_of_white_noise(float(fs), float(cutoff))


def noise_gain(fs: float, cutoff: float) -> float:
    """RMS of white noise after :func:`lowpass` over its RMS before."""
    n = max(256, 16 * round(fs / cutoff))
    impulse = np.zeros(2 * n + 1)
    impulse[n] = 1.0
    return float(np.sqrt(np.sum(lowpass(impulse, fs, cutoff) ** 2)))


def condition(x: np.ndarray, fs: float, *, quiet: np.ndarray, sigma: float,
              cycle_hz: float | None = None,
              breakaway_hz: float | None = None, wide: bool = False) -> Conditioned:
    """Hum fitted on the quiet samples, sensor resonance and detection cutoff.

    Parameters
    ----------
    x : ndarray
        Detection signal (e.g. relative acceleration, offsets removed).
    fs : float
        Sample rate (Hz).
    quiet : ndarray of bool
        Samples believed in stick (a first look).
    sigma : float
        White-noise sigma of ``x``.
    cycle_hz : float, optional
        Repeat frequency of the stick-slip pattern if known: its harmonics are the
        groan's lines the hum search leaves alone.
    breakaway_hz : float, optional
        Rate of breakaways (default ``cycle_hz``); higher than ``cycle_hz`` in a
        multi-slip cycle (several slips per pattern). A resonance is looked for above
        10 times it (and above 1 kHz and 0.1 fs), and it bounds the smoothing cutoff:
        the detection bandwidth follows the fastest cycle, whose short stick phases a
        narrower smoothing would blur away.
    wide : bool
        The cutoff of the wider look (:func:`smoothing_cutoff`).
    """
    x = np.asarray(x, dtype=np.float64)
    clean, hum_hz = remove_hum(x, fs, quiet, sigma, cycle_hz=cycle_hz)
    fastest = breakaway_hz or cycle_hz
    f_min = max(1000.0, MIN_RESONANCE_SHARE * fs, 10.0 * (fastest or 0.0))
    res = resonance_hz(clean, fs, f_min=f_min) if f_min < 0.4 * fs else None
    cutoff = smoothing_cutoff(fs, res, fastest, wide=wide)
    return Conditioned(hum=x - clean, hum_hz=hum_hz, lowpass_hz=cutoff, resonance_hz=res,
                       noise_gain=noise_gain(fs, cutoff))
