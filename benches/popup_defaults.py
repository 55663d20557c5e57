"""The pop-up defaults (obstacle_defaults.popup_eta, popup_influence) against the general
obstacle defaults (eta, influence), measured: the closest pair of UAVs and the closest
approach to the pop-up over seeds 0-5, for a pop-up on a straight route detected 4000
and 10 000 ft ahead of the swarm, and for the two pop-ups of the built-in tactical field.

    python benches/popup_defaults.py

The numbers are quoted in docs/scenario.md (the pop-up note) and docs/paper.md.
"""

import numpy as np
import swarmsmc as sw

SEEDS = range(6)
OLD = {"eta": 1.0e9, "influence": 400.0}  # obstacle_defaults.eta / influence


def straight(appear_at: float, popup: dict) -> sw.Scenario:
    """Six UAVs at δ = 100 ft on a 50 000 ft straight route; a 700 ft pop-up on it at
    x = 30 000 ft that appears at `appear_at` s (the swarm flies at 200 ft/s)."""
    ob = {"kind": "circle", "center": [30000.0, 0.0], "radius": 700.0, "appear_at": appear_at}
    return sw.Scenario.from_dict(
        {
            "name": "popup-line",
            "sim": {"duration": 300.0},
            "swarm": {
                "count": 6,
                "spawn": {"center": [0.0, 0.0], "radius": 200.0},
                "spacing": 100.0,
                "c3": 2000.0,
            },
            "mission": {"start": [0.0, 0.0], "goal": [50000.0, 0.0], "speed": 200.0},
            "obstacle": [{**ob, **popup}],
        }
    )


def tactical(popup: dict) -> sw.Scenario:
    d = sw.Scenario.builtin("tactical").to_dict()
    for o in d["obstacle"]:
        if "appear_at" in o:
            o.pop("eta", None)
            o.pop("influence", None)
            o.update(popup)
    return sw.Scenario.from_dict(d, "tactical.toml")


def measure(sc: sw.Scenario) -> str:
    pair, pop, col = [], [], 0
    for s in SEEDS:
        r = sw.simulate(sc.replace(**{"sim.seed": s}))
        m = r.min_distances()
        pair.append(np.nanmin(m.inter_uav))
        pop.append(np.nanmin(m.popup))
        col += len(r.collisions)
    return (
        f"closest pair {min(pair):5.1f}-{max(pair):5.1f} ft, closest to the pop-up "
        f"{min(pop):6.1f} ft, collision events {col}"
    )


def main() -> None:
    for label, mk in (
        ("straight, detected 10 000 ft ahead", lambda p: straight(100.0, p)),
        ("straight, detected  4 000 ft ahead", lambda p: straight(130.0, p)),
        ("tactical P1 and P2               ", tactical),
    ):
        print(f"{label}  pop-up defaults (3e9, 600): {measure(mk({}))}")
        print(f"{label}  obstacle defaults (1e9, 400): {measure(mk(OLD))}")


if __name__ == "__main__":
    main()
