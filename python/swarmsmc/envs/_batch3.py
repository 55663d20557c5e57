"""The environments' batch in three dimensions: K copies of the 3-D core
(``_core.Simulator3``) stepped in Python, exposing what the environment classes read of
the 2-D core ``Batch`` (observe, step, step_into, reset, reset_copies, active,
positions, times, headings, state).

Not public, and not fast: each copy is stepped one core step at a time from Python
(a collided UAV is taken out of the swarm at the step of its collision, as in 2-D).
The route is planned once, when the environment is made; every reset starts a new core
simulator from that configuration. See docs/envs.md, "Three dimensions".
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .. import _core
from .._space_changes import moved
from .._space_shapes import shape3_of
from ._reward import REWARD_TERMS

#: Observation entries before the neighbour slots (docs/envs.md, the 3-D table).
OWN3 = 13
#: Floats per neighbour slot and per obstacle slot.
NEIGHBOUR3, OBSTACLE3 = 7, 4
#: Every observation value is clamped to ± this (as in 2-D).
OBS_BOUND = 1.0e4


def obs_dim3(neighbours: int, obstacles: int) -> int:
    return OWN3 + NEIGHBOUR3 * neighbours + OBSTACLE3 * obstacles


def _arc(path: np.ndarray) -> np.ndarray:
    """The arc length at each vertex of `path` (M, 3)."""
    if len(path) < 2:
        return np.zeros(len(path))
    return np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(path, axis=0), axis=1))])


def path_progress(path: np.ndarray, arc: np.ndarray, p: np.ndarray) -> np.ndarray:
    """The arc length (N,) of the point of `path` nearest to each of `p` (N, 3)."""
    if len(path) < 2:
        return np.zeros(len(p))
    a, d = path[:-1], np.diff(path, axis=0)
    dd = np.maximum((d * d).sum(axis=1), 1e-300)
    t = np.clip(((p[:, None, :] - a[None]) * d[None]).sum(axis=-1) / dd, 0.0, 1.0)
    q = a[None] + t[..., None] * d[None]
    j = np.argmin(((p[:, None, :] - q) ** 2).sum(axis=-1), axis=1)
    seg = np.sqrt(dd)
    return arc[j] + t[np.arange(len(p)), j] * seg[j]


def nearest_others(p: np.ndarray, active: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Pairwise distances (N, N) among UAVs in the swarm (inf to oneself and to UAVs
    out of it) and their order per row, nearest first."""
    d = np.linalg.norm(p[:, None, :] - p[None, :, :], axis=-1)
    d[~active, :] = np.inf
    d[:, ~active] = np.inf
    np.fill_diagonal(d, np.inf)
    return d, np.argsort(d, axis=1, kind="stable")


class _Copy:
    """One copy: its core simulator and what the reward terms difference."""

    __slots__ = ("sim", "events", "progress", "near_miss", "ended")

    def __init__(self, sim: Any, progress: np.ndarray):
        self.sim = sim
        self.events = sim.event_count
        self.progress = progress
        self.near_miss = np.asarray(sim.trackers()["near_miss_time"], float)
        self.ended = False


class Batch3:
    """K copies of a 3-D scenario's closed loop (see the module docstring)."""

    dimension = 3
    threads = 1
    obs_bound = OBS_BOUND

    def __init__(self, cfg: dict[str, Any], meta: dict[str, Any], copies: int, opts: Any):
        self._cfg, self._meta, self._opts = cfg, meta, opts
        self.copies = copies
        self.n_agents = len(cfg["positions"])
        self.obs_dim = obs_dim3(opts.neighbours, opts.obstacles)
        self.repeat = opts.repeat
        self._path = np.asarray(meta["path"], float).reshape(-1, 3)
        self._arc = _arc(self._path)
        self._goal = None if cfg.get("goal") is None else np.asarray(cfg["goal"], float)
        self._shapes: dict[tuple, Any] = {}
        self._c = [self._new(None) for _ in range(copies)]

    # -- making and resetting copies -------------------------------------------------

    def _new(self, positions: np.ndarray | None) -> _Copy:
        cfg = dict(self._cfg)
        if positions is not None:
            cfg["positions"] = np.ascontiguousarray(positions, dtype=float)
        try:
            sim = _core.Simulator3(cfg)
        except _core.ScenarioError as e:
            raise _core.ScenarioError(f"positions: {e}") from None
        return _Copy(sim, self._measure(sim))

    def _index(self, k: Any) -> int:
        k = int(k)
        if not 0 <= k < self.copies:
            raise _core.ScenarioError(f"copy: must be in [0, {self.copies}), got {k}")
        return k

    def reset(self, copy: int, positions: np.ndarray | None = None, headings: Any = None) -> None:
        self._c[self._index(copy)] = self._new(positions)

    def reset_copies(self, copies: Any, positions: np.ndarray | None = None) -> None:
        for j, k in enumerate(copies):
            self.reset(k, None if positions is None else positions[j])

    # -- state -------------------------------------------------------------------------

    def times(self) -> list[float]:
        return [float(c.sim.time) for c in self._c]

    def positions(self) -> np.ndarray:
        return np.stack([c.sim.positions for c in self._c])

    def velocities(self) -> np.ndarray:
        return np.stack([c.sim.velocities for c in self._c])

    def active(self) -> np.ndarray:
        return np.stack([c.sim.active for c in self._c])

    def attitudes(self) -> np.ndarray:
        """(K, N, 3): V, ψ, γ."""
        return np.stack([c.sim.attitudes() for c in self._c])

    def headings(self) -> np.ndarray:
        return self.attitudes()[..., 1]

    def steps_taken(self) -> list[int]:
        return [int(c.sim.steps_taken) for c in self._c]

    def _present(self, sim: Any) -> list[tuple[int, Any]]:
        """(index, shape where it is now) of every obstacle present now."""
        out = []
        for o in self._meta["obstacles"]:
            at = o.get("appear_at")
            if at is not None and at > sim.time:
                continue
            k = int(o["index"])
            off = tuple(float(x) for x in sim.obstacle_offset(k))
            key = (k, off)
            if key not in self._shapes:
                self._shapes[key] = shape3_of(moved(o, np.asarray(off)))
            out.append((k, self._shapes[key]))
        return out

    def _clearance(self, sim: Any, p: np.ndarray) -> tuple[np.ndarray, list[tuple[int, Any]]]:
        """Signed distances (N, J) to the J obstacles present now, and those obstacles."""
        present = self._present(sim)
        if not present:
            return np.zeros((len(p), 0)), present
        sd = np.asarray(sim.signed_distances(p), float)
        return sd[:, [k for k, _ in present]], present

    def _measure(self, sim: Any) -> np.ndarray:
        """The progress measure of each UAV now (ft, larger is further on)."""
        p = sim.positions
        if self._meta.get("guidance") == "path" and len(self._path) >= 2:
            return path_progress(self._path, self._arc, p)
        if self._goal is not None:
            return -np.linalg.norm(p - self._goal, axis=1)
        return np.zeros(len(p))

    # -- observations ------------------------------------------------------------------

    def _observe_copy(self, sim: Any) -> np.ndarray:
        """(N, obs_dim) float32 for one copy (docs/envs.md, the 3-D table)."""
        o = self._opts
        p, v, act = sim.positions, sim.velocities, sim.active
        att = sim.attitudes()
        n, ps, vs = len(p), o.pos_scale, o.vel_scale
        sgc = sim.sgc
        ref = self._goal if self._goal is not None else sgc
        out = np.zeros((n, self.obs_dim))
        psi, gam = att[:, 1], att[:, 2]
        out[:, 0:3] = v / vs
        out[:, 3:6] = np.stack([np.cos(gam) * np.cos(psi), np.cos(gam) * np.sin(psi),
                                np.sin(gam)], axis=1)  # fmt: skip
        out[:, 6] = att[:, 0] / vs
        out[:, 7:10] = (p - ref) / ps
        out[:, 10:13] = (p - sgc) / ps
        d, order = nearest_others(p, act)
        rows = np.arange(n)
        for j in range(o.neighbours):
            m = order[:, j]
            ok = np.isfinite(d[rows, m])
            b = OWN3 + NEIGHBOUR3 * j
            out[ok, b : b + 3] = (p[m] - p)[ok] / ps
            out[ok, b + 3 : b + 6] = (v[m] - v)[ok] / vs
            out[ok, b + 6] = 1.0
        if o.obstacles:
            self._observe_obstacles(sim, p, out)
        out[~act] = 0.0
        return np.clip(out, -OBS_BOUND, OBS_BOUND).astype(np.float32)

    def _observe_obstacles(self, sim: Any, p: np.ndarray, out: np.ndarray) -> None:
        """The obstacle slots of `out`: nearest points, nearest (signed distance) first."""
        o = self._opts
        sd, present = self._clearance(sim, p)
        if not present:
            return
        near = np.stack([np.asarray(s.closest_points(p), float) for _, s in present], axis=1)
        order = np.argsort(sd, axis=1, kind="stable")
        base = OWN3 + NEIGHBOUR3 * o.neighbours
        rows = np.arange(len(p))
        for j in range(min(o.obstacles, len(present))):
            b = base + OBSTACLE3 * j
            q = near[rows, order[:, j]]
            out[:, b : b + 3] = (q - p) / o.pos_scale
            out[:, b + 3] = 1.0

    def observe(self) -> np.ndarray:
        """Every UAV's observation, (K, N, obs_dim) float32."""
        return np.stack([self._observe_copy(c.sim) for c in self._c])

    # -- stepping ----------------------------------------------------------------------

    def _fly(self, c: _Copy, accel: np.ndarray) -> tuple[np.ndarray, bool]:
        """One decision of copy `c`: every UAV in the swarm commanded `accel` (N, 3),
        core step by core step; a UAV that collides leaves the swarm at that step.
        Returns who collided and whether the SGC reached the goal."""
        sim = c.sim
        for i in np.flatnonzero(sim.active):
            sim.command(int(i), accel[i])
        hit = np.zeros(self.n_agents, bool)
        arrived = False
        for j in range(self.repeat + 1):
            # One step more only where the duration is used up: the core's closing step,
            # which records the last state and integrates nothing (so that the decision
            # that uses up the duration ends the episode, not an empty one after it).
            if sim.done or (j == self.repeat and sim.steps_taken < sim.steps_total):
                break
            sim.step(1)
            if sim.event_count == c.events:
                continue
            for _, kind, a, other, _, _ in sim.trackers()["events"][c.events :]:
                if kind in ("collision", "obstacle"):
                    hit[a] = True
                    if kind == "collision" and other >= 0:
                        hit[other] = True
                arrived = arrived or kind == "goal"
            for i in np.flatnonzero(hit & sim.active):
                sim.fail(int(i))
            c.events = sim.event_count
            if arrived:
                break
        return hit, arrived

    def _terms(self, c: _Copy, accel: np.ndarray, was: np.ndarray, hit: np.ndarray,
               arrived: bool, dt: float) -> np.ndarray:  # fmt: skip
        """The ten unweighted terms (N, T) of a decision (docs/envs.md, "Reward")."""
        o, sim = self._opts, c.sim
        p, act = sim.positions, sim.active
        prog = self._measure(sim)
        nm = np.asarray(sim.trackers()["near_miss_time"], float)
        d, _ = nearest_others(p, act)
        dmin = d.min(axis=1)
        sd, _ = self._clearance(sim, p)
        cmin = sd.min(axis=1) if sd.shape[1] else np.full(len(p), np.inf)
        t = {
            "progress": prog - c.progress,
            # The SGC's tracking error of eq. (9), as in 2-D: −‖SGC − p_ref‖·Δt.
            "tracking": np.full(len(p), -_gap(sim) * dt),
            "cohesion": np.where(np.isfinite(dmin), -np.abs(dmin / o.spacing - 1.0) * dt, 0.0),
            "separation": -(nm - c.near_miss),
            "clearance": -np.maximum(0.0, 1.0 - cmin / o.clearance) * dt,
            "effort": -((np.linalg.norm(accel, axis=1) / o.accel_scale) ** 2) * dt,
            "danger": np.zeros(len(p)),
            "arrival": np.full(len(p), 1.0 if arrived else 0.0),
            "collision": -hit.astype(float),
            "failure": -(was & ~act & ~hit).astype(float),
        }
        c.progress, c.near_miss = prog, nm
        after = ("tracking", "cohesion", "clearance", "arrival")
        rows = np.stack([np.where(act if k in after else was, t[k], 0.0) for k in REWARD_TERMS])
        return rows.T

    def step(self, accel: Any, skip: list[bool] | None = None):
        """Every copy's accelerations (K, N, 3), ft/s², held for one decision. Returns
        (obs (K, N, obs_dim), rewards (K, N), terminated (K, N), collided (K, N),
        ending (K,) int8, terms (K, N, T)) as ``_core.Batch.step`` does."""
        accel = np.asarray(accel, dtype=np.float64)
        k, n = self.copies, self.n_agents
        if accel.shape != (k, n, 3):
            raise _core.ScenarioError(f"action: must have shape {(k, n, 3)}, got {accel.shape}")
        bad = np.flatnonzero(~np.isfinite(accel))
        if bad.size:  # before any copy moves, as the 2-D batch refuses it
            x = float(accel.flat[bad[0]])
            txt = "NaN" if math.isnan(x) else "inf" if x > 0 else "-inf"
            raise _core.ScenarioError(f"action: must be finite, got {txt} at flat index {bad[0]}")
        rew, term, hit = np.zeros((k, n)), np.zeros((k, n), bool), np.zeros((k, n), bool)
        ending = np.zeros(k, np.int8)
        terms = np.zeros((k, n, len(REWARD_TERMS)))
        w = np.array([self._opts.reward[t] for t in REWARD_TERMS])
        for j, c in enumerate(self._c):
            if c.ended or (skip is not None and skip[j]):
                continue
            was, t0 = c.sim.active.copy(), c.sim.time
            hit[j], arrived = self._fly(c, accel[j])
            act = c.sim.active
            terms[j] = self._terms(c, accel[j], was, hit[j], arrived, c.sim.time - t0)
            rew[j] = terms[j] @ w
            term[j] = was & ~act
            if arrived or not act.any():
                ending[j] = 1
            elif c.sim.done:
                ending[j] = 2
            c.ended = bool(ending[j])
        return self.observe(), rew, term, hit, ending, terms

    def step_into(self, action: Any, out: tuple[np.ndarray, ...], skip=None, scale=None):
        """:meth:`step` of the actions (K, N, 3) in [-1, 1] (clipped) × `scale`, written
        into `out` (the buffers of ``_batch.step_buffers``), the in-swarm flag last."""
        a = np.clip(np.asarray(action, dtype=np.float64), -1.0, 1.0)
        obs, rew, term, hit, ending, terms = self.step(a * float(scale), skip)
        out[0][..., :-1] = obs
        out[0][..., -1] = self.active()
        for dst, src in zip(out[1:], (rew, term, hit, ending, terms), strict=True):
            dst[...] = src

    def to_accel(self, a: Any, opts: Any) -> np.ndarray:
        """Actions in [-1, 1]³ (clipped) as inertial accelerations (K, N, 3), ft/s²:
        ``accel``: ``a · accel_scale``; ``raw``: a double integrator's box onto its ball
        ``‖u‖ ≤ a_max``, a point mass's ``T(ψ, γ)·(a ∘ (u1, u2, u3)_max)`` (docs/3d.md)."""
        a = np.clip(np.asarray(a, dtype=np.float64), -1.0, 1.0)
        if opts.action == "accel":
            return np.ascontiguousarray(a * opts.accel_scale)
        if opts.holonomic:
            scale = opts.u_max[0] / np.maximum(1.0, np.linalg.norm(a, axis=-1))
            return np.ascontiguousarray(a * scale[..., None])
        att = self.attitudes()
        psi, gam = att[..., 1], att[..., 2]
        cp, sp, cg, sg = np.cos(psi), np.sin(psi), np.cos(gam), np.sin(gam)
        t = np.stack([cg * cp, cg * sp, sg], axis=-1)
        h = np.stack([-sp, cp, np.zeros_like(cp)], axis=-1)
        nrm = np.stack([-sg * cp, -sg * sp, cg], axis=-1)
        u = a * np.asarray(opts.u_max[:3])
        return np.ascontiguousarray(u[..., :1] * t + u[..., 1:2] * h + u[..., 2:3] * nrm)

    def state(self) -> dict[str, Any]:
        """What a ``reward_fn`` reads besides the positions (docs/envs.md)."""
        v = self.velocities()
        act = self.active()
        sgc = np.stack([c.sim.sgc for c in self._c])
        with np.errstate(invalid="ignore", divide="ignore"):
            cnt = act.sum(axis=1, keepdims=True)
            sv = np.where(cnt > 0, (v * act[..., None]).sum(axis=1) / cnt, np.nan)
        near, clear = [], []
        for c in self._c:
            p = c.sim.positions
            d, _ = nearest_others(p, c.sim.active)
            near.append(d.min(axis=1))
            sd, _ = self._clearance(c.sim, p)
            clear.append(sd.min(axis=1) if sd.shape[1] else np.full(len(p), np.inf))
        return {
            "velocities": v,
            "sgc": sgc,
            "sgc_velocity": sv,
            "progress": np.stack([c.progress for c in self._c]),
            "nearest_uav": np.stack(near),
            "clearance": np.stack(clear),
        }


def _config3(sc: Any) -> tuple[dict[str, Any], dict[str, Any]]:
    """The 3-D core's configuration (route planned once) and metadata, or the reason an
    environment cannot run the scenario."""
    from ..space import build3

    if sc["swarm.model"] == "kinematic":
        raise _core.ScenarioError(
            f"{sc.source}: swarm.model: an environment needs point-mass or double-integrator "
            "UAVs (a kinematic agent has no acceleration to command), got 'kinematic'"
        )
    if sc["event"]:
        kinds = sorted({e["kind"] for e in sc["event"]})
        raise _core.ScenarioError(
            f"{sc.source}: event: a 3-D environment does not run {' or '.join(kinds)} "
            "events; step a swarmsmc.Simulator for those runs"
        )
    cfg, meta = build3(sc)
    # Two frames suffice (the environment reads the state, not the record).
    cfg["record_every"] = max(1, round(cfg["duration"] / cfg["dt"]))
    return cfg, meta


def make_batch3(sc: Any, copies: int, *, threads: int | None = None, **kw: Any):
    """:func:`swarmsmc.envs._batch.make_batch` for a 3-D scenario: a :class:`Batch3`,
    the configuration, the metadata and the options (`threads` has no effect)."""
    from ..derived import min_spacing
    from . import _options as b
    from ._reward import check_reward_fn, weights

    cfg, meta = _config3(sc)
    delta = min_spacing({k: sc[f"swarm.{k}"] for k in ("formation", "c1", "c2", "c3", "spacing")})
    delta = delta if np.isfinite(delta) and delta > 0 else 100.0
    spacing = delta if kw["spacing"] is None else b._length(kw["spacing"], "spacing")
    others = max(len(cfg["positions"]) - 1, 0)
    if kw["action"] not in b.ACTIONS:
        raise b._err("action", f"must be one of {', '.join(map(repr, b.ACTIONS))}, got "
                     f"{kw['action']!r}")  # fmt: skip
    dt = float(cfg["dt"])
    repeat = b.decision_steps(kw["decision_dt"], dt, float(cfg["duration"]))
    u_max = (float(cfg["u1_max"]), float(cfg["u2_max"]), float(cfg["u3_max"]))
    acc, vel, jit = kw["accel_scale"], kw["vel_scale"], kw["spawn_jitter"]
    n_obs = b._count(kw["obstacles"], "obstacles")
    opts = b.Options(
        decision_dt=repeat * dt,
        repeat=repeat,
        neighbours=b._neighbours(kw["neighbours"], others),
        obstacles=b._at_most(n_obs, b.MAX_OBSTACLE_SLOTS, "obstacles", b._SLOT_SIZE),
        action=kw["action"],
        accel_scale=b.accel_scale_of(acc, max(u_max)),
        u_max=u_max,
        reward=weights(kw["reward"]),
        spawn_jitter=b._jitter(jit),
        pos_scale=b._positive(kw["pos_scale"], "pos_scale"),
        vel_scale=float(cfg["v_max"]) if vel is None else b._positive(vel, "vel_scale"),
        holonomic=cfg["model"] == "double-integrator",
        spacing=spacing,
        clearance=spacing if kw["clearance"] is None else b._length(kw["clearance"], "clearance"),
        reward_fn=check_reward_fn(kw["reward_fn"]),
        shielded=False,
        dimension=3,
    )
    return Batch3(cfg, meta, b._count(copies, "copies", least=1), opts), cfg, meta, opts


def _gap(sim: Any) -> float:
    """‖SGC − p_ref‖ now, ft (0 once no UAV is left)."""
    g = np.asarray(sim.sgc) - np.asarray(sim.reference()[0])
    return float(np.sqrt(np.sum(g * g))) if np.isfinite(g).all() else 0.0
