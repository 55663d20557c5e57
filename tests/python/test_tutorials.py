"""Every tutorial page of the docs site runs: its ```python blocks, in page order, in
one namespace, in a fresh directory. A tutorial whose code raises (or whose own
asserts fail) fails here."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PAGES = sorted((ROOT / "docs" / "tutorials").glob("*.md"))
#: Guides whose python blocks are whole programs too (run the same way).
GUIDES = [ROOT / "docs" / "decentralized.md"]
_BLOCK = re.compile(r"^```python\n(.*?)^```", re.S | re.M)
_PLACEHOLDER = "<!-- placeholder"


def test_the_four_tutorials_are_there():
    """The site's nav lists four tutorials; each is a page here."""
    names = {p.name for p in PAGES}
    assert {"scenario.md", "formations.md", "runtime.md", "montecarlo.md"} <= names


@pytest.mark.parametrize(
    "page", PAGES + GUIDES, ids=[p.stem for p in PAGES] + [f"guide-{p.stem}" for p in GUIDES]
)
def test_tutorial_code_runs(page, tmp_path, monkeypatch):
    text = page.read_text(encoding="utf-8")
    blocks = _BLOCK.findall(text)
    if text.startswith(_PLACEHOLDER):
        pytest.skip(f"{page.name} is a placeholder until its tutorial is written")
    assert blocks, f"{page.name} has no python code block"
    monkeypatch.chdir(tmp_path)
    ns: dict = {"__name__": "__tutorial__"}
    for n, code in enumerate(blocks):
        exec(compile(code, f"{page.name}[block {n + 1}]", "exec"), ns)  # noqa: S102
