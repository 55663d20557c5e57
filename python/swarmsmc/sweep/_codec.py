"""The sweep file formats: CSV (one line per run) and Parquet (where pyarrow is
installed). Both hold the row columns then the provenance columns of
:data:`~swarmsmc.sweep._task.PROVENANCE`; both are read back to the same cells.
"""

from __future__ import annotations

import ast
import csv
import io
import json
import math
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ._task import EXTRAS, METRICS, PROVENANCE, _plain

#: The row columns after the grid keys.
ROW_TAIL: tuple[str, ...] = ("seed", "error", *METRICS, *EXTRAS)
_TEXT_COLUMNS = frozenset({"error", "swarmsmc_version", "scenario", "scenario_sha256"})


def encode(v: Any) -> str:
    """One cell: floats exactly (``repr``), None as "", lists as JSON."""
    if v is None:
        return ""
    if isinstance(v, bool | str):
        return str(v)
    if isinstance(v, float):
        return repr(v)
    if isinstance(v, list | tuple | dict):
        return json.dumps(_plain(v))
    return str(v)


def decode(text: str, column: str) -> Any:
    """A cell back to a value: numbers, booleans, lists, else the text."""
    if text == "":
        return None
    if column in _TEXT_COLUMNS:
        return text
    if text in ("True", "False"):
        return text == "True"
    for conv in (int, float):
        try:
            return conv(text)
        except ValueError:
            pass
    if text[:1] in "[({":
        try:
            return ast.literal_eval(text)
        except (ValueError, SyntaxError, RecursionError, MemoryError):
            pass
    return text


def header(keys: list[str]) -> list[str]:
    return [*keys, *ROW_TAIL, *PROVENANCE]


def row_cells(row: dict[str, Any], keys: list[str], prov: dict[str, Any]) -> list[str]:
    return [encode(row.get(c)) for c in (*keys, *ROW_TAIL)] + [
        encode(prov.get(c)) for c in PROVENANCE
    ]


def csv_line(cells: list[str]) -> bytes:
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerow(cells)
    return buf.getvalue().encode("utf-8")


@dataclass
class Cells:
    """A sweep file as text cells: its header and one list of cells per row."""

    columns: list[str]
    lines: list[list[str]]
    good_size: int = 0  # bytes up to the end of the last complete line (CSV)
    cut: bool = False  # the file ended inside a line (a crash while writing it)

    @property
    def keys(self) -> list[str]:
        return self.columns[: self.columns.index("seed")]


def read_cells(path: Path) -> Cells:
    """Reads a sweep file (CSV, or Parquet by suffix). Raises ValueError naming the file
    for a file that is not a sweep table."""
    if path.exists() and not path.is_file():  # a directory, /dev/zero: never read for ever
        raise ValueError(f"{path}: not a regular file, not a sweep table")
    if is_parquet(path):
        return _read_parquet(path)
    try:
        data = path.read_bytes()
    except OSError as e:
        raise ValueError(f"{path}: cannot read: {e.strerror or e}") from None
    end = data.rfind(b"\n") + 1
    try:
        text = data[:end].decode("utf-8")
        records = [r for r in csv.reader(io.StringIO(text, newline="")) if r]
    except (UnicodeDecodeError, csv.Error) as e:
        raise ValueError(f"{path}: not a sweep table ({type(e).__name__}: {e})") from None
    if not records:
        raise ValueError(f"{path}: empty file, not a sweep table (no header line)")
    cols = records[0]
    if "seed" not in cols:
        raise ValueError(f"{path}: not a sweep table (no 'seed' column)")
    for k, r in enumerate(records[1:], start=2):
        if len(r) != len(cols):
            raise ValueError(f"{path}: line {k}: {len(r)} cells, the header has {len(cols)}")
    return Cells(cols, records[1:], end, end < len(data))


def table_from_cells(cells: Cells, path: Path, cls):
    """A :class:`SweepTable` of the rows; provenance columns go to ``table.provenance``."""
    if cells.cut:
        warnings.warn(
            f"{path}: left out a cut last line (the writer stopped in the middle of it)",
            RuntimeWarning,
            stacklevel=3,
        )
    cols = cells.columns
    prov_at = {c: cols.index(c) for c in PROVENANCE if c in cols}
    rows, prov = [], None
    for line in cells.lines:
        rows.append({c: decode(v, c) for c, v in zip(cols, line, strict=True) if c not in prov_at})
        p = {c: decode(line[i], c) for c, i in prov_at.items()}
        if prov is None:
            prov = p
        elif p != prov:
            raise ValueError(f"{path}: mixes rows of different sweeps ({p} and {prov})")
    return cls(rows, cells.keys, prov or {})


def read_table(path: Path, cls):
    return table_from_cells(read_cells(path), path, cls)


def is_parquet(path: Path | str) -> bool:
    """Whether `path` names a Parquet file: its suffix is ``.parquet`` in any case."""
    return Path(path).suffix.lower() == ".parquet"


def write_table(path: Path, table, parquet: bool | None = None) -> Path:
    """Writes a whole table, whole or not at all (:func:`swarmsmc._io.replacing`)."""
    cells = Cells(
        header(table.keys), [row_cells(r, table.keys, table.provenance) for r in table.rows]
    )
    write_cells(path, cells, is_parquet(path) if parquet is None else parquet)
    return path


def write_cells(path: Path, cells: Cells, parquet: bool) -> None:
    """Writes `cells` to `path` through a temporary file renamed over it; a
    :class:`~swarmsmc.WriteError` leaves the file there before unchanged."""
    from .._io import replacing, write_bytes

    if parquet:
        with replacing(path) as tmp:
            _write_parquet(tmp, cells)
    else:
        write_bytes(path, csv_line(cells.columns) + b"".join(csv_line(c) for c in cells.lines))


# -- Parquet ---------------------------------------------------------------------------
def pyarrow_or_none():
    try:
        import pyarrow
        import pyarrow.parquet  # noqa: F401
    except ImportError:
        return None
    return pyarrow


def _kind(values: list[Any]) -> str:
    types = {type(v) for v in values if v is not None}
    if len(types) == 1 and types <= {bool, int, float, str}:
        return types.pop().__name__
    nan_only = all(math.isnan(v) for v in values if type(v) is float)
    if types == {int, float} and nan_only and None not in values:
        return "int_nan"  # collisions: an int, NaN for a failed run (a null in the file)
    return "text" if types else "str"


def _write_parquet(path: Path, cells: Cells) -> None:
    pa = pyarrow_or_none()
    if pa is None:
        raise ImportError("Parquet files need pyarrow: pip install 'swarmsmc[parquet]'")
    import pyarrow.parquet as pq

    arrays, kinds = {}, {}
    for j, c in enumerate(cells.columns):
        texts = [line[j] for line in cells.lines]
        values = [decode(t, c) for t in texts]
        kinds[c] = k = _kind(values)
        if k == "text":
            arrays[c] = pa.array([t if t != "" else None for t in texts], pa.string())
        elif k == "int_nan":
            arrays[c] = pa.array([None if type(v) is float else v for v in values], pa.int64())
        else:
            typ = {"bool": pa.bool_(), "int": pa.int64(), "float": pa.float64()}.get(k, pa.string())
            arrays[c] = pa.array(values, typ)
    tbl = pa.table(arrays)
    meta = {b"swarmsmc.columns": json.dumps(kinds).encode()}
    nullable = {
        c: "boolean" if kinds[c] == "bool" else "Int64"
        for c in cells.columns
        if kinds[c] in ("bool", "int", "int_nan") and tbl.column(c).null_count
    }
    pandas_meta = _pandas_metadata(pa, tbl, nullable)
    if pandas_meta is not None:
        meta[b"pandas"] = pandas_meta
    pq.write_table(tbl.replace_schema_metadata(meta), path)


def _pandas_metadata(pa, tbl, nullable: dict[str, str]) -> bytes | None:
    """pandas' metadata for `tbl`, naming pandas' nullable dtypes (``Int64``,
    ``boolean``) for the `nullable` columns: an int or bool column with a missing cell
    (a failed run's ``collisions`` and ``reached_goal``) then reads back as ints and
    bools in ``pandas.read_parquet``, not as floats and objects. None without pandas."""
    if not nullable:
        return None
    try:
        import pandas  # noqa: F401
    except ImportError:
        return None
    df = tbl.to_pandas()
    for c, dtype in nullable.items():
        df[c] = df[c].astype(dtype)
    return (pa.Table.from_pandas(df, preserve_index=False).schema.metadata or {}).get(b"pandas")


def _read_parquet(path: Path) -> Cells:
    pa = pyarrow_or_none()
    if pa is None:
        raise ImportError("Parquet files need pyarrow: pip install 'swarmsmc[parquet]'")
    import pyarrow.parquet as pq

    try:
        tbl = pq.read_table(path)
    except (OSError, pa.ArrowException) as e:
        raise ValueError(f"{path}: not a Parquet sweep table ({e})") from None
    meta = tbl.schema.metadata or {}
    kinds = json.loads(meta.get(b"swarmsmc.columns", b"{}").decode())
    cols = list(tbl.column_names)
    if "seed" not in cols:
        raise ValueError(f"{path}: not a sweep table (no 'seed' column)")
    columns = []
    for c in cols:
        vals, k = tbl.column(c).to_pylist(), kinds.get(c)
        if k == "text":
            columns.append(["" if v is None else v for v in vals])
        elif k == "int_nan":  # a null (or, in older files, a float NaN) is a NaN cell
            columns.append(["nan" if v is None or math.isnan(v) else encode(int(v)) for v in vals])
        else:
            columns.append([encode(v) for v in vals])
    return Cells(cols, [list(r) for r in zip(*columns, strict=True)] if columns else [])
