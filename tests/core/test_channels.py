"""Channel mapping with calibration: sensitivity, g, sign, triaxial projection."""

from __future__ import annotations

import numpy as np
import pytest

from groanlab._util.units import STANDARD_GRAVITY, to_si
from groanlab.errors import GroanlabError
from groanlab.io.channels import Channel, apply_mapping
from groanlab.recording import Recording, Signal


def rec_of(**cols):
    return Recording([Signal(k, v, fs=100.0, unit=u) for k, (v, u) in cols.items()])


def test_sensitivity_mv_per_g_to_si():
    rec = rec_of(ax=(np.array([100.0, -50.0]), "mV"))
    out = apply_mapping(rec, {"pad_accel": {"source": "ax", "sensitivity": 100.0}})
    sig = out.by_role("pad_accel")
    np.testing.assert_allclose(sig.values, [STANDARD_GRAVITY, -STANDARD_GRAVITY / 2])
    assert sig.unit == "m/s^2" and "100 mV/g" in sig.meta["calibration"]


def test_volts_with_mv_sensitivity_and_sign():
    rec = rec_of(ax=(np.array([0.1]), "V"))
    sig = Channel("disc_accel", "ax", sensitivity=10.0, sign=-1).apply(rec)
    np.testing.assert_allclose(sig.values, [-10 * STANDARD_GRAVITY])


def test_unit_g_and_factor():
    rec = rec_of(a=(np.array([1.0]), ""), b=(np.array([2.0]), ""))
    out = apply_mapping(rec, {"pad_accel": {"source": "a", "unit": "g"},
                              "friction_force": {"source": "b", "factor": 1000.0}})
    np.testing.assert_allclose(out.by_role("pad_accel").values, [STANDARD_GRAVITY])
    np.testing.assert_allclose(out.by_role("friction_force").values, [2000.0])
    assert out.by_role("friction_force").unit == "N"


def test_triaxial_projection_onto_tangential_axis():
    rec = rec_of(x=(np.array([1.0, 0.0]), "m/s^2"), y=(np.array([0.0, 1.0]), "m/s^2"),
                 z=(np.array([5.0, 5.0]), "m/s^2"))
    sig = Channel("pad_accel", ("x", "y", "z"), axis=(1.0, 1.0, 0.0)).apply(rec)
    np.testing.assert_allclose(sig.values, [2 ** -0.5, 2 ** -0.5])
    assert sig.name == "pad_accel"


@pytest.mark.parametrize("kwargs,msg", [
    ({"role": "nonsense", "source": "a"}, "unknown role"),
    ({"role": "pad_accel", "source": "a", "sensitivity": -1}, "sensitivity must be > 0"),
    ({"role": "pad_accel", "source": "a", "sign": 2}, "sign"),
    ({"role": "pad_accel", "source": ("a", "b", "c")}, "axis"),
    ({"role": "pad_accel", "source": "a", "sensitivity": 1, "sensitivity_unit": "furlong"},
     "sensitivity unit"),
])
def test_bad_channel_specs(kwargs, msg):
    with pytest.raises(GroanlabError, match=msg):
        Channel(**kwargs)


def test_unknown_key_in_table():
    with pytest.raises(GroanlabError, match="unknown key"):
        Channel.from_dict("pad_accel", {"source": "a", "sensitivty": 3})


def test_units_to_si():
    v, u = to_si(np.array([1.0]), "mm/s")
    assert u == "m/s" and v[0] == pytest.approx(1e-3)
    v, u = to_si(np.array([1.0]), "m/s²")
    assert u == "m/s^2"
    v, u = to_si(np.array([60.0]), "rpm")
    assert u == "rad/s" and v[0] == pytest.approx(2 * np.pi)


@pytest.mark.parametrize(("header", "mapped", "factor"), [
    ("g", "g", STANDARD_GRAVITY),             # the reader converted g already: once, not twice
    ("m/s^2", "g", STANDARD_GRAVITY),         # the mapping corrects a wrong header
    ("mg", "g", STANDARD_GRAVITY),            # the written numbers are g, whatever the header
    ("g", "m/s^2", 1.0),
])
def test_a_mapping_unit_applies_once_to_the_numbers_as_written(tmp_path, header, mapped, factor):
    import groanlab

    path = tmp_path / "acc.csv"
    path.write_text(f"t [s],Pad [{header}]\n" + "".join(f"{k * 1e-3},{k % 7 - 3}\n"
                                                         for k in range(200)))
    rec = groanlab.read(path, channels={"pad_accel": {"source": "Pad", "unit": mapped}})
    written = np.array([k % 7 - 3 for k in range(200)], dtype=float)
    np.testing.assert_allclose(rec.by_role("pad_accel").values, written * factor, rtol=1e-12)
    assert rec.by_role("pad_accel").unit == "m/s^2"
