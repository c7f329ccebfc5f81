"""A structural check of MATLAB v5 files before scipy parses them.

scipy 1.17's compiled MAT v5 reader crashes the interpreter (segmentation fault) on a
data element whose type code is not a MAT type, e.g. one flipped byte in a damaged
file (found by fuzzing groanlab's reader). :func:`check_v5` walks every element tag,
through ``miMATRIX`` nesting and ``miCOMPRESSED`` (zlib) blocks, and raises a
:class:`~groanlab.errors.FormatError` naming the byte offset of the first tag that is
not valid, so that only well-formed tag trees reach scipy. Data are not interpreted:
sizes that do not match dimensions are left to scipy, which reports them as errors.
"""

from __future__ import annotations

import mmap
import struct
import zlib
from pathlib import Path

from groanlab.errors import FormatError

#: MAT v5 data types (miINT8 ... miUTF32), from the MAT-file format reference.
MI_TYPES = {1, 2, 3, 4, 5, 6, 7, 9, 12, 13, 14, 15, 16, 17, 18}
MI_UINT32, MI_MATRIX, MI_COMPRESSED = 6, 14, 15
#: MATLAB array classes (mxCLASS) whose parts are counted: numeric, char, sparse.
NUMERIC_CLASSES = frozenset(range(6, 16))
CHAR_CLASS, SPARSE_CLASS = 4, 5
#: Deepest nesting of structs/cells accepted.
MAX_DEPTH = 64
HEADER_BYTES = 128


def check_v5(path: Path, *, max_bytes: int) -> None:
    """Raise :class:`FormatError` unless every element tag of the v5 file is well formed.

    Parameters
    ----------
    path : Path
        The .mat file (v5/v7, not HDF5).
    max_bytes : int
        Most bytes one compressed variable may inflate to (a decompression bomb is
        refused before its memory is taken).
    """
    with open(path, "rb") as fh:
        if path.stat().st_size < HEADER_BYTES:
            raise _damaged(path, "shorter than its 128-byte header")
        with mmap.mmap(fh.fileno(), 0, access=mmap.ACCESS_READ) as data:
            marker = data[126:128]
            if marker not in (b"IM", b"MI"):
                raise _damaged(path, "no endian indicator in the header (bytes 126-127)")
            order = "<" if marker == b"IM" else ">"
            _walk(path, data, HEADER_BYTES, len(data), order, depth=0, top=True,
                  max_bytes=max_bytes, base=None)


def _damaged(path: Path, what: str) -> FormatError:
    return FormatError(f"{path}: damaged MATLAB file: {what}")


def _inflate(path: Path, block: bytes, offset: int, max_bytes: int) -> bytes:
    inflater = zlib.decompressobj()
    try:
        out = inflater.decompress(block, max_bytes + 1)
    except zlib.error as exc:
        raise _damaged(path, f"compressed variable at byte {offset}: {exc}") from None
    if len(out) > max_bytes:
        raise _damaged(path, f"compressed variable at byte {offset} inflates beyond "
                             f"{max_bytes} bytes; refused (decompression bomb?)")
    return out


def _walk(path: Path, data: bytes | mmap.mmap, pos: int, end: int, order: str, *,
          depth: int, top: bool, max_bytes: int, base: int | None) -> list[tuple[int, int]]:
    """Check the elements in ``data[pos:end]``; ``base``: offset of the compressed block.

    Returns the (type, data offset) of each element at this level.
    """
    if depth > MAX_DEPTH:
        raise _damaged(path, f"variables nested deeper than {MAX_DEPTH} levels")

    def at(offset: int) -> str:
        return (f"byte {offset}" if base is None else
                f"byte {offset} of the compressed variable at byte {base}")

    found: list[tuple[int, int]] = []
    while pos < end:
        if end - pos < 8:
            if top:
                break  # trailing padding after the last variable
            raise _damaged(path, f"element tag cut short at {at(pos)}")
        first, second = struct.unpack_from(order + "II", data, pos)
        if first >> 16:  # small element: type and size in one word, data in the next
            kind, size = first & 0xFFFF, first >> 16
            if kind not in MI_TYPES or kind in (MI_MATRIX, MI_COMPRESSED) or size > 4:
                raise _damaged(path, f"invalid element tag (type {kind}, {size} bytes) "
                                     f"at {at(pos)}")
            found.append((kind, pos + 4))
            pos += 8
            continue
        kind, size = first, second
        if kind not in MI_TYPES:
            raise _damaged(path, f"element of unknown type {kind} at {at(pos)}")
        body, stop = pos + 8, pos + 8 + size
        if stop > end:
            raise _damaged(path, f"element at {at(pos)} claims {size} bytes, past the "
                                 "end of its container")
        found.append((kind, body))
        if kind == MI_COMPRESSED:
            if base is not None:
                raise _damaged(path, f"compressed element inside a compressed variable "
                                     f"at {at(pos)}")
            inner = _inflate(path, data[body:stop], pos, max_bytes)
            _walk(path, inner, 0, len(inner), order, depth=depth + 1, top=True,
                  max_bytes=max_bytes, base=pos)
            pos = stop  # compressed elements are not padded
            continue
        if kind == MI_MATRIX and size:
            parts = _walk(path, data, body, stop, order, depth=depth + 1, top=False,
                          max_bytes=max_bytes, base=base)
            _check_matrix(path, data, parts, order, at(pos))
        pos = stop + (-size % 8)
    return found


def _check_matrix(path: Path, data: bytes | mmap.mmap, parts: list[tuple[int, int]],
                  order: str, where: str) -> None:
    """The parts a numeric, char or sparse array must have for its class and flags.

    (scipy reads an imaginary part that a complex flag promises even when it is
    missing, past the end of the array: a crash, found by fuzzing.)
    """
    if len(parts) < 3 or parts[0][0] != MI_UINT32:
        raise _damaged(path, f"array at {where} lacks its flags, dimensions or name")
    flags = struct.unpack_from(order + "I", data, parts[0][1])[0]
    cls, complex_ = flags & 0xFF, bool(flags & 0x800)
    if cls in NUMERIC_CLASSES or cls == CHAR_CLASS:
        expected = 4 + complex_
    elif cls == SPARSE_CLASS:
        expected = 6 + complex_
    else:
        return  # cells, structs, objects: their parts are checked as arrays themselves
    if len(parts) != expected:
        raise _damaged(path, f"array at {where} of class {cls} has {len(parts) - 3} data "
                             f"part(s), its flags call for {expected - 3}")
