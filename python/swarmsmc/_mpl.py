"""matplotlib as every figure of the package opens it (the Agg backend unless an
interactive one is in use), and a run's title: shared by the 2-D and 3-D plots and the
sweep report, so that none of them imports another for it."""

from __future__ import annotations


def _plt():
    import matplotlib

    if matplotlib.get_backend().lower() not in ("agg", "module://matplotlib_inline.backend_inline"):
        try:
            matplotlib.use("Agg", force=False)
        except Exception:  # noqa: BLE001 - an interactive backend is fine too
            pass
    import matplotlib.pyplot as plt

    return plt


def run_title(name: str | None, description: str | None = None) -> str:
    """``"name: description"``, or just the name when there is no description."""
    name = (name or "").strip()
    desc = (description or "").strip()
    return f"{name}: {desc}" if name and desc else name or desc
