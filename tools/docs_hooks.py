"""mkdocs hooks: pages built from files outside docs/ at build time, so that each text
lives in one place.

- ``benchmarks.md`` is ``BENCHMARKS.md`` (its ``docs/`` links rewritten for the site).
- A line ``<!-- readme-section: TITLE -->`` is replaced by the README section ``## TITLE``.
"""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
_SECTION = re.compile(r"^<!-- readme-section: (.+?) -->$", re.M)


def _readme_section(title: str) -> str:
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    m = re.search(rf"^## {re.escape(title)}\n(.*?)(?=^## |\Z)", text, re.S | re.M)
    if m is None:
        raise ValueError(f"README.md has no section '## {title}'")
    return m.group(1)


def on_page_markdown(markdown: str, page, config, files) -> str:
    if page.file.src_uri == "benchmarks.md":
        return (ROOT / "BENCHMARKS.md").read_text(encoding="utf-8").replace("](docs/", "](")
    return _SECTION.sub(lambda m: _readme_section(m.group(1)), markdown)
