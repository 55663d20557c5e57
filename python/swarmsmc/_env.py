"""Environment variables the core reads (issue 19, item 8): a value it cannot use is
reported as a RuntimeWarning at import instead of being silently ignored.

- ``SWARMSMC_THREADS``: a positive integer (else the core uses every CPU).
- ``SWARMSMC_CELLS``: ``0`` turns the cell list off, ``1`` keeps it on.
- ``SWARMSMC_SIMD``: ``baseline``, ``avx2`` or ``avx512``.
"""

from __future__ import annotations

import os
import warnings

_CHOICES = {"SWARMSMC_CELLS": ("0", "1"), "SWARMSMC_SIMD": ("baseline", "avx2", "avx512")}


def problems(env: dict[str, str] | None = None) -> list[str]:
    """What is wrong with the swarmsmc variables in `env` (default: os.environ)."""
    env = dict(os.environ) if env is None else env
    out = []
    t = env.get("SWARMSMC_THREADS")
    if t is not None:
        # The core parses the value as it is (no spaces, no sign).
        if not (t.isascii() and t.isdigit() and int(t) > 0):
            out.append(f"SWARMSMC_THREADS={t!r} is not a positive integer; using every CPU")
    for k, choices in _CHOICES.items():
        v = env.get(k)
        if v is not None and v not in choices:
            out.append(f"{k}={v!r} is not one of {', '.join(choices)}; the default is used")
    return out


def check() -> None:
    """Warns once per bad variable."""
    for msg in problems():
        warnings.warn(f"swarmsmc: {msg}", RuntimeWarning, stacklevel=3)
