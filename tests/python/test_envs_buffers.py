"""The envs' hot path (issue 28): `Batch.step_into` writes into the caller's arrays and
`Batch.reset_copies` resets many copies at once. The oracle is the allocating
`Batch.step` / per-copy `Batch.reset` the envs used before, flown side by side."""

from __future__ import annotations

import numpy as np
import pytest
import swarmsmc as sw
from swarmsmc.envs import SwarmVectorEnv
from swarmsmc.envs._batch import make_batch


def _pair(name="hover", k=4, **opts):
    sc = sw.Scenario.resolve(name).replace(**{"sim.duration": 30.0})
    a, _, _, o = make_batch(sc, k, threads=2, **opts)
    b, _, _, _ = make_batch(sc, k, threads=1, **opts)
    return a, b, o


def _buffers(b, flag=True):
    k, n, d = b.copies, b.n_agents, b.obs_dim
    t = len(b.reward_terms())
    return (
        np.full((k, n, d + flag), np.nan, np.float32),
        np.full((k, n), np.nan),
        np.ones((k, n), bool),
        np.ones((k, n), bool),
        np.full(k, 7, np.int8),
        np.full((k, n, t), np.nan),
    )


@pytest.mark.parametrize("name", ["hover", "crossing"])
def test_step_into_is_step_bit_for_bit(name):
    a, b, o = _pair(name, spawn_jitter=20.0, obstacles=3)
    rng = np.random.default_rng(3)
    for k in range(a.copies):
        p = np.asarray(a.positions()[k]) + rng.uniform(-20, 20, (a.n_agents, 2))
        a.reset(k, p)
        b.reset(k, p)
    for step in range(60):
        act = rng.uniform(-1.3, 1.3, (a.copies, a.n_agents, 2))
        skip = [step % 7 == 3 and k == 1 for k in range(a.copies)]
        want = a.step(np.ascontiguousarray(np.clip(act, -1, 1) * o.accel_scale), skip=skip)
        out = _buffers(b)
        b.step_into(act, out, skip=skip, scale=o.accel_scale)
        assert np.array_equal(out[0][..., :-1], want[0])
        assert np.array_equal(out[0][..., -1], a.active().astype(np.float32))
        for got, w in zip(out[1:], want[1:], strict=True):
            assert got.dtype == w.dtype and np.array_equal(got, w)
        # A skipped copy's rows are written too (the buffers held NaN and True).
        if any(skip):
            assert not np.isnan(out[1][1]).any() and not out[2][1].any()


def test_step_into_without_the_flag_takes_accelerations_as_they_are():
    a, b, _ = _pair()
    act = np.random.default_rng(0).uniform(-9, 9, (a.copies, a.n_agents, 2))
    want = a.step(act)
    out = _buffers(b, flag=False)
    b.step_into(act, out)
    for got, w in zip(out, want, strict=True):
        assert np.array_equal(got, w)


def test_step_into_names_the_bad_buffer():
    _, b, _ = _pair()
    act = np.zeros((b.copies, b.n_agents, 2))
    good = _buffers(b)
    cases = {
        "out[1] (reward)": good[:1] + (good[1].astype(np.float32),) + good[2:],
        "out[5] (terms)": good[:5] + (good[5][:, :, :3],),
        "out[0] (obs)": (np.zeros((b.copies, b.n_agents, 2), np.float32),) + good[1:],
        "out[3] (collided)": good[:3] + (np.ones((b.n_agents, b.copies), bool).T,) + good[4:],
    }
    for what, out in cases.items():
        with pytest.raises(sw.ScenarioError, match=re_escape(what)):
            b.step_into(act, out)
    ro = good[4].copy()
    ro.flags.writeable = False
    with pytest.raises(sw.ScenarioError, match="writable"):
        b.step_into(act, good[:4] + (ro,) + good[5:])
    with pytest.raises(sw.ScenarioError, match="need 6 arrays"):
        b.step_into(act, good[:5])
    with pytest.raises(sw.ScenarioError, match="scale"):
        b.step_into(act, good, scale=-1.0)
    with pytest.raises(sw.ScenarioError, match="finite"):
        b.step_into(np.full_like(act, np.nan), good, scale=1.0)


def re_escape(s: str) -> str:
    import re

    return re.escape(s)


def test_reset_copies_is_reset_per_copy():
    a, b, _ = _pair(k=5)
    act = np.random.default_rng(1).uniform(-9, 9, (a.copies, a.n_agents, 2))
    for _ in range(5):
        a.step(act)
        b.step(act)
    pos = np.random.default_rng(2).uniform(-200, 200, (2, a.n_agents, 2))
    for m, k in enumerate([3, 0]):
        a.reset(k, pos[m])
    b.reset_copies([3, 0], pos)
    a.reset(4)
    b.reset_copies([4])
    assert np.array_equal(a.positions(), b.positions())
    assert np.array_equal(a.times(), b.times())
    for _ in range(20):
        wa, wb = a.step(act), b.step(act)
        for x, y in zip(wa, wb, strict=True):
            assert np.array_equal(x, y)
    with pytest.raises(sw.ScenarioError, match="positions"):
        b.reset_copies([1], pos)
    with pytest.raises(sw.ScenarioError, match="copy"):
        b.reset_copies([9])
    with pytest.raises(sw.ScenarioError, match="listed twice"):
        b.reset_copies([1, 1])
    before = b.positions()
    bad = pos[:1].copy()
    bad[0, 0, 0] = np.inf
    with pytest.raises(sw.ScenarioError, match="finite"):
        b.reset_copies([2], bad)
    assert np.array_equal(b.positions(), before)


def test_copy_false_reuses_the_envs_buffers_and_copy_true_does_not():
    kept = SwarmVectorEnv("hover", 3, copy=False, threads=1)
    fresh = SwarmVectorEnv("hover", 3, threads=1)
    for env in (kept, fresh):
        env.reset(seed=0)
    a = np.zeros(kept.action_space.shape)
    o1, r1, *_ = kept.step(a)
    o2, r2, *_ = kept.step(a)
    assert o1 is o2 and r1 is not None
    f1, *_ = fresh.step(a)
    f2, *_ = fresh.step(a)
    assert f1 is not f2
    assert np.array_equal(o2, f2)
    with pytest.raises(sw.ScenarioError, match="copy"):
        SwarmVectorEnv("hover", 2, copy="yes")


def test_reset_copies_names_positions_of_the_wrong_dtype():
    """A float32 array or a list as `positions` is refused by name: the signature's own
    extraction said "'ndarray' object is not an instance of 'ndarray'"."""
    _, b, _ = _pair(k=2)
    before = b.positions()
    for bad in (
        np.zeros((1, b.n_agents, 2), np.float32),
        np.zeros((1, b.n_agents, 2)).tolist(),
    ):
        with pytest.raises(sw.ScenarioError, match=r"positions: must be a float64 array"):
            b.reset_copies([1], bad)
    assert np.array_equal(b.positions(), before)
