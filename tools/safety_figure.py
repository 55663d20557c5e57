"""docs/safety.png: `crossing` (seed 0) without and with the safety filter: the UAVs'
tracks where the threat crosses them, and the closest pair over time against the
distance the filter keeps. Run: .venv/bin/python tools/safety_figure.py"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import swarmsmc as sw  # noqa: E402


def closest_pair(res: sw.Result) -> np.ndarray:
    """Per frame, the smallest distance between two active UAVs."""
    x = res.positions
    d = np.linalg.norm(x[:, :, None] - x[:, None], axis=-1)
    n = x.shape[1]
    d[:, np.arange(n), np.arange(n)] = np.inf
    return d.min(axis=(1, 2))


def main() -> None:
    runs = {}
    for f in ("none", "cbf"):
        sc = sw.Scenario.builtin("crossing").replace(
            **{"sim.seed": 0, "safety.filter": f, "sim.record_every": 5}
        )
        runs[f] = sw.simulate(sc)
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(12, 4.2))
    for f, res in runs.items():
        style = {"none": dict(color="0.55", lw=0.8), "cbf": dict(color="#1f77b4", lw=1.0)}[f]
        for i in range(res.positions.shape[1]):
            ax.plot(*res.positions[:, i].T, **style, label=f"filter = {f!r}" if i == 0 else None)
        bx.plot(res.t, closest_pair(res), **style, label=f"filter = {f!r}")
    res = runs["cbf"]
    tr = res.obstacle_tracks()[0]
    k = int(np.argmin(np.abs(res.t - 75.0)))
    c = np.asarray(res.meta["obstacles"][0]["center"]) + tr["offset"][k]
    ax.add_patch(plt.Circle(c, res.meta["obstacles"][0]["radius"], color="#d62728", alpha=0.4))
    ax.annotate("threat at t = 75 s,\nmoving north at 150 ft/s", c, xytext=(c[0] + 900, c[1] - 900))
    ax.set(xlim=(12000, 19500), ylim=(-1500, 3000), aspect="equal", xlabel="x, ft", ylabel="y, ft")
    ax.legend(loc="upper left")
    d = res.meta["safety"]["distance"]
    bx.axhline(d, color="#d62728", ls="--", lw=1, label=f"distance kept, {d:g} ft")
    bx.set(xlim=(60, 100), ylim=(0, 120), xlabel="t, s", ylabel="closest pair, ft")
    bx.legend(loc="upper right")
    fig.suptitle("crossing, seed 0: the safety filter keeps every pair ≥ 25 ft")
    fig.tight_layout()
    out = Path(__file__).resolve().parents[1] / "docs" / "safety.png"
    fig.savefig(out, dpi=90)
    print(out)


if __name__ == "__main__":
    main()
