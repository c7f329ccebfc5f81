"""Parameter studies against the student project's trends (caliper-disc-2dof)."""

from __future__ import annotations

import numpy as np
import scipy.stats

from groanlab.dynamics.study import parameter_study
from groanlab.models import preset


def test_stick_slip_frequency_rises_with_k1():
    # Student project: "stick-slip frequency displays an almost linear increase with k1".
    values = np.linspace(5000, 40000, 8)
    study = parameter_study(preset("caliper-disc-2dof"), "k1", values, duration=100.0,
                            transient=60.0, workers=2, progress=None)
    frequency = study.column("stick_slip_frequency_hz")
    assert np.all(np.isfinite(frequency))
    rho, _ = scipy.stats.spearmanr(values, frequency)
    assert rho > 0.9  # rising; measured 0.93: one outlier at k1 = 20000 N/m (0.47 Hz)
    assert frequency[-1] > 5 * frequency[0]
    slope, _, r, *_ = scipy.stats.linregress(values, frequency)
    assert slope > 0 and r > 0.9


def test_stick_slip_vanishes_as_the_belt_speed_grows():
    # Student project: "as v_belt continues to increase, the stick-slip effect gradually
    # diminishes" until the motion is continuous sliding.
    values = [0.001, 0.01, 0.02, 0.05, 0.1]
    study = parameter_study(preset("caliper-disc-2dof"), "v_belt", values, duration=30.0,
                            transient=15.0, workers=2, progress=None)
    fraction = study.column("stick_fraction")
    assert [p.stick_slip for p in study.points] == [True, True, True, False, False]
    assert fraction[0] > fraction[1] > fraction[2] > 0
    assert np.isnan(fraction[3]) and np.isnan(fraction[4])  # no stick-slip: no fraction
