"""Self-contained HTML pages: a run replayed in the browser, and a sweep's report.

:func:`to_html` writes one offline HTML file (a small canvas viewer, no network) that
replays a :class:`~swarmsmc.result.Result`; :func:`sweep_report` writes the summary
table and plots of a sweep. ``Result.to_html(path)`` and ``swarmsmc view run.npz`` call
:func:`to_html`.
"""

from __future__ import annotations

from .replay import to_html
from .report import sweep_report
from .tracks import obstacle_tracks

__all__ = ["obstacle_tracks", "sweep_report", "to_html"]
