"""Edge widths, ramp feet and placed edges of groanlab.signal.edges against closed forms.

A slip's acceleration ``a = J cos(pi t / P)`` jumps to ``J`` at breakaway and from
``-J`` to zero at the stick onset (Coulomb); with a ramp, ``a`` grows linearly from zero
over ``L`` samples first (a law continuous at zero slip speed). Smoothed by a Gaussian of
``SIGMA`` samples, a step's 90-10 % fall takes ``2 z_0.9 SIGMA`` samples (``z_0.9`` the
standard normal's 90 % quantile), and a ramp much longer than ``SIGMA`` stays a line.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.ndimage import gaussian_filter1d
from scipy.stats import norm

from groanlab.signal.edges import (
    MIN_EDGES,
    breakaways_ramp,
    edge_widths,
    place_edges,
    ramp_foot,
)

SIGMA = 3.0         # samples, the Gaussian smoothing
STICK = 300         # samples per stick phase
SLIP = 2000         # samples per slip (P)
RAMP = 40           # samples of a ramping breakaway's rise (L)
JUMP = 5.0          # m/s^2
REACH, RISE = 20, 80  # samples


def _record(phases: int, ramp: int | None):
    """|a| of ``phases`` stick phases between slips, smoothed, and the true edges."""
    slip_t = np.arange(SLIP)
    slip = JUMP * np.cos(np.pi * slip_t / SLIP)
    if ramp:
        slip = slip * np.minimum(slip_t / ramp, 1.0)
    parts, starts, ends, pos = [slip], [], [], SLIP
    for _ in range(phases):
        parts += [np.zeros(STICK), slip]
        starts.append(pos)
        ends.append(pos + STICK)
        pos += STICK + SLIP
    a = gaussian_filter1d(np.concatenate(parts), SIGMA, mode="nearest")
    return np.abs(a), np.asarray(starts), np.asarray(ends)


def test_ramp_foot_of_a_line_is_where_it_leaves_zero():
    mag = np.zeros(200)
    foot, slope = 100.3, 0.05  # samples, m/s^2 per sample
    i = np.arange(200)
    mag[i > foot] = slope * (i[i > foot] - foot)
    peak = 180
    assert ramp_foot(mag, 50, peak, float(mag[peak])) == pytest.approx(foot, abs=1e-9)


def test_a_jump_falls_and_rises_through_the_smoothing_step_response():
    mag, starts, ends = _record(4, ramp=None)
    falls, rises = edge_widths(mag, starts, ends, reach=REACH, rise=RISE, jump_level=1.0)
    width = 2 * norm.ppf(0.9) * SIGMA  # 7.69 samples
    assert falls.size == rises.size == 4
    assert np.allclose(falls, width, rtol=0.02) and np.allclose(rises, width, rtol=0.02)
    assert breakaways_ramp(mag, starts, ends, reach=REACH, rise=RISE, jump_level=1.0) is False


def test_a_ramp_rises_over_its_own_length():
    mag, starts, ends = _record(4, ramp=RAMP)
    falls, rises = edge_widths(mag, starts, ends, reach=REACH, rise=RISE, jump_level=1.0)
    assert np.allclose(falls, 2 * norm.ppf(0.9) * SIGMA, rtol=0.02)  # onsets still jump
    assert np.allclose(rises, 0.8 * RAMP, rtol=0.02)  # 10 to 90 % of a line
    assert breakaways_ramp(mag, starts, ends, reach=REACH, rise=RISE, jump_level=1.0) is True


def test_too_few_edges_leave_the_law_undecided():
    mag, starts, ends = _record(MIN_EDGES - 1, ramp=RAMP)
    assert breakaways_ramp(mag, starts, ends, reach=REACH, rise=RISE, jump_level=1.0) is None


@pytest.mark.parametrize("ramp", [None, RAMP])
def test_placed_edges_are_the_true_ones(ramp):
    mag, starts, ends = _record(4, ramp=ramp)
    decided_starts = starts + 6.0  # a decision smoothing's late onsets and early breakaways
    decided_ends = ends - 6.0
    t_starts, t_ends = place_edges(mag, starts, ends, decided_starts, decided_ends,
                                   reach=REACH, rise=RISE, jump_level=1.0, ramp=bool(ramp))
    # a step between samples k - 1 and k is at k - 0.5; a ramp leaves zero at sample
    # ``end``, its foot read 0.16 samples early (the smoothed corner lifts the 10 % point:
    # s (x Phi(x / SIGMA) + SIGMA phi(x / SIGMA)) = 0.1 JUMP at x = 3.87, not 4)
    assert np.allclose(t_starts, starts - 0.5, atol=0.01)
    truth, tol = (ends - 0.5, 0.01) if ramp is None else (ends - 0.16, 0.03)
    assert np.allclose(t_ends, truth, atol=tol)
