"""The built-in `decentralized` (issue 24): Fig. 7's tracking field with limited sensing,
the SGC by consensus over late, lossy links, and a jamming zone on the route. Its
description states its settings; the swarm really flies through the zone (messages are
jammed, UAVs are left hearing nobody) and still reaches the goal without collision."""

import numpy as np
import pytest
import swarmsmc as sw


@pytest.fixture(scope="module")
def sc():
    return sw.Scenario.builtin("decentralized")


@pytest.fixture(scope="module")
def res(sc):
    return sw.simulate(sc)


def test_is_the_tracking_field_flown_decentralized(sc):
    """Same vehicles, swarm, mission and obstacles as `tracking`; sensing 4 δ, links 10 δ,
    0.2 s, 20 %, the SGC by consensus; one jamming zone."""
    tr = sw.Scenario.builtin("tracking")
    for key in ("sim", "swarm", "mission", "planner", "obstacle_defaults", "obstacle"):
        assert sc[key] == tr[key], key
    d = sc.spacing
    assert sc["sensing.range"] == 4 * d
    assert sc["communication.sgc"] == "consensus"
    assert sc["communication.range"] == 10 * d
    assert sc["communication.latency"] == 0.2
    assert sc["communication.loss"] == 0.2
    (z,) = sc.zones()
    assert z["effect"] == "jamming" and z["label"] == "J1"


def test_description_states_its_settings(sc):
    """The description gives the numbers the file sets."""
    text = sc.description
    for part in ("400 ft (4 δ)", "1000 ft (10 δ)", "0.2 s late", "probability 0.2", "jamming"):
        assert part in text, part
    assert f"{sc['zone'][0]['radius']:.0f} ft in radius" in text


def test_the_route_crosses_the_jamming_zone(sc, res):
    """The planned path and the flown SGC both pass through J1."""
    z = sc["zone"][0]
    c, r = np.asarray(z["center"]), z["radius"]
    assert (np.hypot(*(res.path - c).T) < r).any()
    assert (np.hypot(*(res.sgc - c).T) < r / 2).any()


def test_the_zone_jams_and_the_swarm_still_arrives(res):
    """Messages are jammed and UAVs are isolated for a while, yet the estimates stay
    close, and the swarm reaches the goal without collision."""
    st = res.stats
    assert st["messages_jammed"] > 0
    assert 0 < st["sgc_isolated"] < 0.5
    assert st["messages_lost"] > 0
    assert res.reached_goal
    assert res.collisions == []
    assert st["sgc_estimate_rms"] < 20.0
    assert np.nanmin(res.min_distances().inter_uav) > 25.0  # the near-miss distance
    # The recorded estimates are each UAV's own, not the true SGC.
    err = np.hypot(*(res.sgc_estimates - res.sgc[:, None]).transpose(2, 0, 1))
    assert np.nanmax(err) > 1.0


def test_without_the_zone_nothing_is_jammed(sc):
    """The jamming comes from J1: the same run without it jams nothing."""
    d = sc.to_dict()
    d["zone"] = []
    st = sw.simulate(sw.Scenario.from_dict(d)).stats
    assert st["messages_jammed"] == 0
