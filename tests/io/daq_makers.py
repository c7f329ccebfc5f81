"""Files of a Recording written by the formats' own libraries (not by groanlab).

Each maker takes a Recording of uniformly sampled channels (one rate, start 0) and
writes it with the tool an NVH lab would use: npTDMS, asammdf, pyuff, scipy.io.wavfile,
h5py, scipy.io.savemat, and LabVIEW's LVM text layout written out by hand. The tests
read them back with groanlab and compare sample for sample.
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import numpy as np
import scipy.io
import scipy.io.wavfile

from groanlab.recording import Recording

DATA = Path(__file__).resolve().parents[1] / "data"
REAL_DAQ = DATA / "real-daq"

_spec = importlib.util.spec_from_file_location("make_uff", DATA / "uff" / "make_uff.py")
uff_gen = importlib.util.module_from_spec(_spec)
sys.modules["make_uff"] = uff_gen
_spec.loader.exec_module(uff_gen)


def _fs(rec: Recording) -> float:
    return next(iter(rec)).fs


def make_tdms(rec: Recording, path: Path, group: str = "rig") -> Path:
    """NI TDMS by npTDMS: one group, waveform properties and unit_string."""
    from nptdms import ChannelObject, GroupObject, RootObject, TdmsWriter

    start = np.datetime64(rec.start_ns, "ns") if rec.start_ns is not None else None
    objects = [RootObject({"name": "rig run"}), GroupObject(group)]
    for sig in rec:
        props = {"wf_increment": 1.0 / sig.fs, "wf_start_offset": 0.0,
                 "unit_string": sig.unit}
        if start is not None:
            props["wf_start_time"] = start
        objects.append(ChannelObject(group, sig.name, np.asarray(sig.values), props))
    with TdmsWriter(str(path)) as writer:
        writer.write_segment(objects)
    return path


def make_mdf(rec: Recording, path: Path) -> Path:
    """ASAM MDF 4.10 by asammdf: one channel group, time master, units."""
    import datetime as dt

    from asammdf import MDF, Signal

    mdf = MDF(version="4.10")
    if rec.start_ns is not None:
        mdf.header.start_time = dt.datetime.fromtimestamp(rec.start_ns / 1e9, tz=dt.UTC)
    first = next(iter(rec))
    mdf.append([Signal(np.asarray(s.values), first.t, name=s.name, unit=s.unit) for s in rec])
    mdf.save(str(path), overwrite=True)
    mdf.close()
    return path


def make_uff(rec: Recording, path: Path) -> Path:
    """UFF 58b (binary, float64) time histories by pyuff, one dataset per channel."""
    import pyuff

    sets = [uff_gen.dataset_58(s.values, 1.0 / s.fs, binary=1, rsp_ent_name=s.name,
                                rsp_node=k + 1, rsp_dir=1, ordinate_axis_lab=s.name,
                                ordinate_axis_units_lab=s.unit or "NONE")
            for k, s in enumerate(rec)]
    path.unlink(missing_ok=True)
    pyuff.UFF(str(path)).write_sets(sets, mode="add", force_double=True)
    return path


def make_lvm(rec: Recording, path: Path) -> Path:
    """LabVIEW Measurement text (one segment, X_Columns No, Delta_X), full float digits."""
    sigs = list(rec)
    n = len(sigs)
    tab = "\t"

    def row(key: str, values: list[str]) -> str:
        return key + tab + tab.join(values) + tab + "\n"

    text = ("LabVIEW Measurement\t\nWriter_Version\t2\nReader_Version\t2\nSeparator\tTab\n"
            "Decimal_Separator\t.\nMulti_Headings\tYes\nX_Columns\tNo\nTime_Pref\tRelative\n"
            "Operator\trig\nDate\t2026/05/01\nTime\t10:00:00.0\n***End_of_Header***\t\n\t\n"
            + row("Channels", [str(n)]) + row("Samples", [str(s.n) for s in sigs])
            + row("Date", ["2026/05/01"] * n) + row("Time", ["10:00:00.0"] * n)
            + row("Y_Unit_Label", [s.unit for s in sigs])
            + row("X_Dimension", ["Time"] * n) + row("X0", ["0.0000000000000000E+0"] * n)
            + row("Delta_X", [repr(1.0 / s.fs) for s in sigs])
            + "***End_of_Header***\t\n"
            + "X_Value\t" + tab.join(s.name for s in sigs) + "\tComment\n")
    data = np.column_stack([s.values for s in sigs])
    text += "".join("\t" + tab.join(repr(float(v)) for v in line) + "\n" for line in data)
    path.write_text(text, encoding="utf-8")
    return path


def make_wav_float32(rec: Recording, path: Path) -> Path:
    """WAV float32 by scipy.io.wavfile (the rate rounded to an integer, as WAV stores it)."""
    data = np.column_stack([np.asarray(s.values, np.float32) for s in rec])
    scipy.io.wavfile.write(path, round(_fs(rec)), data)
    return path


def make_hdf5(rec: Recording, path: Path) -> Path:
    """groanlab's HDF5 layout by h5py directly: /channels/<name> with unit and rate_hz."""
    import h5py

    with h5py.File(path, "w") as fh:
        if rec.start_ns is not None:
            fh.attrs["t0_ns"] = np.int64(rec.start_ns)
        for sig in rec:
            dset = fh.create_dataset(f"channels/{sig.name}", data=np.asarray(sig.values))
            dset.attrs["unit"] = sig.unit
            dset.attrs["rate_hz"] = sig.fs
    return path


def make_mat(rec: Recording, path: Path) -> Path:
    """MATLAB v5 by scipy.io.savemat: t plus one variable per channel (names sanitised)."""
    first = next(iter(rec))
    variables = {"t": first.t}
    for sig in rec:
        variables["".join(c if c.isalnum() else "_" for c in sig.name)] = np.asarray(sig.values)
    scipy.io.savemat(path, variables)
    return path
