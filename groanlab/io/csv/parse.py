"""Parsing the body of a delimited text recording: pyarrow, with pandas' C engine as fallback.

Both engines return the same :class:`Body`: value columns as float64 arrays, the time
column as raw values with a mask of rows that have one, and the text of skipped rows.

- ``"pyarrow"`` (default): pyarrow's multi-threaded CSV parser. A file with rows of the
  wrong number of fields is read again on the calling thread with an invalid-row handler
  that skips them: pyarrow's worker threads never hold the Python handler (its last
  reference dropped on a worker thread at interpreter exit aborts the process). A cell
  that is not a number is an error naming line and column (the line is found by a scan
  of the file, on this error path only).
- ``"pandas"``: ``pandas.read_csv`` with the C engine, used when pyarrow cannot parse a
  file (e.g. an unterminated quote) or on request. Rows with too many fields are
  skipped (reported from pandas' own warnings); rows with too few are filled with NaN,
  which the value checks then report.
"""

from __future__ import annotations

import io
import re
import warnings
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd

from groanlab.errors import FormatError
from groanlab.io.csv.layout import COMMENT_PREFIXES, WHITESPACE, Column, Layout, locate_rows

ENGINES = ("pyarrow", "pandas")


@dataclass
class Body:
    """The parsed columns of a file."""

    values: dict[int, np.ndarray]  # column index -> float64 samples
    time: np.ndarray | None = None  # raw times (float, int64 or ISO strings)
    time_valid: np.ndarray | None = None  # rows that have a time
    skipped: list[str] = field(default_factory=list)  # rows dropped as malformed
    engine: str = "pyarrow"


class _StructureError(Exception):
    """pyarrow could not parse the file's structure (not a bad cell): try pandas."""


def parse(layout: Layout, cols: list[Column], time: Column | None, *,
          engine: str = "pyarrow") -> Body:
    """Parse the value columns ``cols`` and the ``time`` column of the file.

    Parameters
    ----------
    layout : Layout
        From :func:`groanlab.io.csv.layout.detect_layout`.
    cols : list of Column
        Numeric columns to read.
    time : Column or None
        The time column, if any.
    engine : {"pyarrow", "pandas"}
        Parser; ``"pyarrow"`` falls back to ``"pandas"`` for files it cannot parse.
    """
    if engine not in ENGINES:
        raise FormatError(f"CSV engine must be one of {', '.join(ENGINES)}, got {engine!r}")
    if engine == "pyarrow":
        try:
            return _parse_arrow(layout, cols, time)
        except _StructureError:
            pass
    return _parse_pandas(layout, cols, time)


def _source(layout: Layout) -> tuple[Any, str, str]:
    """Input for the parsers, its one-character delimiter and encoding."""
    if layout.delimiter == WHITESPACE:
        with open(layout.path, encoding=layout.encoding, errors="replace") as fh:
            text = "\n".join("\t".join(line.split()) for line in fh)
        return io.BytesIO(text.encode()), "\t", "utf8"
    encoding = "latin-1" if layout.encoding == "latin-1" else "utf8"
    return str(layout.path), layout.delimiter, encoding


def _parse_arrow(layout: Layout, cols: list[Column], time: Column | None) -> Body:
    import pyarrow as pa

    types = {f"c{c.index}": pa.float64() for c in cols}
    time_key = None if time is None else f"c{time.index}"
    if time is not None:
        types[time_key] = (pa.string() if time.kind == "timestamp"
                           else pa.int64() if time.epoch_integer else pa.float64())
    skipped: list[str] = []
    try:
        try:
            table = _read_arrow(layout, types, None)
        except pa.ArrowInvalid as exc:
            if not _WRONG_FIELD_COUNT.search(str(exc)):
                raise
            table = _read_arrow(layout, types, skipped)
    except pa.ArrowInvalid as exc:
        raise_cell_error(layout, str(exc))
    return _body(table, types, time_key, time, skipped)


#: pyarrow's message for a row with the wrong number of fields.
_WRONG_FIELD_COUNT = re.compile(r"Expected \d+ columns, got \d+")


def _read_arrow(layout: Layout, types: dict[str, Any], skipped: list[str] | None):
    """One pyarrow read of the columns ``types``.

    ``skipped=None``: multi-threaded, a row with the wrong number of fields is an error.
    Otherwise such rows are skipped (their text appended to ``skipped``, comment lines
    left out) by a Python handler on the calling thread only (``use_threads=False``),
    and the options holding the handler are released here, with the GIL held.
    """
    import pyarrow as pa
    import pyarrow.csv as pacsv

    def on_invalid(row: Any) -> str:
        if not row.text.lstrip().startswith(COMMENT_PREFIXES):
            skipped.append(row.text)
        return "skip"

    source, delimiter, encoding = _source(layout)
    if isinstance(source, io.BytesIO):  # a Python file would be read from I/O threads
        source = pa.BufferReader(source.getbuffer())
    parse_options = pacsv.ParseOptions(
        delimiter=delimiter, invalid_row_handler=None if skipped is None else on_invalid)
    try:
        return pacsv.read_csv(
            source,
            read_options=pacsv.ReadOptions(
                skip_rows=layout.data_line, encoding=encoding, block_size=1 << 20,
                column_names=[f"c{i}" for i in range(layout.n_fields)],
                use_threads=skipped is None),
            parse_options=parse_options,
            convert_options=pacsv.ConvertOptions(column_types=types,
                                                 include_columns=list(types),
                                                 strings_can_be_null=True,
                                                 decimal_point=layout.decimal))
    finally:
        del parse_options


def _body(table: Any, types: dict[str, Any], time_key: str | None, time: Column | None,
          skipped: list[str]) -> Body:
    """The :class:`Body` of a pyarrow table, one column converted at a time."""
    import pyarrow.compute as pac

    body = Body({}, skipped=skipped)
    names, arrow = table.column_names, table.columns
    del table
    for k, key in enumerate(names):
        column, arrow[k] = arrow[k], None  # each arrow column freed once converted:
        if key == time_key:               # the peak is one column extra
            body.time_valid = ~np.asarray(pac.is_null(column), dtype=bool)
            body.time = pac.fill_null(column, "" if time.kind == "timestamp" else 0
                                      ).to_numpy(zero_copy_only=False)
        else:
            body.values[int(key[1:])] = column.to_numpy()
        del column
    return body


def raise_cell_error(layout: Layout, message: str) -> None:
    """Turn pyarrow's conversion error into one naming file, line and column."""
    m = re.search(r"column #(\d+).*invalid value '(.*)'", message, re.S)
    if not m:
        raise _StructureError(message)
    _cell_error(layout, [int(m.group(1))], m.group(2))


def _cell_error(layout: Layout, indices: list[int], value: str) -> None:
    """Raise the error for the first line where one of the columns ``indices`` has ``value``."""
    for index in indices:
        hits = locate_rows(layout, bad_value=(index, value))
        if hits:
            col = layout.columns[index]
            raise FormatError(f"{layout.path}:{hits[0][0]}: column {index + 1} "
                              f"({col.header or col.name!r}): {value[:40]!r} is not a number")
    raise FormatError(f"{layout.path}: {value[:40]!r} is not a number")


def _parse_pandas(layout: Layout, cols: list[Column], time: Column | None) -> Body:
    source, delimiter, encoding = _source(layout)
    wanted = [c.index for c in cols] + ([time.index] if time is not None else [])
    dtypes: dict[int, Any] = {c.index: "float64" for c in cols}
    if time is not None:
        dtypes[time.index] = (object if time.kind == "timestamp"
                              else "Int64" if time.epoch_integer else "float64")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", pd.errors.ParserWarning)
        try:
            frame = pd.read_csv(source, sep=delimiter, decimal=layout.decimal, header=None,
                                names=list(range(layout.n_fields)),  # no usecols: it
                                skiprows=layout.data_line, dtype=dtypes,  # hides long rows
                                encoding=encoding, on_bad_lines="warn", engine="c",
                                skip_blank_lines=True, comment=None)
        except (ValueError, pd.errors.ParserError) as exc:
            cell = re.search(r"could not convert string to float: '(.*)'", str(exc))
            if cell:
                _cell_error(layout, wanted, cell.group(1))
            what = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
            raise FormatError(f"{layout.path}: unreadable CSV ({what})") from None
    skipped = [line for w in caught if issubclass(w.category, pd.errors.ParserWarning)
               for line in str(w.message).splitlines() if line.startswith("Skipping line")]
    body = Body({c.index: frame[c.index].to_numpy(dtype=np.float64) for c in cols},
                skipped=skipped, engine="pandas")
    if time is not None:
        raw = frame[time.index]
        body.time_valid = raw.notna().to_numpy()
        fill = "" if time.kind == "timestamp" else 0
        body.time = raw.fillna(fill).to_numpy(dtype=object if time.kind == "timestamp"
                                              else np.int64 if time.epoch_integer
                                              else np.float64)
    return body
