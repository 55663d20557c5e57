"""The README's Quick start: `swarmsmc run` with no argument flies the tactical mission."""

import subprocess
import sys
from pathlib import Path

import swarmsmc as sw


def test_swarmsmc_run_without_arguments_flies_tactical(tmp_path):
    """Exit 0, Table 1 for six UAVs, a summary, and the npz with the tactical scenario."""
    p = subprocess.run(
        [sys.executable, "-m", "swarmsmc", "run", "--out", str(tmp_path), "--no-plot"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert p.returncode == 0, p.stderr
    lines = p.stdout.splitlines()
    rows = [ln for ln in lines if ln.strip()[:1].isdigit() and len(ln.split()) == 4]
    assert len(rows) == 6, p.stdout
    assert "the SGC came within" in p.stdout and "no collision" in p.stdout
    res = sw.Result.load(Path(tmp_path) / "trajectory.npz")
    assert res.scenario["name"] == "tactical"
    assert res.reached_goal
