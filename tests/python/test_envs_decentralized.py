"""swarmsmc.envs under [sensing] and [communication]: an agent observes what its UAV
senses (neighbours and obstacles within range, by brute force; measurement noise with
the spread it was given) and, under consensus, the reference formed from its own SGC
estimate (the guidance recomputed in numpy from that estimate)."""

import math

import numpy as np
import swarmsmc as sw
from gymnasium.utils.env_checker import check_env
from swarmsmc.envs import SwarmEnv, SwarmParallelEnv


def short(duration=5.0, **kw):
    return sw.Scenario.builtin("tracking").replace(**{"sim.duration": duration, **kw})


def test_checkers_pass_with_sensing_and_consensus():
    """Gymnasium's own checker on an env whose UAVs sense and estimate for themselves."""
    sc = short(**{"sensing.range": 300.0, "communication.sgc": "consensus"})
    check_env(SwarmEnv(sc), skip_render_check=True)


def test_only_neighbours_within_the_sensing_range_are_listed():
    """Brute force over the true positions: exactly the UAVs within range appear, nearest
    first, and the rest of the slots are padding (present = 0)."""
    r, k, ps = 180.0, 5, 1000.0
    env = SwarmParallelEnv(short(**{"sensing.range": r}), neighbours=k, obstacles=0)
    obs, _ = env.reset(seed=1)
    seen = 0
    for _ in range(20):
        obs, *_ = env.step({a: np.zeros(2) for a in env.agents})
        x = env.positions
        for i, a in enumerate(env.agents):
            d = np.hypot(*(x - x[i]).T)
            d[i] = np.inf
            within = np.flatnonzero(d <= r)
            within = within[np.argsort(d[within], kind="stable")][:k]
            nb = obs[a][9 : 9 + 5 * k].reshape(k, 5)
            assert int(nb[:, 4].sum()) == len(within)
            np.testing.assert_allclose(nb[: len(within), :2] * ps, x[within] - x[i], atol=0.05)
            assert not nb[len(within) :].any()
            seen += len(within)
    # The range cut both ways here: some neighbours in, some out.
    assert 0 < seen < 20 * 6 * k


def test_measurement_noise_has_the_spread_it_was_given():
    """Observed minus true relative positions: zero mean, standard deviation σ per axis
    (σ = 20 ft; 6 × 5 × 40 samples per axis, so the estimate is within ~4 %)."""
    sigma, k, ps = 20.0, 5, 1000.0
    env = SwarmParallelEnv(short(**{"sensing.position_noise": sigma}), neighbours=k, obstacles=0)
    obs, _ = env.reset(seed=2)
    errs = []
    for _ in range(40):
        obs, *_ = env.step({a: np.zeros(2) for a in env.agents})
        x = env.positions
        for i, a in enumerate(env.agents):
            d = ((x - x[i]) ** 2).sum(1)
            d[i] = np.inf
            near = np.argsort(d, kind="stable")[:k]
            nb = obs[a][9 : 9 + 5 * k].reshape(k, 5)
            errs.append(nb[:, :2] * ps - (x[near] - x[i]))
    e = np.concatenate(errs).ravel()
    # float32 observations of positions up to ~1e4 ft carry ~1e-3 ft of rounding only.
    assert abs(e.mean()) < 4 * sigma / math.sqrt(e.size)
    assert abs(e.std() / sigma - 1) < 0.08, e.std()


def test_under_consensus_the_reference_comes_from_the_own_estimate():
    """Eq. (9) along a path: ẋ_cmd = ẋ_target + k·(p_ref − x_SGC) inside the correction
    cap, so each agent's reference velocity (indices 7-8) differs from the one formed at
    the true SGC by −k·(its own estimate − the true SGC), and its p_ref (5-6) is the
    path's virtual target, the same for all."""
    d = short(20.0, **{"communication.sgc": "consensus"}).to_dict()
    # Noisy own fixes over the start: the estimates disagree by feet.
    d["zone"] = [{"effect": "gps_denied", "kind": "circle", "center": [0.0, 0.0], "radius": 5e3}]
    sc = sw.Scenario.from_dict(d)
    env = SwarmParallelEnv(sc, neighbours=0, obstacles=0)
    obs, _ = env.reset(seed=0)
    for _ in range(30):
        obs, *_ = env.step({a: np.zeros(2) for a in env.agents})
    est = np.asarray(env._batch.sgc_estimates()[0])
    x = env.positions
    p_ref = np.array([obs[a][5:7] for a in env.agents]) * 1000.0 + x
    np.testing.assert_allclose(p_ref, np.broadcast_to(p_ref[0], p_ref.shape), atol=0.05)
    v_ref = np.array([obs[a][7:9] for a in env.agents]) * 300.0
    k = sc["mission.tracking_gain"]
    # The agents' references differ exactly by their estimates' differences.
    np.testing.assert_allclose(v_ref - v_ref[0], -k * (est - est[0]), atol=2e-4)
    # And the estimates really differ: the test can tell.
    assert np.hypot(*(est - est[0]).T).max() > 1.0
