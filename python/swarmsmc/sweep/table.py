"""The rows of a sweep (:class:`SweepTable`): access, summary statistics, plots, files.

Anything pandas does better is one call away: :meth:`SweepTable.to_pandas`.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from . import _codec
from ._codec import encode as _encode
from ._task import EXTRAS, METRICS, SIGNED_METRICS, WORST_IS_MIN, _plain


def _hashable(v: Any) -> Any:
    """A grouping key for a cell: NaN equals NaN, lists compare by value."""
    if isinstance(v, float) and math.isnan(v):
        return ("nan",)
    try:
        hash(v)
    except TypeError:
        return ("json", json.dumps(_plain(v), sort_keys=True, default=repr))
    return v


def _mean_std(v: np.ndarray) -> tuple[float, float]:
    """Mean and sample std (ddof=1); NaN where there are too few values."""
    if v.size == 0:
        return math.nan, math.nan
    mean = float(v.mean())
    if v.size < 2:
        return mean, math.nan
    return mean, float(np.sqrt(((v - mean) ** 2).sum() / (v.size - 1)))


class SweepTable:
    """The rows of a sweep, one per (grid point, seed), in grid-then-seed order.

    Each row is a dict: the grid keys (dotted override names) with this run's values,
    ``seed``, ``error`` (None, or ``"Type: message"`` for a failed run), the metrics of
    :data:`METRICS`, ``reached_goal`` and ``t_end``. A failed run has NaN metrics.
    """

    def __init__(
        self,
        rows: list[dict[str, Any]],
        keys: list[str],
        provenance: dict[str, Any] | None = None,
    ):
        self.rows = rows
        self.keys = list(keys)
        #: ``swarmsmc_version``, ``scenario`` (name), ``scenario_sha256``, ``jitter_popups``.
        self.provenance: dict[str, Any] = dict(provenance or {})

    # -- access ------------------------------------------------------------------------
    def to_records(self) -> list[dict[str, Any]]:
        """A list of dicts, one per run (copies)."""
        return [dict(r) for r in self.rows]

    def __len__(self) -> int:
        return len(self.rows)

    def __iter__(self):
        return iter(self.to_records())

    def __repr__(self) -> str:
        return f"SweepTable({len(self)} runs, grid keys {self.keys}, {len(self.failed)} failed)"

    @property
    def columns(self) -> list[str]:
        cols: dict[str, None] = dict.fromkeys([*self.keys, "seed", "error", *METRICS, *EXTRAS])
        for r in self.rows:
            cols.update(dict.fromkeys(r))
        return list(cols)

    @property
    def failed(self) -> list[dict[str, Any]]:
        """The rows of failed runs."""
        return [dict(r) for r in self.rows if r.get("error") is not None]

    def column(self, name: str) -> np.ndarray:
        """One column over all rows (float for the metrics; NaN for failed runs)."""
        vals = [r.get(name) for r in self.rows]
        if name in METRICS or name == "t_end":
            return np.array([math.nan if v is None else v for v in vals], dtype=float)
        return np.array(vals, dtype=object)

    # -- statistics --------------------------------------------------------------------
    def _groups(self, keys: Sequence[str]) -> list[tuple[dict[str, Any], list[dict]]]:
        groups: dict[tuple, tuple[dict[str, Any], list[dict]]] = {}
        for r in self.rows:
            k = tuple(_hashable(r.get(key)) for key in keys)
            if k not in groups:
                groups[k] = ({key: r.get(key) for key in keys}, [])
            groups[k][1].append(r)
        return list(groups.values())

    def summary(self) -> list[dict[str, Any]]:
        """Per grid point (in grid order): the grid values, ``runs``, ``errors``,
        ``reached_goal`` (successful runs that reached the goal) and, for each metric
        M, ``M_mean``, ``M_std`` (sample std, ddof=1) and ``M_worst``.

        Statistics are over the successful runs with a finite value: ``time_to_goal``
        over the runs that reached the goal (its worst is ``inf`` if any successful run
        did not), ``min_popup`` is NaN for a scenario without pop-ups. The worst case
        is the minimum for the distances and the maximum for the other metrics. The
        obstacle distances are signed: negative where a UAV went inside an obstacle.
        """
        out = []
        for point, rows in self._groups(self.keys):
            ok = [r for r in rows if r.get("error") is None]
            s: dict[str, Any] = dict(point)
            s["runs"] = len(rows)
            s["errors"] = len(rows) - len(ok)
            s["reached_goal"] = sum(bool(r.get("reached_goal")) for r in ok)
            for m in METRICS:
                v = np.array([r.get(m) for r in ok], dtype=float)
                fin = v[np.isfinite(v)]
                s[f"{m}_mean"], s[f"{m}_std"] = _mean_std(fin)
                if not fin.size:
                    worst = math.nan
                elif m in WORST_IS_MIN:
                    worst = float(fin.min())
                else:
                    worst = float(fin.max())
                if m == "time_to_goal" and any(not r.get("reached_goal") for r in ok):
                    worst = math.inf
                s[f"{m}_worst"] = worst
            out.append(s)
        return out

    def format_summary(self, metrics: Sequence[str] | None = None) -> str:
        """:meth:`summary` as an aligned text table of ``mean ± std`` per grid point."""
        summ = self.summary()
        if metrics is None:
            metrics = [
                m
                for m in METRICS
                if any(math.isfinite(s[f"{m}_mean"]) for s in summ) or m == "collisions"
            ]

        def num(x: float) -> str:
            return "—" if not math.isfinite(x) else f"{x:.4g}"

        head = [*self.keys, "runs", "errors", "goal", *metrics]
        body = []
        for s in summ:
            cells = [_encode(s[k]) for k in self.keys]
            cells += [str(s["runs"]), str(s["errors"]), str(s["reached_goal"])]
            for m in metrics:
                mean, std = s[f"{m}_mean"], s[f"{m}_std"]
                cells.append(num(mean) + ("" if not math.isfinite(std) else f" ± {num(std)}"))
            body.append(cells)
        widths = [max(len(c) for c in col) for col in zip(head, *body, strict=True)]
        lines = ["  ".join(c.rjust(w) for c, w in zip(head, widths, strict=True))]
        lines.append("-" * len(lines[0]))
        lines += ["  ".join(c.rjust(w) for c, w in zip(r, widths, strict=True)) for r in body]
        signed = [m for m in metrics if m in SIGNED_METRICS]
        if any(s[f"{m}_worst"] < 0 for s in summ for m in signed):
            lines.append(
                f"{', '.join(signed)} < 0: a UAV went inside an obstacle (minus the greatest "
                "depth it reached)."
            )
        return "\n".join(lines)

    # -- files and pandas --------------------------------------------------------------
    def to_pandas(self):
        """A ``pandas.DataFrame``, one row per run, columns as :attr:`columns`; the
        provenance (swarmsmc version, scenario, its hash) is in ``df.attrs["provenance"]``.
        Needs pandas (``pip install 'swarmsmc[pandas]'``)."""
        try:
            import pandas as pd
        except ImportError:
            raise ImportError(
                "SweepTable.to_pandas needs pandas: pip install 'swarmsmc[pandas]'"
            ) from None
        df = pd.DataFrame(self.to_records(), columns=self.columns)
        df.attrs["provenance"] = dict(self.provenance)
        return df

    def to_csv(self, path: str | Path) -> Path:
        """Writes one line per run, then the provenance columns (see ``docs/sweeps.md``).
        Floats are written exactly (``repr``), NaN as ``nan``, None as an empty cell,
        lists as JSON. :meth:`read_csv` reads it back; so does ``pandas.read_csv``. The
        file is replaced atomically: a failed write leaves the old file."""
        return _codec.write_table(Path(path), self)

    def to_parquet(self, path: str | Path) -> Path:
        """Writes a Parquet file (needs pyarrow: ``pip install 'swarmsmc[parquet]'``),
        with the provenance in its key-value metadata. :meth:`read` reads it back."""
        return _codec.write_table(Path(path), self, parquet=True)

    @classmethod
    def read_csv(cls, path: str | Path) -> SweepTable:
        """Reads a file written by :meth:`to_csv` or by ``sweep(out=...)``. The columns
        before ``seed`` are the grid keys. Cells are parsed back as numbers, booleans,
        lists or strings (so a string override that looks like a number comes back as a
        number). A last line cut by a crash is left out, with a warning."""
        return _codec.read_table(Path(path), cls)

    @classmethod
    def read(cls, path: str | Path) -> SweepTable:
        """Reads a sweep file: Parquet for ``.parquet``, else CSV."""
        return _codec.read_table(Path(path), cls)

    # -- figures -----------------------------------------------------------------------
    def plot(self, metric: str, param: str, ax=None):
        """`metric` against grid key `param`: per value of `param`, the mean over the
        seeds and its 95 % percentile bootstrap interval (it stays within the values'
        range: never below zero for a count). One series per combination of the other
        grid keys, set slightly apart so that series sharing an x do not hide each
        other. Returns the matplotlib Axes."""
        if metric not in self.columns or metric in ("error", *self.keys):
            raise ValueError(f"unknown metric {metric!r}; one of {', '.join(METRICS)}")
        if param not in self.keys:
            raise ValueError(f"{param!r} is not a grid key; the grid keys are {self.keys}")
        from ..plot import _ax
        from ._bands import dodge, interval

        ax = _ax(ax)
        others = [k for k in self.keys if k != param]
        xs_all = [r.get(param) for r in self.rows]
        numeric = all(isinstance(x, int | float) and not isinstance(x, bool) for x in xs_all)
        cats: dict[Any, int] = {}
        if not numeric:
            for x in xs_all:
                cats.setdefault(_hashable(x), len(cats))
        xnum = np.array([float(x) if numeric else cats[_hashable(x)] for x in xs_all], dtype=float)
        groups = list(self._groups(others))
        for g, (sub, rows) in enumerate(groups):
            pts = SweepTable(rows, [param])._groups([param])
            xv, mv, lo, hi = [], [], [], []
            for point, prow in pts:
                v = np.array([r.get(metric) for r in prow if r.get("error") is None], dtype=float)
                m, a, b = interval(v)
                x = point[param]
                xv.append(
                    (float(x) if numeric else cats[_hashable(x)]) + dodge(g, len(groups), xnum)
                )
                mv.append(m)
                lo.append(0.0 if not math.isfinite(m - a) else m - a)
                hi.append(0.0 if not math.isfinite(b - m) else b - m)
            order = np.argsort(xv, kind="stable")
            label = ", ".join(f"{k}={_encode(v)}" for k, v in sub.items()) or None
            ax.errorbar(
                np.asarray(xv)[order],
                np.asarray(mv)[order],
                yerr=np.vstack([np.asarray(lo)[order], np.asarray(hi)[order]]),
                marker="o",
                capsize=3,
                label=label,
            )
        if not numeric:
            ax.set_xticks(range(len(cats)))
            labels = {i: x for x, i in cats.items()}
            ax.set_xticklabels([_encode(labels[i]) for i in range(len(cats))])
        ax.set_xlabel(param)
        ax.set_ylabel(f"{metric} (mean, 95 % bootstrap interval over seeds)")
        if others:
            ax.legend(fontsize=8)
        ax.grid(True, alpha=0.3)
        return ax
