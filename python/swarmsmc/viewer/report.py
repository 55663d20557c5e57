"""A sweep as one offline HTML page: the summary table (mean ± std and worst case per
grid point), every run's row, and one plot per metric against each grid key, drawn by
matplotlib as inline SVG. Reads the table only through ``summary()`` and
``to_records()``."""

from __future__ import annotations

import html
import io
import math
from pathlib import Path
from typing import Any

import numpy as np

_STAT = ("_mean", "_std", "_worst")
_COUNTS = ("runs", "errors", "reached_goal")

_CSS = """body{font:14px/1.4 system-ui,sans-serif;margin:16px;color:#222}
table{border-collapse:collapse;font:12px ui-monospace,monospace;margin:8px 0}
td,th{border:1px solid #ccc;padding:2px 6px;text-align:right}th{background:#f3f3f3}
.plots{display:flex;flex-wrap:wrap;gap:8px}.plots figure{margin:0}
details{margin:8px 0}"""


def _fmt(v: Any) -> str:
    if isinstance(v, float):
        return "—" if math.isnan(v) else ("∞" if math.isinf(v) else f"{v:.4g}")
    return "—" if v is None else str(v)


def _split(summary: list[dict[str, Any]]) -> tuple[list[str], list[str]]:
    """The grid keys and the metric names of a summary, in their order."""
    keys: list[str] = []
    metrics: list[str] = []
    for k in summary[0] if summary else []:
        if k.endswith(_STAT):
            m = k.rsplit("_", 1)[0]
            if m not in metrics:
                metrics.append(m)
        elif k not in _COUNTS:
            keys.append(k)
    return keys, metrics


def _table(head: list[str], rows: list[list[str]], ident: str) -> str:
    h = "".join(f"<th>{html.escape(c)}</th>" for c in head)
    body = "".join(
        "<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in r) + "</tr>" for r in rows
    )
    return f"<table id='{ident}'><thead><tr>{h}</tr></thead><tbody>{body}</tbody></table>"


def _numeric(vals: list[Any]) -> np.ndarray | None:
    try:
        a = np.array(vals, dtype=float)
    except (TypeError, ValueError):
        return None
    return a if a.ndim == 1 else None


def _plot(records: list[dict[str, Any]], keys: list[str], key: str, metric: str) -> str | None:
    """One metric against one grid key, as an SVG string (None when the metric has no
    finite value): one series per combination of the other grid keys, set slightly
    apart so that series sharing an x do not hide each other, each with every run
    (dots) and the mean with its 95 % bootstrap interval over the seeds (bars)."""
    from .._mpl import _plt
    from ..sweep._bands import dodge, interval

    y = np.array([r.get(metric, math.nan) for r in records], dtype=float)
    if not np.isfinite(y).any():
        return None
    xs = _numeric([r.get(key) for r in records])
    labels = None
    if xs is None:
        labels = sorted({str(r.get(key)) for r in records})
        xs = np.array([labels.index(str(r.get(key))) for r in records], dtype=float)
    others = [k for k in keys if k != key]
    combos = sorted({tuple(str(r.get(k)) for k in others) for r in records})
    plt = _plt()
    fig, ax = plt.subplots(figsize=(4.2, 3.0), dpi=90)
    for g, combo in enumerate(combos):
        sel = np.array([tuple(str(r.get(k)) for k in others) == combo for r in records])
        off = dodge(g, len(combos), xs)
        name = ", ".join(f"{k}={v}" for k, v in zip(others, combo, strict=True))
        colour = f"C{g % 10}"
        ax.plot(xs[sel] + off, y[sel], "o", ms=3, alpha=0.4, color=colour)
        ux = np.unique(xs[sel])
        stats = [interval(y[sel & (xs == x)]) for x in ux]
        m = np.array([s[0] for s in stats])
        err = np.array([[s[0] - s[1] for s in stats], [s[2] - s[0] for s in stats]])
        ax.errorbar(ux + off, m, yerr=np.nan_to_num(err), fmt="s-", color=colour, ms=4,
                    capsize=3, label=name or "mean, 95 % interval")  # fmt: skip
    if labels:
        ax.set_xticks(range(len(labels)), labels, fontsize=7)
    ax.set_xlabel(key)
    ax.set_ylabel(metric)
    ax.legend(fontsize=7)
    fig.tight_layout()
    buf = io.StringIO()
    fig.savefig(buf, format="svg")
    plt.close(fig)
    svg = buf.getvalue()
    return svg[svg.index("<svg") :]


def render(table, title: str = "swarmsmc sweep") -> str:
    """The report as a string."""
    summary = table.summary()
    records = table.to_records()
    keys, metrics = _split(summary)
    shown = [m for m in metrics if any(math.isfinite(s[f"{m}_mean"]) for s in summary)]
    srows = [
        [_fmt(s[k]) for k in keys]
        + [_fmt(s[c]) for c in _COUNTS]
        + [
            f"{_fmt(s[m + '_mean'])} ± {_fmt(s[m + '_std'])} (worst {_fmt(s[m + '_worst'])})"
            for m in shown
        ]
        for s in summary
    ]
    cols = list(dict.fromkeys(k for r in records for k in r))
    rrows = [[_fmt(r.get(c)) for c in cols] for r in records]
    # against each grid key; against the seed for a sweep without a grid
    pairs = [(k, m) for k in keys or ["seed"] for m in shown]
    plots = [svg for k, m in pairs if (svg := _plot(records, keys, k, m)) is not None]
    nerr = sum(r.get("error") is not None for r in records)
    return (
        f"<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>"
        f"<title>{html.escape(title)}</title><style>{_CSS}</style></head><body>"
        f"<h1>{html.escape(title)}</h1>"
        f"<p>{len(records)} runs over {len(summary)} grid point(s), {nerr} failed.</p>"
        f"<h2>Summary</h2>{_table(keys + list(_COUNTS) + shown, srows, 'summary')}"
        f"<h2>Plots</h2><div class='plots'>"
        + "".join(f"<figure>{p}</figure>" for p in plots)
        + f"</div><details><summary>Every run</summary>{_table(cols, rrows, 'runs')}</details>"
        "</body></html>"
    )


def sweep_report(table, path: str | Path, title: str = "swarmsmc sweep") -> Path:
    """Writes the HTML report of a :class:`~swarmsmc.sweep.SweepTable`: the summary
    table, one plot per metric against each grid key (against the seed when the sweep
    has no grid), and every run's row."""
    from .._io import write_text

    return write_text(Path(path), render(table, title))
