"""What the planar simulator (:mod:`swarmsmc.simulator`) and the 3-D one
(:mod:`swarmsmc.space`) share in Python, written once: the controller's keys, the rule
that turns a time into a step, the checks of ``set_formation`` and ``set_controller``,
and the loop that steps between the scheduled changes (``step``, ``advance``, ``run``).
Neither simulator module imports the other for these."""

from __future__ import annotations

import math
import operator
import time
from typing import Any

import numpy as np

from . import _core, _motion

#: The ``[controller]`` keys ``set_controller`` takes.
CONTROLLER_KEYS = ("gain", "switching", "boundary_layer", "epsilon")


def plain_index(v: Any, what: str) -> int:
    """An integer index; a bool is refused (True is not obstacle 1)."""
    if isinstance(v, bool):
        raise _core.ScenarioError(f"{what}: must be an index or a name, got {v!r}")
    try:
        return operator.index(v)
    except TypeError:
        raise _core.ScenarioError(
            f"{what}: must be an integer index, got {type(v).__name__} {v!r}"
        ) from None


def no_bools(v: Any, what: str) -> None:
    """Refuses a bool where numbers are wanted (numpy would take True as 1), alone, as
    an element, or as an array's dtype."""
    items = v if isinstance(v, list | tuple) else [v]
    kind = getattr(getattr(v, "dtype", None), "kind", None)
    if kind == "b" or any(isinstance(x, bool | np.bool_) for x in items):
        raise _core.ScenarioError(f"{what}: a bool is not a number, got {v!r}")


def pair(v: Any, what: str) -> tuple[float, float]:
    """Two finite numbers (a 2-D point or vector), or a ScenarioError naming `what`."""
    no_bools(v, what)
    try:
        a = np.asarray(v, dtype=float)
    except (TypeError, ValueError):
        raise _core.ScenarioError(f"{what}: must be a pair of numbers, got {v!r}") from None
    if a.shape != (2,) or not np.isfinite(a).all():
        raise _core.ScenarioError(f"{what}: must be a pair of finite numbers, got {v!r}")
    return float(a[0]), float(a[1])


def triple(v: Any, what: str) -> list[float]:
    """Three finite numbers within ±1e12 (a 3-D point or vector), or a ScenarioError
    naming `what`."""
    no_bools(v, what)
    try:
        a = np.asarray(v, dtype=float) if not isinstance(v, str) else np.array([])
    except (TypeError, ValueError):
        a = np.array([])
    if a.shape != (3,) or not np.isfinite(a).all() or np.abs(a).max() > 1e12:
        raise _core.ScenarioError(f"{what}: must be 3 finite numbers [x, y, z], got {v!r}")
    return [float(x) for x in a]


def step_of(at: float, dt: float) -> int:
    """The first step k whose time k·dt is at or after `at` (as the core's timeline has it)."""
    eps = 1e-9 * dt
    k = max(0, math.ceil((at - eps) / dt))
    while k * dt + eps < at:
        k += 1
    while k > 0 and (k - 1) * dt + eps >= at:
        k -= 1
    return k


def formation_change(spacing: float | None, D: Any, blend: float) -> dict[str, Any]:
    """The core's ``set_formation`` argument: exactly one of `spacing` and `D`."""
    if (spacing is None) == (D is None):
        raise _core.ScenarioError("set_formation: give exactly one of spacing and D")
    d: dict[str, Any] = {"blend": blend}
    if spacing is not None:
        d["spacing"] = spacing
    else:
        d["formation"] = np.asarray(D, dtype=float)
    return d


def merged_controller(current: dict[str, Any], settings: dict[str, Any], scenario: Any):
    """`current` with `settings` over it, every key known and every value checked as
    the schema checks it (naming the key)."""
    bad = [k for k in settings if k not in CONTROLLER_KEYS]
    if bad:
        raise _core.ScenarioError(
            f"set_controller: unknown key {bad[0]!r} (keys: {', '.join(CONTROLLER_KEYS)})"
        )
    if not settings:
        # A change of nothing would still be recorded as a controller event.
        raise _core.ScenarioError(
            f"set_controller: give at least one of {', '.join(CONTROLLER_KEYS)}"
        )
    merged = {**current, **settings}
    scenario.replace(**{f"controller.{k}": v for k, v in merged.items()})
    return merged


def schedule(scenario: Any, dt: float) -> list[tuple[int, int, int, str, dict[str, Any]]]:
    """The file's scheduled changes in the order they apply (docs/runtime.md): by step,
    failures first ([[failure]] tables, then failure events), then the other events in
    file order; each as (step, failures first, place in the file, key, entry)."""
    fails, events = scenario["failure"], scenario["event"]
    queue = [
        (step_of(f["at"], dt), 0, i, f"failure[{i}]", {**f, "kind": "failure"})
        for i, f in enumerate(fails)
    ]
    queue += [
        (step_of(e["at"], dt), int(e["kind"] != "failure"), len(fails) + i, f"event[{i}]", e)
        for i, e in enumerate(events)
    ]
    return sorted(queue, key=lambda q: q[:3])


class Stepping:
    """``step``, ``advance`` and ``run`` over a core simulator, applying the scheduled
    changes at their steps. The host has ``_core``, ``_dt``, ``_scenario``, ``_wall``,
    ``_pending`` (sorted, each entry's first item its step), ``_apply_due()`` and
    ``result()``."""

    __slots__ = ()
    _core: Any
    _dt: float
    _scenario: Any
    _wall: float
    _pending: list[Any]

    def _speed_checked(self, shape: Any, v: Any) -> Any:
        """`v` (ft/s), unless `shape` would outrun the steps at it (swarmsmc._motion):
        ``add_obstacle`` and ``set_obstacle_velocity``, in 2-D and 3-D."""
        top = _motion.uav_top_speed({"vehicle": self._scenario["vehicle"]})
        _motion.check_speed(shape, v, self._dt, top, "velocity")
        return v

    def step(self, n: int = 1) -> int:
        """Advances up to `n` steps; returns the steps taken (fewer once the run ends)."""
        n = plain_index(n, "n")
        if n < 0:
            raise _core.ScenarioError(f"n: must be ≥ 0, got {n}")
        t0 = time.perf_counter()
        taken = 0
        try:
            while taken < n and not self._core.done:
                self._apply_due()
                k = self._core.steps_taken
                nxt = next((q[0] for q in self._pending if q[0] > k), None)
                chunk = n - taken if nxt is None else min(n - taken, nxt - k)
                got = int(self._core.step(chunk))
                taken += got
                if got < chunk:
                    break
        finally:
            # Through object: the 3-D simulator's attributes are read-only otherwise.
            object.__setattr__(self, "_wall", self._wall + time.perf_counter() - t0)
        return taken

    def advance(self, seconds: float) -> int:
        """Advances by `seconds` of simulated time: to the first step at or after
        ``time + seconds``, the rule of the file's events (``ceil(seconds / dt)`` steps,
        within 1e-9 of a step: any `seconds` beyond 1e-9·dt takes at least one step).
        Returns the steps taken (fewer once the run ends)."""
        no_bools(seconds, "seconds")
        try:
            if isinstance(seconds, str | bytes):
                raise TypeError
            s = float(seconds)
        except (TypeError, ValueError):
            raise _core.ScenarioError(f"seconds: must be a number, got {seconds!r}") from None
        if not (math.isfinite(s) and s >= 0):
            raise _core.ScenarioError(f"seconds: must be finite and ≥ 0, got {seconds!r}")
        return self.step(step_of(s, self._dt))

    def run(self, progress: bool = False, chunk: int | None = None) -> Any:
        """Runs to the end (goal or duration) and returns the :class:`Result`.

        The loop runs in Rust with the GIL released, in chunks; between chunks Python
        handles Ctrl-C and updates the progress bar (simulated seconds).
        """
        if not isinstance(progress, bool):  # progress="no" would still draw a bar
            raise _core.ScenarioError(f"progress: must be True or False, got {progress!r}")
        total = self._core.steps_total
        adaptive = chunk is None
        chunk = chunk or 1000
        bar = None
        if progress:
            from tqdm.auto import tqdm

            bar = tqdm(
                total=round(total * self._dt, 2), unit="s", desc=self._scenario.name, leave=False
            )
        try:
            while not self._core.done:
                before = self._core.time
                t0 = time.perf_counter()
                self.step(chunk)
                if adaptive:
                    # About 0.1 s of simulation between progress updates.
                    el = time.perf_counter() - t0
                    chunk = int(min(max(chunk * 0.1 / el, 100), 10**8)) if el > 0 else chunk * 2
                if bar is not None:
                    bar.update(round(self._core.time - before, 2))
        finally:
            if bar is not None:
                bar.close()
        return self.result()
