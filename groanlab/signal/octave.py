"""Fractional-octave bands (IEC 61260-1, base 10) and band levels of a PSD.

Band ``x`` of a 1/b-octave filter bank has the exact mid-band frequency
``f_m = 1000 Hz · G^(x/b)`` (``G = 10^(3/10)``, b odd) or ``1000 Hz · G^((2x+1)/(2b))``
(b even), and the edges ``f_1,2 = f_m · G^(∓1/(2b))`` (IEC 61260-1:2014, eqs. 2-5).
The band level is the PSD integrated over the band's bins.
"""

from __future__ import annotations

import math

import numpy as np

from groanlab.errors import GroanlabError

#: Octave frequency ratio of the base-10 system, IEC 61260-1.
OCTAVE_RATIO = 10.0 ** (3.0 / 10.0)
#: Reference frequency of the band numbering (Hz).
REFERENCE_HZ = 1000.0


def band_edges(f_lo: float, f_hi: float, *, fraction: int = 3
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every 1/``fraction``-octave band whose mid-band frequency lies in ``f_lo..f_hi``.

    Parameters
    ----------
    f_lo, f_hi : float
        Range of mid-band frequencies (Hz), ``0 < f_lo < f_hi``.
    fraction : int
        ``b`` of a 1/b-octave bank (3: third octaves).

    Returns
    -------
    centres, lower, upper : ndarray
        Exact mid-band frequencies and band edges (Hz), ascending.
    """
    if not (0 < f_lo < f_hi and math.isfinite(f_hi)) or fraction < 1:
        raise GroanlabError(f"octave bands need 0 < f_lo < f_hi and fraction >= 1, got "
                            f"{f_lo:g}, {f_hi:g}, {fraction}")
    b = int(fraction)
    offset = 0.0 if b % 2 else 0.5

    def index(f: float) -> float:
        return b * math.log(f / REFERENCE_HZ, OCTAVE_RATIO) - offset

    x = np.arange(math.ceil(index(f_lo) - 1e-9), math.floor(index(f_hi) + 1e-9) + 1)
    centres = REFERENCE_HZ * OCTAVE_RATIO ** ((x + offset) / b)
    half = OCTAVE_RATIO ** (1.0 / (2 * b))
    return centres, centres / half, centres * half


def band_powers(f: np.ndarray, S: np.ndarray, lower: np.ndarray, upper: np.ndarray, *,
                keep: np.ndarray | None = None) -> np.ndarray:
    """Power in each band: ``sum S(f_k) Δf`` over the bins ``lower <= f_k < upper``.

    Parameters
    ----------
    f, S : ndarray
        Uniform frequency grid (Hz) and a PSD on it (U²/Hz).
    lower, upper : ndarray
        Band edges (Hz).
    keep : ndarray of bool, optional
        Bins to use (e.g. without hum lines); the band's power is scaled up by the
        share of its bins left out, so a band keeps its level when a line is cut out.

    Returns
    -------
    ndarray
        Band powers (U²); NaN for a band without any kept bin.
    """
    f, S = np.asarray(f, dtype=float), np.asarray(S, dtype=float)
    if f.size < 2 or f.shape != S.shape:
        raise GroanlabError("band powers need a PSD of at least 2 bins on its grid")
    df = float(f[1] - f[0])
    use = np.ones(f.size, bool) if keep is None else np.asarray(keep, bool)
    out = np.full(len(lower), np.nan)
    for i, (lo, hi) in enumerate(zip(lower, upper, strict=True)):
        inside = (f >= lo) & (f < hi)
        kept = inside & use
        if kept.any():
            out[i] = float(np.sum(S[kept]) * df * inside.sum() / kept.sum())
    return out
