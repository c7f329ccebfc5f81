"""HDF5 attributes read without risking the process.

A damaged variable-length attribute (a variable-length string, what h5py writes for a
Python ``str``, or any other variable-length type) can crash the HDF5 library inside
``H5Aread`` (a segmentation fault, found by fuzzing). Fixed-size attributes are read
here as usual; variable-length ones, recognised from the attribute's datatype with
h5py's low-level calls before any value is read, are read in a child process, all of
one file in one child. A child killed by the library's crash becomes one
:class:`~groanlab.errors.FormatError` naming the file and the attribute.
"""

from __future__ import annotations

import json
import subprocess
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from groanlab.errors import FormatError

#: Wall time (s) a child reading a file's variable-length attributes may take.
CHILD_TIMEOUT_S = 120.0

_CHILD = """
import json, sys
import h5py, numpy as np
def plain(v):
    if isinstance(v, bytes):
        return v.decode("utf-8", errors="replace")
    if isinstance(v, np.ndarray):
        flat = v.reshape(-1)
        return plain(flat[0]) if v.size == 1 else [plain(x) for x in flat.tolist()]
    if isinstance(v, (np.generic,)):
        return v.item()
    return v if isinstance(v, (str, int, float, bool)) or v is None else str(v)
path, items = sys.argv[1], json.loads(sys.stdin.read())
out = []
with h5py.File(path, "r") as fh:
    for obj, name in items:
        sys.stderr.write(json.dumps([obj, name]) + "\\n"); sys.stderr.flush()
        out.append(plain(fh[obj].attrs[name]))
sys.stdout.write(json.dumps(out))
"""


def is_variable_length(obj: Any, name: str) -> bool:
    """True when attribute ``name`` of the h5py object ``obj`` has a variable-length type
    (read from its datatype only, no value)."""
    import h5py

    tid = h5py.h5a.open(obj.id, name.encode()).get_type()
    if tid.get_class() == h5py.h5t.VLEN:
        return True
    return isinstance(tid, h5py.h5t.TypeStringID) and tid.is_variable_str()


def read_attributes(path: Path, fh: Any,
                    items: Sequence[tuple[str, str]]) -> dict[tuple[str, str], Any]:
    """The values of the attributes ``items`` ((object path, attribute name), present
    ones only) of the open h5py file ``fh`` at ``path``; variable-length ones read in a
    child process.

    Raises
    ------
    FormatError
        The child crashed or failed on an attribute (named in the message).
    """
    out: dict[tuple[str, str], Any] = {}
    deferred = []
    for obj_path, name in items:
        obj = fh[obj_path]
        if name not in obj.attrs:
            continue
        if is_variable_length(obj, name):
            deferred.append((obj_path, name))
        else:
            out[obj_path, name] = obj.attrs[name]
    if deferred:
        out.update(zip(deferred, _read_in_child(path, deferred), strict=True))
    return out


def _read_in_child(path: Path, items: list[tuple[str, str]]) -> list[Any]:
    try:
        proc = subprocess.run([sys.executable, "-c", _CHILD, str(path)], input=json.dumps(items),
                              capture_output=True, text=True, timeout=CHILD_TIMEOUT_S)
    except subprocess.TimeoutExpired:
        raise FormatError(f"{path}: reading its variable-length HDF5 attributes took more "
                          f"than {CHILD_TIMEOUT_S:g} s; refused (damaged?)") from None
    if proc.returncode == 0:
        try:
            return list(json.loads(proc.stdout))
        except ValueError:
            pass
    started = [ln for ln in proc.stderr.splitlines() if ln.startswith("[")]
    obj, name = json.loads(started[-1]) if started else (items[0][0], items[0][1])
    how = (f"the HDF5 library crashed reading it (signal {-proc.returncode})"
           if proc.returncode < 0 else
           (proc.stderr.strip().splitlines() or ["unreadable"])[-1][:200])
    raise FormatError(f"{path}: {obj}: attribute {name!r} is a damaged variable-length "
                      f"value ({how}); refused")
