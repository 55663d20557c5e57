"""Provenance written into every result and sweep file: the swarmsmc version, the
scenario's hash, the seed and the overrides."""

from __future__ import annotations

import hashlib
import json
from collections.abc import Mapping
from typing import Any

import numpy as np


def _plain(v: Any) -> Any:
    if isinstance(v, np.generic):
        return v.item()
    if isinstance(v, np.ndarray):
        return v.tolist()
    if isinstance(v, Mapping):
        return {str(k): _plain(x) for k, x in v.items()}
    if isinstance(v, tuple | list):
        return [_plain(x) for x in v]
    return v


def version() -> str:
    from ._core import __version__

    return str(__version__)


def scenario_sha256(scenario: Mapping[str, Any]) -> str:
    """SHA-256 of the scenario dict (``Scenario.to_dict()``) as canonical JSON (sorted
    keys, no spaces): the same scenario always gives the same hash."""
    text = json.dumps(_plain(scenario), sort_keys=True, separators=(",", ":"), default=repr)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def provenance(
    scenario: Mapping[str, Any], overrides: Mapping[str, Any] | None = None
) -> dict[str, Any]:
    """``swarmsmc_version``, ``scenario`` (its name), ``scenario_sha256``, ``seed``
    (``sim.seed``) and ``overrides`` of a run."""
    sim = scenario.get("sim") or {}
    return {
        "swarmsmc_version": version(),
        "scenario": scenario.get("name", ""),
        "scenario_sha256": scenario_sha256(scenario),
        "seed": _plain(sim.get("seed", 0)),
        "overrides": _plain(dict(overrides or {})),
    }
