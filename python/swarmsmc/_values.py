"""Command-line values: ``--set key=value`` text to a Python value (shared by ``swarmsmc
run`` and ``swarmsmc sweep``, so neither imports the other)."""

from __future__ import annotations

import ast
from typing import Any

from ._core import ScenarioError

#: Longest value text taken from the command line (a bigger literal is a mistake).
MAX_VALUE_CHARS = 100_000


def parse_value(text: str) -> Any:
    """A Python literal (``1``, ``2.5``, ``[1, 2]``, ``'a'``), ``true``/``false`` in any
    case, else the text itself (``sat``)."""
    if len(text) > MAX_VALUE_CHARS:
        raise ScenarioError(
            f"value {text[:40]!r}...: {len(text)} characters, at most {MAX_VALUE_CHARS}"
        )
    try:
        return ast.literal_eval(text)
    except (ValueError, SyntaxError):
        low = text.lower()
        if low in ("true", "false"):
            return low == "true"
        return text
    except (RecursionError, MemoryError):
        raise ScenarioError(f"value {text[:40]!r}: nested too deeply") from None


def split_top(text: str) -> list[str]:
    """Splits at commas outside brackets and quotes: ``1,[2,3],'a,b'`` -> 3 items."""
    out, cur, depth, quote = [], [], 0, None
    for ch in text:
        if quote:
            quote = None if ch == quote else quote
        elif ch in "'\"":
            quote = ch
        elif ch in "[({":
            depth += 1
        elif ch in "])}":
            depth -= 1
        elif ch == "," and depth == 0:
            out.append("".join(cur))
            cur = []
            continue
        cur.append(ch)
    out.append("".join(cur))
    return [s.strip() for s in out]
