"""Parameter sweeps and Monte Carlo over seeds (``docs/sweeps.md``).

``sweep(scenario, seeds, grid, out=...)`` runs every combination of grid point and seed
and returns a :class:`SweepTable` with one row per run, saving each row to `out` as it
finishes. Each task ships the scenario as a plain dict with its overrides and seed and
returns only its row, so it runs the same in this process, on swarmsmc's own local
worker pool, or on any ``concurrent.futures.Executor`` (a Dask cluster).

Modules: ``_task`` (one run's row), ``table`` (:class:`SweepTable`), ``_codec`` (CSV and
Parquet cells), ``_store`` (the out file), ``_pool`` and ``_worker`` (the local pool),
``_engine`` (:func:`sweep`), ``cli`` (``swarmsmc sweep``; it imports the engine, never
the reverse).
"""

from ._engine import SweepAborted, SweepInterrupted, pool_pays, sweep
from ._task import EXTRAS, METRICS, PROVENANCE, WORST_IS_MIN, metrics, run_row
from .table import SweepTable

__all__ = [
    "EXTRAS",
    "METRICS",
    "PROVENANCE",
    "WORST_IS_MIN",
    "SweepAborted",
    "SweepInterrupted",
    "SweepTable",
    "metrics",
    "pool_pays",
    "run_row",
    "sweep",
]
