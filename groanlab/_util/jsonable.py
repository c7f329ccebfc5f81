"""Plain JSON values from groanlab's results (docs/design.md "JSON shapes").

Numbers stay SI; numpy scalars and arrays become Python numbers and lists, complex
numbers ``[re, im]``, NaN and infinities ``null``, paths and other objects strings.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any


def to_jsonable(obj: Any) -> Any:
    """A copy of ``obj`` that :func:`json.dumps` accepts with ``allow_nan=False``.

    numpy is recognised by duck typing, so importing this module stays cheap.
    """
    if isinstance(obj, Mapping):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple | set | frozenset):
        return [to_jsonable(v) for v in obj]
    if hasattr(obj, "tolist") and hasattr(obj, "shape"):  # numpy array or scalar
        return to_jsonable(obj.tolist())
    if isinstance(obj, complex):
        return [to_jsonable(obj.real), to_jsonable(obj.imag)]
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if obj is None or isinstance(obj, str | int | bool):
        return obj
    return str(obj)
