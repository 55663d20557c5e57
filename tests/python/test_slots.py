"""swarm.formation_slots (issue 14, item 2): a formation that turns with the path.

Oracle: the slot geometry asked for, rotated into the path's heading (+x before the
90° turn, +y after it).
"""

from __future__ import annotations

import numpy as np
import pytest
import swarmsmc as sw

S = 150.0
V = [[0.0, 0.0], [-S, S], [-S, -S], [-2 * S, 2 * S], [-2 * S, -2 * S]]


def _vturn(**over) -> sw.Scenario:
    d = {
        "name": "vturn",
        "sim": {"dt": 0.01, "duration": 120.0, "record_every": 10},
        "swarm": {
            "count": 5,
            "potential": "lattice",
            "spacing": 100.0,
            "formation_slots": V,
            "positions": [[x + 50.0, y - 40.0] for x, y in V],
            "speed": 200.0,
        },
        "mission": {
            "start": [0.0, 0.0],
            "goal": [8000.0, 12000.0],
            "speed": 200.0,
            "waypoints": [[8000.0, 0.0]],
        },
        "planner": {"turn_radius": 1500.0},
    }
    return sw.Scenario.from_dict(d).replace(**over)


def _frame_errors(res, t: float, heading: float) -> np.ndarray:
    k = int(np.searchsorted(res.t, t))
    R = np.array([[np.cos(heading), -np.sin(heading)], [np.sin(heading), np.cos(heading)]])
    rel = (res.positions[k] - res.sgc[k]) @ R  # (along, cross) in the path frame
    o = np.asarray(V) - np.mean(V, axis=0)
    return rel - o


@pytest.mark.parametrize("gain", ["equivalent", "paper"])
def test_a_v_keeps_its_slots_before_and_after_a_90_degree_turn(gain):
    """Guards the slot term: each UAV within 10% of the slot spacing after settling."""
    res = sw.simulate(_vturn(**{"controller.gain": gain}))
    assert any(e.kind == "goal" for e in res.events)
    assert np.abs(_frame_errors(res, 25.0, 0.0)).max() < 0.1 * S
    assert np.abs(_frame_errors(res, 75.0, np.pi / 2)).max() < 0.1 * S
    assert not [e for e in res.events if e.kind == "collision"]


def test_without_slots_the_v_does_not_turn():
    """Guards that the test above can fail: distances alone do not turn a V."""
    sc = _vturn(**{"swarm.formation_slots": None, "swarm.potential": "gazi"})
    res = sw.simulate(sc)
    assert np.abs(_frame_errors(res, 75.0, np.pi / 2)).max() > 0.1 * S


@pytest.mark.parametrize(
    ("over", "key"),
    [
        ({"swarm.formation_slots": V[:3]}, "swarm.formation_slots"),
        ({"swarm.slot_gain": 0.0}, "swarm.slot_gain"),
    ],
)
def test_bad_slots_name_the_key(over, key):
    """Guards load-time errors for the slots."""
    with pytest.raises(sw.ScenarioError, match=key):
        _vturn(**over)
