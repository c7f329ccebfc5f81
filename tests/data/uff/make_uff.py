"""Write the two UFF files the reader must refuse, with pyuff (deterministic).

    python tests/data/uff/make_uff.py [DIR]

- ``geometry_only.uff``: what a Testlab geometry export holds (datasets 151 header,
  164 units, 15 nodes, 82 trace lines) and no time data;
- ``psd.uff``: one dataset 58 of function type 9 (PSD), 0..500 Hz, in g^2/Hz.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pyuff

HERE = Path(__file__).resolve().parent


def _arrays(dset: dict) -> dict:
    # pyuff's prepare_* check lists, its writers want arrays
    return {k: np.asarray(v) if isinstance(v, list) else v for k, v in dset.items()}


def geometry_sets() -> list[dict]:
    nodes = [1, 2, 3, 4]
    return [_arrays(d) for d in [
        pyuff.prepare_151(model_name="caliper", description="pad corners", db_app="groanlab",
                          date_db_created="01-Jan-26", time_db_created="00:00:00",
                          version_db1=0, version_db2=0, file_type=0, program="pyuff"),
        pyuff.prepare_164(units_code=1, units_description="SI", temp_mode=1, length=1.0,
                          force=1.0, temp=1.0, temp_offset=273.15),
        pyuff.prepare_15(node_nums=nodes, def_cs=[0, 0, 0, 0], disp_cs=[0, 0, 0, 0],
                         color=[1, 1, 1, 1], x=np.array([0.0, 0.1, 0.1, 0.0]),
                         y=np.array([0.0, 0.0, 0.05, 0.05]), z=np.zeros(4)),
        pyuff.prepare_82(trace_num=1, n_nodes=5, color=1, id="pad outline",
                         nodes=[1, 2, 3, 4, 1]),
    ]]


#: Every field pyuff's dataset-58 writer needs, with neutral values.
DEFAULTS_58 = {
    "type": 58, "binary": 0, "id1": "NONE", "id2": "NONE", "id3": "NONE", "id4": "NONE",
    "id5": "NONE", "func_type": 1, "func_id": 0, "ver_num": 0, "load_case_id": 0,
    "rsp_ent_name": "NONE", "rsp_node": 0, "rsp_dir": 0, "ref_ent_name": "NONE",
    "ref_node": 0, "ref_dir": 0, "ord_data_type": 4, "abscissa_spacing": 1,
    "abscissa_min": 0.0, "z_axis_value": 0.0, "abscissa_spec_data_type": 17,
    "abscissa_len_unit_exp": 0, "abscissa_force_unit_exp": 0, "abscissa_temp_unit_exp": 0,
    "abscissa_axis_lab": "Time", "abscissa_axis_units_lab": "s",
    "ordinate_spec_data_type": 1, "ordinate_len_unit_exp": 0, "ordinate_force_unit_exp": 0,
    "ordinate_temp_unit_exp": 0, "ordinate_axis_lab": "NONE",
    "ordinate_axis_units_lab": "NONE", "orddenom_spec_data_type": 0,
    "orddenom_len_unit_exp": 0, "orddenom_force_unit_exp": 0, "orddenom_temp_unit_exp": 0,
    "orddenom_axis_lab": "NONE", "orddenom_axis_units_lab": "NONE",
    "z_axis_spec_data_type": 0, "z_axis_len_unit_exp": 0, "z_axis_force_unit_exp": 0,
    "z_axis_temp_unit_exp": 0, "z_axis_axis_lab": "NONE", "z_axis_axis_units_lab": "NONE",
}


def dataset_58(data: np.ndarray, abscissa_inc: float, **fields) -> dict:
    """A complete dataset-58 dict for pyuff's writer: ``data`` at ``abscissa_inc``."""
    data = np.asarray(data, dtype=np.float64)
    x = fields.get("abscissa_min", 0.0) + np.arange(data.size) * abscissa_inc
    return {**DEFAULTS_58, "num_pts": data.size, "abscissa_inc": abscissa_inc, "data": data,
            "x": x, **fields}


def psd_set() -> dict:
    f = np.linspace(0.0, 500.0, 101)
    psd = 1e-4 / (1.0 + (f / 120.0) ** 2)
    return dataset_58(psd, 5.0, id1="Pad accel X PSD", func_type=9, rsp_ent_name="pad",
                      rsp_node=1, rsp_dir=1, abscissa_spec_data_type=18,
                      abscissa_axis_lab="Frequency", abscissa_axis_units_lab="Hz",
                      ordinate_spec_data_type=12, ordinate_axis_lab="PSD",
                      ordinate_axis_units_lab="g^2/Hz")


def main(out: Path) -> None:
    out.mkdir(parents=True, exist_ok=True)
    for name, sets in (("geometry_only.uff", geometry_sets()), ("psd.uff", [psd_set()])):
        target = out / name
        target.unlink(missing_ok=True)
        pyuff.UFF(str(target)).write_sets(sets, mode="add")
        print(target, target.stat().st_size, "bytes")


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else HERE)
