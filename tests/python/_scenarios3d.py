"""3-D scenarios more than one test module flies."""

#: Five quadrotor-class UAVs (a 3-D double integrator: ‖u‖ ≤ 0.5 g, ‖ẋ‖ ≤ 50 ft/s) that
#: climb 700 ft on the way to a goal about 6300 ft off (tests set `sim.duration` as they need).
HOVER3 = {
    "name": "hover3",
    "world": {"dimension": 3},
    "sim": {"dt": 0.01, "duration": 400.0, "record_every": 5, "seed": 1},
    "swarm": {
        "model": "double-integrator",
        "count": 5,
        "spawn": {"center": [0.0, 0.0, 200.0], "radius": 150.0},
        "speed": 0.0,
        "c1": 0.01,
        "c3": 2000.0,
        "spacing": 100.0,
    },
    "vehicle": {"speed_range": [0.0, 50.0], "accel_max_g": 0.5},
    "controller": {"epsilon": 4.0, "boundary_layer": 2.0},
    "mission": {
        "start": [0.0, 0.0, 200.0],
        "goal": [6000.0, 2000.0, 900.0],
        "speed": 30.0,
        "max_correction": 15.0,
        "goal_tolerance": 200.0,
    },
    "planner": {"turn_radius": 1500.0, "max_climb_deg": 10.0},
}
