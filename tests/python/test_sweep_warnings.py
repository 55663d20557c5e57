"""Warnings a user can read (issue 26): a sweep gives each distinct warning once, not
once per run, and a negative clearance is said in words."""

from __future__ import annotations

import logging

import swarmsmc as sw


def _tactical(**over):
    return sw.Scenario.builtin("tactical").replace(**{"sim.duration": 3.0, **over})


def test_a_sweep_warns_of_each_narrow_passage_once(caplog):
    """Guards issue 26: tactical's planner meets two narrow passages (ridge 1, ridge 2);
    a sweep over three spawn radii (three routes: the clearance counts from the swarm's
    edge) and two seeds used to print each passage once per route planned. Now each
    passage is one warning, which says that all 6 runs met it and what they kept."""
    from swarmsmc.planning.mission import clear_cache

    clear_cache()
    grid = {"swarm.spawn.radius": [140.0, 150.0, 160.0]}
    with caplog.at_level(logging.WARNING, logger="swarmsmc"):
        sw.sweep(_tactical(), seeds=range(2), grid=grid, executor="serial")
    passages = [r.getMessage() for r in caplog.records if "narrow passage" in r.getMessage()]
    assert len(passages) == 2, passages
    assert all("[in 6 of 6 runs; the edge kept " in m for m in passages)
    assert {"ridge 1" in m for m in passages} == {True, False}


def test_a_single_run_still_warns(caplog):
    """The dedupe is the sweep's: `simulate` of a fresh route warns as before."""
    from swarmsmc.planning.mission import clear_cache

    clear_cache()
    with caplog.at_level(logging.WARNING, logger="swarmsmc"):
        sw.simulate(_tactical(**{"swarm.spawn.radius": 151.0}))
    assert any("narrow passage" in r.getMessage() for r in caplog.records)


def test_a_negative_clearance_is_explained(caplog):
    """Guards issue 26: "keeps −34.0 ft" said nothing of why. A circle 50 ft from the
    start, inside the swarm's half-width: the warning says the edge would overlap it,
    by how much, the centre's distance, the half-width, and that the start lies that
    close."""
    sc = sw.Scenario.from_dict(
        {
            "sim": {"duration": 1.0},
            "swarm": {
                "count": 6,
                "spawn": {"center": [0.0, -100.0], "radius": 150.0},  # no UAV inside "near"
                "speed": 200.0,
                "c1": 0.01,
                "c3": 2000.0,
                "spacing": 100.0,
            },
            "mission": {"start": [0.0, 0.0], "goal": [20000.0, 0.0], "speed": 200.0},
            "obstacle": [
                {"kind": "circle", "name": "near", "center": [0.0, 150.0], "radius": 100.0}
            ],
        }
    )
    with caplog.at_level(logging.WARNING, logger="swarmsmc"):
        sw.simulate(sc)
    (m,) = [r.getMessage() for r in caplog.records if "narrow passage" in r.getMessage()]
    assert "would overlap it by" in m and "less than the swarm's half-width" in m
    assert "mission.start lies that close" in m and "keeps -" not in m
