"""A measurement-chain model: what an accelerometer and its data acquisition make of a truth.

:func:`measure` applies a :class:`Chain` (frozen settings) to a truth acceleration
sampled at a rate above the chain's (the analogue stages run at the truth's rate, the
converter samples at the chain's), in this order:

1. **mounting resonance** (``mount_fn_hz``, ``mount_q``): the sensor as a base-excited
   second-order system, ``H(s) = wn^2 / (s^2 + (wn / Q) s + wn^2)`` (the seismic mass's
   relative motion, read as acceleration): gain 1 at DC, exactly ``Q`` at ``f_n``
   (bilinear transform prewarped at ``f_n``; :func:`mounting_resonance`);
2. **anti-alias filter** (``antialias``: ``"butter"`` or ``"ellip"``, order
   ``antialias_order``, cut-off ``antialias_fraction * fs``), causal (``sosfilt``;
   :func:`antialias`);
3. **sampling** at ``fs`` by a clock ``clock_ppm`` slow: sample k is taken at true time
   ``k (1 + ppm 1e-6) / fs`` but stamped ``k / fs``, so every frequency reads
   ``1 + ppm 1e-6`` times high (:func:`sample_with_clock`; cubic interpolation of the
   analogue signal);
4. **noise**, white plus a share ``pink_fraction`` of its power as 1/f noise, scaled to
   ``snr_db`` (band RMS of the sampled signal over the band RMS of the noise, both in
   ``snr_band_hz``, hum excluded; :func:`band_rms`) or to an absolute band RMS
   ``noise_rms_m_s2``;
5. **mains hum** at ``mains_hz`` and its harmonics (relative amplitudes
   ``hum_harmonics`` for orders 1, 2, ...), total RMS ``hum_rms_m_s2``;
6. **offset** and linear **drift** (m/s^2, m/s^2 per s);
7. **unit**: ``"m/s^2"`` or ``"g"`` (standard gravity);
8. **quantisation**: a ``bits``-bit converter over ``+-full_scale`` (in ``unit``), step
   ``2 full_scale / 2**bits`` (the span over 2^bits), values clipped to the range;
9. **time stamps** rounded to ``time_decimals`` decimals (as printed in a CSV export).

Every stage is a pure function, usable on its own. Settings are SI except
``full_scale`` (in the output unit).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

import numpy as np
from scipy.interpolate import CubicSpline
from scipy.signal import bilinear, butter, ellip, lfilter, sosfilt

from groanlab._util.units import STANDARD_GRAVITY
from groanlab.errors import ParameterError

#: Rate of the analogue stages over the converter's rate. A friction force jumps at every
#: stick onset and breakaway, so the truth's acceleration is not band-limited: point-sampled
#: at a low multiple of the converter's rate before the anti-alias filter, the jumps alias
#: into the band and each edge moves by up to one truth sample. At 8x an edge moves by at
#: most an eighth of a converter sample, as an analogue filter (which sees no samples)
#: would nearly have it.
ANALOGUE_OVERSAMPLING = 8


@dataclass(frozen=True)
class Chain:
    """Settings of a measurement chain (see the module docstring for each stage).

    Attributes
    ----------
    fs : float
        Converter sample rate (Hz).
    unit : str
        ``"m/s^2"`` or ``"g"``.
    mount_fn_hz, mount_q : float or None, float
        Mounting resonance (Hz) and its quality factor; None: no resonance.
    antialias : str or None
        ``"butter"``, ``"ellip"`` or None.
    antialias_order : int
        Filter order.
    antialias_fraction : float
        Cut-off over ``fs`` (below 0.5).
    clock_ppm : float
        Sample clock error (ppm; positive: slow clock, frequencies read high).
    snr_db : float or None
        Signal-to-noise ratio in ``snr_band_hz`` (dB).
    noise_rms_m_s2 : float or None
        Absolute noise RMS in ``snr_band_hz`` (m/s^2), instead of ``snr_db``.
    pink_fraction : float
        Share of the noise power in 1/f noise (0..1).
    snr_band_hz : tuple of float
        Band of the SNR (Hz).
    mains_hz : float
        Mains frequency (50 or 60 Hz).
    hum_rms_m_s2 : float
        RMS of the hum, all harmonics (m/s^2).
    hum_harmonics : tuple of float
        Relative amplitudes of orders 1, 2, 3, ...
    offset_m_s2, drift_m_s2_per_s : float
        Offset (m/s^2) and drift (m/s^2 per s).
    bits : int or None
        Converter resolution (16 or 24); None: no quantisation.
    full_scale : float or None
        Converter range +-full_scale, in ``unit``.
    time_decimals : int or None
        Decimals of the printed time stamps (s); None: exact.
    """

    fs: float = 25600.0
    unit: str = "m/s^2"
    mount_fn_hz: float | None = None
    mount_q: float = 10.0
    antialias: str | None = "butter"
    antialias_order: int = 8
    antialias_fraction: float = 0.4
    clock_ppm: float = 0.0
    snr_db: float | None = None
    noise_rms_m_s2: float | None = None
    pink_fraction: float = 0.0
    snr_band_hz: tuple = (10.0, 1000.0)
    mains_hz: float = 50.0
    hum_rms_m_s2: float = 0.0
    hum_harmonics: tuple = (1.0, 0.0, 0.3)
    offset_m_s2: float = 0.0
    drift_m_s2_per_s: float = 0.0
    bits: int | None = None
    full_scale: float | None = None
    time_decimals: int | None = None

    def __post_init__(self):
        if self.unit not in ("m/s^2", "g"):
            raise ParameterError(f"chain: unit must be 'm/s^2' or 'g', not {self.unit!r}")
        if self.snr_db is not None and self.noise_rms_m_s2 is not None:
            raise ParameterError("chain: give snr_db or noise_rms_m_s2, not both")
        if self.full_scale is not None and not self.full_scale > 0:
            raise ParameterError("chain: full_scale must be > 0")
        if not 0 < self.antialias_fraction < 0.5:
            raise ParameterError("chain: antialias_fraction must be in (0, 0.5)")
        if not 0 <= self.pink_fraction <= 1:
            raise ParameterError("chain: pink_fraction must be in [0, 1]")

    def to_dict(self) -> dict:
        """Settings as a JSON-ready dict (SI; ``full_scale`` in ``unit``)."""
        out = asdict(self)
        out["snr_band_hz"], out["hum_harmonics"] = list(self.snr_band_hz), \
            list(self.hum_harmonics)
        return out


@dataclass(frozen=True)
class Measured:
    """What the sensor and converter deliver.

    Attributes
    ----------
    t : ndarray
        Time stamps (s), as printed.
    values : ndarray
        Measured acceleration in ``unit``.
    unit : str
        ``"m/s^2"`` or ``"g"``.
    fs : float
        Nominal sample rate (Hz).
    clean : ndarray
        The sampled signal before noise, hum, offset and quantisation (m/s^2).
    chain : Chain
        Settings used.
    seed : int
        Seed of the noise and hum phases.
    """

    t: np.ndarray = field(repr=False)
    values: np.ndarray = field(repr=False)
    unit: str
    fs: float
    clean: np.ndarray = field(repr=False)
    chain: Chain
    seed: int

    def to_dict(self) -> dict:
        """Chain settings, seed, unit, rate and sample count (no arrays)."""
        return {"chain": self.chain.to_dict(), "seed": self.seed, "unit": self.unit,
                "fs_hz": self.fs, "samples": int(self.values.size)}


def mounting_resonance(x: np.ndarray, fs: float, fn_hz: float, q: float) -> np.ndarray:
    """Base-excited second-order response ``wn^2 / (s^2 + wn s / Q + wn^2)``, causal.

    Bilinear transform prewarped at ``fn_hz``, so the digital gain at ``fn_hz`` is exactly
    ``q`` and 1 at DC. Needs ``fn_hz < fs / 2``.
    """
    if not 0 < fn_hz < fs / 2 or not q > 0:
        raise ParameterError(f"chain: mounting resonance {fn_hz:g} Hz needs 0 < f_n < fs/2 = "
                             f"{fs / 2:g} Hz and Q > 0")
    warped = 2 * fs * np.tan(np.pi * fn_hz / fs)  # analogue frequency mapped onto fn_hz
    b, a = bilinear([warped ** 2], [1.0, warped / q, warped ** 2], fs=fs)
    return lfilter(b, a, x)


def antialias_sos(fs: float, cutoff_hz: float, order: int, kind: str) -> np.ndarray:
    """Second-order sections of the anti-alias low-pass (``butter`` or ``ellip`` 0.1 dB
    ripple, 80 dB stop band) at ``cutoff_hz`` for data at ``fs``."""
    if kind == "butter":
        return butter(order, cutoff_hz, fs=fs, output="sos")
    if kind == "ellip":
        return ellip(order, 0.1, 80.0, cutoff_hz, fs=fs, output="sos")
    raise ParameterError(f"chain: antialias must be 'butter', 'ellip' or None, not {kind!r}")


def antialias(x: np.ndarray, fs: float, cutoff_hz: float, order: int = 8,
              kind: str = "butter") -> np.ndarray:
    """Causal anti-alias low-pass of ``x`` sampled at ``fs`` (``sosfilt``)."""
    return sosfilt(antialias_sos(fs, cutoff_hz, order, kind), x)


def sample_with_clock(x: np.ndarray, fs_in: float, fs: float, ppm: float,
                      duration: float | None = None) -> np.ndarray:
    """Samples of ``x`` (at ``fs_in``) at the true times ``k (1 + ppm 1e-6) / fs``.

    Exact decimation when ``fs_in / fs`` is an integer and ``ppm`` is 0; else a cubic
    spline through ``x``. ``duration`` (s) bounds the true times (default: the record).
    """
    if fs > fs_in:
        raise ParameterError(f"chain: the truth ({fs_in:g} Hz) must be sampled at least as "
                             f"fast as the converter ({fs:g} Hz)")
    span = (x.size - 1) / fs_in if duration is None else duration
    stretch = 1.0 + ppm * 1e-6
    n = int(np.floor(span * fs / stretch + 1e-9)) + 1
    ratio = fs_in / fs
    if ppm == 0 and abs(ratio - round(ratio)) < 1e-12:
        return x[::round(ratio)][:n].copy()
    t_true = np.arange(n) * stretch / fs
    return CubicSpline(np.arange(x.size) / fs_in, x)(t_true)


def band_rms(x: np.ndarray, fs: float, band_hz) -> float:
    """RMS of the part of ``x`` in ``band_hz`` (Hz): Parseval over the FFT bins in the band."""
    spectrum = np.fft.rfft(x)
    f = np.fft.rfftfreq(x.size, 1 / fs)
    sel = (f >= band_hz[0]) & (f <= band_hz[1])
    weight = np.where((f == 0) | (f == fs / 2), 1.0, 2.0)[sel]
    return float(np.sqrt(np.sum(weight * np.abs(spectrum[sel]) ** 2)) / x.size)


def coloured_noise(n: int, fs: float, pink_fraction: float, band_hz,
                   rng: np.random.Generator) -> np.ndarray:
    """White plus 1/f Gaussian noise with band RMS 1 in ``band_hz``; ``pink_fraction`` of
    the band power is 1/f (PSD proportional to 1/f, shaped in the FFT domain)."""
    white = rng.standard_normal(n)
    f = np.fft.rfftfreq(n, 1 / fs)
    shape = np.zeros_like(f)
    shape[1:] = 1 / np.sqrt(f[1:])
    pink = np.fft.irfft(np.fft.rfft(rng.standard_normal(n)) * shape, n)
    parts = [(1 - pink_fraction, white), (pink_fraction, pink)]
    out = sum(np.sqrt(p) * s / band_rms(s, fs, band_hz) for p, s in parts if p > 0)
    return out / band_rms(out, fs, band_hz)


def hum(t: np.ndarray, mains_hz: float, rms: float, harmonics, rng: np.random.Generator
        ) -> np.ndarray:
    """Mains hum: orders 1, 2, ... of ``mains_hz`` with relative amplitudes ``harmonics``,
    random phases, total RMS ``rms`` (in the unit of the result)."""
    amps = np.asarray(harmonics, dtype=float)
    if rms == 0 or not np.any(amps):
        return np.zeros_like(t)
    amps = amps * rms / np.sqrt(np.sum(amps ** 2) / 2)
    phases = rng.uniform(0, 2 * np.pi, amps.size)
    return sum(a * np.sin(2 * np.pi * (i + 1) * mains_hz * t + p)
               for i, (a, p) in enumerate(zip(amps, phases, strict=True)) if a)


def quantise(x: np.ndarray, bits: int, full_scale: float) -> np.ndarray:
    """A ``bits``-bit converter over ``+-full_scale``: step ``2 full_scale / 2**bits``, codes
    ``-2**(bits-1) .. 2**(bits-1) - 1`` (values beyond are clipped)."""
    step = 2 * full_scale / 2 ** bits
    codes = np.clip(np.round(x / step), -(2 ** (bits - 1)), 2 ** (bits - 1) - 1)
    return codes * step


def stamp(n: int, fs: float, decimals: int | None) -> np.ndarray:
    """Time stamps ``k / fs`` (s) rounded to ``decimals`` decimals (None: exact)."""
    t = np.arange(n) / fs
    return t if decimals is None else np.round(t, decimals)


def measure(truth: np.ndarray, fs_truth: float, chain: Chain, *, seed: int = 0) -> Measured:
    """What ``chain`` makes of the acceleration ``truth`` (m/s^2) sampled at ``fs_truth``.

    Parameters
    ----------
    truth : ndarray
        True acceleration (m/s^2), uniformly sampled from t = 0.
    fs_truth : float
        Its sample rate (Hz): at least ``chain.fs``, and above twice the mounting resonance.
    chain : Chain
        Settings.
    seed : int
        Seed of the noise and the hum phases (deterministic output).

    Returns
    -------
    Measured
    """
    if chain.bits is not None and chain.full_scale is None:
        raise ParameterError("chain: bits needs a full_scale (the converter's range)")
    rng = np.random.default_rng(seed)
    x = np.asarray(truth, dtype=float)
    if chain.mount_fn_hz is not None:
        x = mounting_resonance(x, fs_truth, chain.mount_fn_hz, chain.mount_q)
    if chain.antialias is not None:
        x = antialias(x, fs_truth, chain.antialias_fraction * chain.fs, chain.antialias_order,
                      chain.antialias)
    clean = sample_with_clock(x, fs_truth, chain.fs, chain.clock_ppm)
    t = np.arange(clean.size) / chain.fs
    y = clean.copy()
    level = chain.noise_rms_m_s2
    if chain.snr_db is not None:
        level = band_rms(clean, chain.fs, chain.snr_band_hz) / 10 ** (chain.snr_db / 20)
    if level:
        y += level * coloured_noise(y.size, chain.fs, chain.pink_fraction, chain.snr_band_hz,
                                    rng)
    y += hum(t, chain.mains_hz, chain.hum_rms_m_s2, chain.hum_harmonics, rng)
    y += chain.offset_m_s2 + chain.drift_m_s2_per_s * t
    if chain.unit == "g":
        y = y / STANDARD_GRAVITY
    if chain.bits is not None and chain.full_scale is not None:  # both or neither: above
        y = quantise(y, chain.bits, chain.full_scale)
    return Measured(t=stamp(y.size, chain.fs, chain.time_decimals), values=y, unit=chain.unit,
                    fs=chain.fs, clean=clean, chain=chain, seed=seed)
