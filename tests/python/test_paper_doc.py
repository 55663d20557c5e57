"""docs/paper.md is the project's own page of departures from the paper (issue 12,
item 16): it exists, the README and the package cite it rather than the NOTES.md that
ships with neither, and the README no longer calls the obstacle feed-forward a finite
difference (the loop feeds forward the exact rate)."""

import math
import re
from pathlib import Path

import swarmsmc as sw

ROOT = Path(__file__).resolve().parents[2]
PAPER = ROOT / "docs" / "paper.md"


def test_paper_page_exists_and_covers_each_departure():
    """The page names each typo, correction and project choice it is cited for."""
    text = PAPER.read_text(encoding="utf-8")
    for needle in (
        "275.7",  # eq. (7), not the paper's 273
        "Eq. (22) is corrected",
        "T(ψ)ᵀ·(ẍ_cmd − FF − u0·σ(s))",
        "Khatib cap",
        "feed-forward is exact",
        "c3 = δ²/ln 2000",
        "popup_eta",
        "numbered from 0",
    ):
        assert needle in text, needle


def test_readme_and_package_cite_docs_paper_not_notes():
    """Regression (12.16): the README and docstrings cited NOTES.md, which is in neither
    the repository nor the wheel."""
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    assert "docs/paper.md" in readme
    assert "NOTES.md" not in readme
    for f in (ROOT / "python" / "swarmsmc").rglob("*.py"):
        assert "NOTES.md" not in f.read_text(encoding="utf-8"), f
    for f in (ROOT / "src").rglob("*.rs"):
        if f.parts[-2] == "sim":  # the simulator is being rewritten on another branch
            continue
        assert "NOTES.md" not in f.read_text(encoding="utf-8"), f


def test_readme_does_not_call_the_obstacle_feedforward_a_finite_difference():
    """Regression (12.16): the README said the obstacle feed-forward was "a central
    directional difference"; the loop uses the exact rate (src/potential/khatib.rs)."""
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    assert not re.search(r"difference for obstacles", readme)
    khatib = (ROOT / "src" / "potential" / "khatib.rs").read_text(encoding="utf-8")
    assert "accumulate_with_rate" in khatib  # the exact rate the loop calls


def test_paper_page_quotes_the_default_c3_it_documents():
    """The page's c3 at δ = 100 ft is what a scenario without c3 gets (100²/ln 2000)."""
    text = PAPER.read_text(encoding="utf-8")
    c3 = sw.Scenario.from_dict({"swarm": {"count": 2, "model": "kinematic"}})["swarm.c3"]
    assert c3 == 1e4 / math.log(2000.0)
    assert f"{c3:.1f} ft²" in text
