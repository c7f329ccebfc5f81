"""SQL over a campaign's results store (DuckDB).

The store's files are the views ``recordings`` and ``episodes``::

    query("OUT/", "SELECT pressure, temperature, avg(groan::INT) AS groan_rate "
                  "FROM recordings GROUP BY ALL ORDER BY ALL")
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from groanlab.campaign.store import EPISODES_FILE, RECORDINGS_FILE, is_store
from groanlab.errors import GroanlabError


@dataclass(frozen=True)
class QueryResult:
    """Columns and rows of a query (values as DuckDB gives them, JSON-ready)."""

    columns: tuple[str, ...]
    rows: tuple[tuple[Any, ...], ...]

    def to_dict(self) -> dict[str, Any]:
        return {"columns": list(self.columns),
                "rows": [dict(zip(self.columns, r, strict=True)) for r in self.rows]}


def _sql_path(path: Path) -> str:
    return "'" + str(path.resolve()).replace("'", "''") + "'"


def query(store: str | Path, sql: str) -> QueryResult:
    """Run ``sql`` with the views ``recordings`` and ``episodes`` over the store.

    Raises
    ------
    GroanlabError
        No store in the folder, or DuckDB refused the SQL (its message, one line).
    """
    import duckdb

    folder = Path(store)
    if not is_store(folder):
        raise GroanlabError(f"{store}: no campaign store ({RECORDINGS_FILE}) in this folder")
    con = duckdb.connect(":memory:")
    try:
        con.execute(f"CREATE VIEW recordings AS SELECT * FROM "
                    f"read_parquet({_sql_path(folder / RECORDINGS_FILE)})")
        if (folder / EPISODES_FILE).is_file():
            con.execute(f"CREATE VIEW episodes AS SELECT * FROM "
                        f"read_parquet({_sql_path(folder / EPISODES_FILE)})")
        cursor = con.execute(sql)
        columns = tuple(d[0] for d in (cursor.description or ()))
        rows = tuple(tuple(r) for r in cursor.fetchall()) if columns else ()
    except duckdb.Error as exc:
        raise GroanlabError(f"--query: {' '.join(str(exc).split())}") from None
    finally:
        con.close()
    return QueryResult(columns, rows)
