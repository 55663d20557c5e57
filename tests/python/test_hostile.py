"""Hostile arguments for every binding of swarmsmc._core and the thin Python wrappers
around them: wrong dtypes (object, str, complex, bool, datetime), wrong shapes, empty
arrays, NaN/inf, None, wrong scalar types, negative/zero sizes, degenerate polygons,
huge step or agent counts, and broken Simulator configuration dicts.

The contract (SPEC.md "Errors"): every bad input raises a Python exception
(ScenarioError, TypeError, OverflowError, ...), never a raw Rust panic
(pyo3_runtime.PanicException, a BaseException), never an abort, never silent NaN.
Array layout must not matter: Fortran-ordered, strided, reversed, byte-swapped,
read-only and zero-stride views give exactly the C-contiguous float64 results.

Cases that could hang or exhaust the machine run in a subprocess with a timeout and an
address-space limit."""

import math
import resource
import subprocess
import sys
import textwrap
import warnings

import numpy as np
import pytest
import swarmsmc as sw
from swarmsmc import _core
from swarmsmc.simulate import build

# Exceptions a bad argument may raise. SimulationError (a RuntimeError) is not in the
# list: bad input must be caught before integration starts.
ALLOWED = (ValueError, TypeError, OverflowError, IndexError, KeyError)


def check_raises(fn, allowed=ALLOWED):
    """Calls fn(); it must raise one of `allowed`, and neither a panic nor a BaseException."""
    try:
        with warnings.catch_warnings():
            # A conversion warning (e.g. ComplexWarning) must not be the only signal:
            # the call must fail with the warnings filter at its default too.
            warnings.simplefilter("ignore")
            out = fn()
    except BaseException as e:  # noqa: BLE001 - PanicException derives from BaseException
        name = type(e).__name__
        assert name != "PanicException", f"raw Rust panic: {e}"
        assert isinstance(e, allowed), f"{name}: {e}"
        assert str(e), f"{name} without a message"
        return e
    pytest.fail(f"no exception; returned {type(out).__name__}: {_short(out)}")


def call_clean(fn):
    """Calls fn(); any exception it raises must be an ordinary one (not a panic)."""
    try:
        return fn(), None
    except BaseException as e:  # noqa: BLE001
        assert type(e).__name__ != "PanicException", f"raw Rust panic: {e}"
        assert isinstance(e, Exception), f"{type(e).__name__}: {e}"
        return None, e


def _short(x):
    s = repr(x)
    return s if len(s) < 200 else s[:197] + "..."


# ----------------------------------------------------------------------------------
# fixtures as module constants (cheap to build, reused by the parametrised cases)
# ----------------------------------------------------------------------------------
POT = sw.SwarmPotential(c1=0.01, c2=20.0, c3=1e4)
X5 = np.array([[0.0, 0.0], [300.0, 10.0], [-120.0, 250.0], [40.0, -310.0], [500.0, 480.0]])
V5 = np.array([[1.0, 0.0], [0.0, 2.0], [-1.0, 1.0], [3.0, -1.0], [0.5, 0.5]])
FORM_D = np.array([[0.0, 100.0, 150.0], [100.0, 0.0, 120.0], [150.0, 120.0, 0.0]])
CIRCLE = sw.Circle((10.0, -5.0), 50.0)
CONCAVE = sw.Polygon([[0, 0], [300, 0], [300, 100], [100, 100], [100, 400], [0, 400]])
ELLIPSE = sw.Ellipse((0.0, 0.0), (80.0, 30.0), 0.4)
SHAPES = {"circle": CIRCLE, "polygon": CONCAVE, "ellipse": ELLIPSE}
QUERY = np.array([[500.0, 500.0], [20.0, 0.0], [150.0, 150.0], [-90.0, 10.0], [0.0, 0.0]])
WAYPOINTS = np.array([[0.0, 0.0], [3000.0, 0.0], [3000.0, 2500.0], [6000.0, 4000.0]])

# Array-taking entry points: (kind of argument, call with the argument, a valid value).
# kind: "points" (M, 2), "pair" (2,), "square" (N, N), "vector" (M,) with M obstacles.
ARRAY_ARGS = {
    "SwarmPotential.gradient": ("points", lambda a: POT.gradient(a), X5),
    "SwarmPotential.energy": ("points", lambda a: POT.energy(a), X5),
    "SwarmPotential.gradient_rate.X": ("points", lambda a: POT.gradient_rate(a, V5), X5),
    "SwarmPotential.gradient_rate.V": ("points", lambda a: POT.gradient_rate(X5, a), V5),
    "SwarmPotential.formation": ("square", lambda a: sw.SwarmPotential.formation(a), FORM_D),
    "Polygon": ("points", lambda a: sw.Polygon(a).vertices, CONCAVE.vertices),
    "Circle.center": ("pair", lambda a: sw.Circle(a, 5.0).center, np.array([1.0, 2.0])),
    "Ellipse.center": (
        "pair",
        lambda a: sw.Ellipse(a, (3.0, 1.0)).center,
        np.array([1.0, 2.0]),
    ),
    "Ellipse.semi_axes": (
        "pair",
        lambda a: sw.Ellipse((0.0, 0.0), a).semi_axes,
        np.array([3.0, 1.0]),
    ),
    "aggregate.X0": ("points", lambda a: sw.aggregate(a, POT, steps=3), X5),
    "aggregate.v_cmd": (
        "pair",
        lambda a: sw.aggregate(X5, POT, v_cmd=a, steps=3),
        np.array([1.0, -2.0]),
    ),
    "obstacle_potential.P": (
        "points",
        lambda a: sw.obstacle_potential(a, [CIRCLE, CONCAVE]),
        QUERY,
    ),
    "obstacle_potential.eta": (
        "vector",
        lambda a: sw.obstacle_potential(QUERY, [CIRCLE, CONCAVE], eta=a),
        np.array([1e9, 2e9]),
    ),
    "obstacle_potential.influence": (
        "vector",
        lambda a: sw.obstacle_potential(QUERY, [CIRCLE, CONCAVE], influence=a),
        np.array([400.0, 300.0]),
    ),
    "round_path.waypoints": ("points", lambda a: sw.round_path(a, 800.0), WAYPOINTS),
}
for _name, _shape in SHAPES.items():
    for _meth in ("distance", "closest_points", "contains", "normals"):
        ARRAY_ARGS[f"{_name}.{_meth}"] = (
            "points",
            (lambda s, m: lambda a: getattr(s, m)(a))(_shape, _meth),
            QUERY,
        )


def _bad_dtype_values(valid):
    """Arrays of the valid shape but a wrong dtype, and non-array junk."""
    v = np.asarray(valid, dtype=float)
    obj_str = v.astype(object)
    obj_str.flat[0] = "a"
    obj_none = v.astype(object)
    obj_none.flat[-1] = None
    obj_list = v.astype(object)
    obj_list.flat[0] = [1.0, 2.0]
    return {
        "object-with-str": obj_str,
        "object-with-None": obj_none,
        "object-with-list": obj_list,
        "str-array-numeric": v.astype(str),
        "str-array-text": np.full(v.shape, "x"),
        "bytes-array": v.astype("S8"),
        "complex": v + 1j,
        "bool": v > 0,
        "datetime64": np.zeros(v.shape, dtype="datetime64[s]"),
        "str": "abc",
        "None": None,
        "dict": {"x": 1.0},
        "set": {1.0, 2.0},
        "object": object(),
        "int-beyond-float": [[10**400, 0]] if v.ndim == 2 else [10**400, 0],
    }


def _bad_value_values(kind, valid):
    """Arrays of the valid dtype with NaN/inf entries or the wrong shape."""
    v = np.asarray(valid, dtype=float)
    out = {}
    for label, x in (("nan", math.nan), ("inf", math.inf), ("-inf", -math.inf)):
        for where in ("first", "last"):
            a = v.copy()
            a.flat[0 if where == "first" else -1] = x
            out[f"{label}-{where}"] = a
    if kind == "points":
        out.update(
            {
                "shape-(M,)": v[:, 0].copy(),
                # (M, 3) is a 3-D swarm's points for SwarmPotential (issue 27): 4 columns
                # are wrong for every points argument.
                "shape-(M,4)": np.c_[v, v],
                "shape-(M,1)": v[:, :1].copy(),
                "shape-(M,2,1)": v[:, :, None].copy(),
                "scalar": 5.0,
                "ragged": [[1.0, 2.0], [3.0]],
            }
        )
    elif kind == "pair":
        out.update(
            {
                "shape-(3,)": np.r_[v, 1.0],
                "shape-(1,)": v[:1].copy(),
                "shape-(0,)": np.zeros(0),
                "shape-(1,2)": v[None, :].copy(),
                "scalar": 5.0,
            }
        )
    elif kind == "square":
        n = len(v)
        out.update(
            {
                "shape-(N,N+1)": np.c_[v, np.ones(n)],
                "shape-(N,)": v[0].copy(),
                "shape-(N,N,1)": v[:, :, None].copy(),
                "asymmetric": v + np.triu(np.ones_like(v), 1),
                "negative": -v,
                "zero-off-diagonal": np.zeros_like(v),
                "scalar": 5.0,
            }
        )
    elif kind == "vector":
        out.update(
            {
                "too-long": np.r_[v, 1.0],
                "too-short": v[:1].copy(),
                "negative": -v,
                "zero": np.zeros_like(v),
                "shape-(M,1)": v[:, None].copy(),
            }
        )
    return out


# Arguments where None means "use the default".
NONE_IS_DEFAULT = {"aggregate.v_cmd", "obstacle_potential.eta", "obstacle_potential.influence"}
BAD_ARRAY_CASES = []
for _target, (_kind, _fn, _valid) in ARRAY_ARGS.items():
    for _label, _val in {**_bad_dtype_values(_valid), **_bad_value_values(_kind, _valid)}.items():
        if _label == "None" and _target in NONE_IS_DEFAULT:
            continue
        BAD_ARRAY_CASES.append(pytest.param(_fn, _val, id=f"{_target}-{_label}"))


@pytest.mark.parametrize("fn, value", BAD_ARRAY_CASES)
def test_bad_array_argument_raises(fn, value):
    """A wrong dtype, shape or a non-finite entry in any array argument is a clean error."""
    check_raises(lambda: fn(value))


def test_valid_array_arguments_pass():
    """The valid values used above are accepted (so the bad-value cases can fail)."""
    for name, (_kind, fn, valid) in ARRAY_ARGS.items():
        out, err = call_clean(lambda fn=fn, valid=valid: fn(valid))
        assert err is None, f"{name}: {err}"


# ----------------------------------------------------------------------------------
# layouts: non-contiguous, Fortran, reversed, byte-swapped, read-only, other dtypes
# ----------------------------------------------------------------------------------
def _layouts(valid):
    v = np.ascontiguousarray(valid, dtype=float)
    out = {"fortran": np.asfortranarray(v)}
    if v.ndim >= 1:
        big = np.zeros((2 * v.shape[0],) + v.shape[1:])
        big[::2] = v
        out["strided-rows"] = big[::2]
        rev = v[::-1].copy()
        out["reversed-view"] = rev[::-1]
    if v.ndim == 2:
        wide = np.zeros((v.shape[0], 3 * v.shape[1]))
        wide[:, ::3] = v
        out["strided-cols"] = wide[:, ::3]
        out["transposed-view"] = np.ascontiguousarray(v.T).T
    out["big-endian"] = v.astype(">f8")
    ro = v.copy()
    ro.flags.writeable = False
    out["read-only"] = ro
    out["list"] = v.tolist()
    if v.ndim == 2 and v.shape[1] == 2:
        out["tuple-of-tuples"] = tuple(tuple(r) for r in v.tolist())
    return out


def _same(a, b):
    """Exact equality of binding outputs (arrays, floats, tuples, shapes)."""
    if isinstance(a, tuple | list) and not isinstance(a, np.ndarray):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b, strict=True))
    if isinstance(a, sw.SwarmPotential):
        return repr(a) == repr(b) and _same(a.c2_matrix, b.c2_matrix)
    if a is None:
        return b is None
    return np.array_equal(np.asarray(a), np.asarray(b))


LAYOUT_CASES = []
for _target, (_kind, _fn, _valid) in ARRAY_ARGS.items():
    for _label, _val in _layouts(_valid).items():
        LAYOUT_CASES.append(pytest.param(_fn, _valid, _val, id=f"{_target}-{_label}"))


@pytest.mark.parametrize("fn, valid, variant", LAYOUT_CASES)
def test_array_layout_does_not_matter(fn, valid, variant):
    """Fortran, strided, reversed, big-endian, read-only and list inputs equal C-order."""
    ref = fn(np.ascontiguousarray(valid, dtype=float))
    got = fn(variant)
    assert _same(ref, got)


def test_zero_stride_and_integer_inputs_equal_float64():
    """Broadcast (zero-stride) and int/float32 arrays give the float64 results."""
    p = np.broadcast_to(np.array([120.0, -40.0]), (7, 2))
    assert p.strides[0] == 0
    for s in SHAPES.values():
        assert np.array_equal(s.distance(p), s.distance(np.ascontiguousarray(p)))
        assert np.array_equal(s.closest_points(p), s.closest_points(np.ascontiguousarray(p)))
    xi = np.array([[0, 0], [300, 10], [-120, 250]], dtype=np.int64)
    assert np.array_equal(POT.gradient(xi), POT.gradient(xi.astype(float)))
    x32 = X5.astype(np.float32)
    assert np.array_equal(POT.gradient(x32), POT.gradient(x32.astype(np.float64)))
    assert np.array_equal(
        sw.aggregate(x32, POT, steps=5), sw.aggregate(x32.astype(np.float64), POT, steps=5)
    )


def test_outputs_are_fresh_writable_c_arrays():
    """Outputs are C-contiguous float64 arrays that do not alias the input."""
    x = X5.copy()
    g = POT.gradient(x)
    assert g.dtype == np.float64 and g.flags.c_contiguous and g.flags.writeable
    g[:] = 1e9
    assert np.array_equal(x, X5)
    assert np.array_equal(POT.gradient(X5), POT.gradient(x))


# ----------------------------------------------------------------------------------
# empty inputs
# ----------------------------------------------------------------------------------
EMPTY = np.zeros((0, 2))


def _bound(shape, method, arg):
    """shape.method(arg), as a thunk."""
    return lambda: getattr(shape, method)(arg)


@pytest.mark.parametrize(
    "name, fn, shape",
    [
        ("gradient", lambda: POT.gradient(EMPTY), (0, 2)),
        ("gradient_rate", lambda: POT.gradient_rate(EMPTY, EMPTY), (0, 2)),
        ("aggregate", lambda: sw.aggregate(EMPTY, POT, steps=4), (5, 0, 2)),
        ("obstacle_potential", lambda: sw.obstacle_potential(EMPTY, [CIRCLE])[1], (0, 2)),
        ("obstacle_potential.energy", lambda: sw.obstacle_potential(EMPTY, [CIRCLE])[0], (0,)),
    ]
    + [
        (f"{n}.{m}", _bound(s, m, EMPTY), shp)
        for n, s in SHAPES.items()
        for m, shp in (
            ("distance", (0,)),
            ("contains", (0,)),
            ("closest_points", (0, 2)),
            ("normals", (0, 2)),
        )
    ],
)
def test_empty_point_arrays_give_empty_results(name, fn, shape):
    """(0, 2) inputs give empty results of the right shape, or a clean error."""
    out, err = call_clean(fn)
    if err is None:
        assert np.asarray(out).shape == shape, name
    else:
        assert isinstance(err, ValueError), f"{name}: {type(err).__name__}: {err}"


def test_empty_swarm_energy_is_zero():
    """J of an empty swarm is 0.0 (or a clean error), never NaN."""
    out, err = call_clean(lambda: POT.energy(EMPTY))
    assert err is not None or out == 0.0


@pytest.mark.parametrize(
    "fn",
    [
        lambda: sw.Polygon(EMPTY),
        lambda: sw.round_path(EMPTY, 800.0),
        lambda: sw.Circle(np.zeros(0), 1.0),
        lambda: sw.Ellipse((0.0, 0.0), np.zeros(0)),
        lambda: sw.aggregate(X5, POT, v_cmd=np.zeros(0), steps=2),
    ],
    ids=["Polygon", "round_path", "Circle.center", "Ellipse.semi_axes", "aggregate.v_cmd"],
)
def test_empty_where_something_is_required_raises(fn):
    """Empty vertices, waypoints, centres or semi-axes are a clean error."""
    check_raises(fn)


def test_empty_swarm_with_huge_step_count_returns_promptly():
    """aggregate of 0 agents for 10**12 steps returns (empty) or errors at once, no hang."""
    out = run_isolated(
        """
        import numpy as np, swarmsmc as sw
        try:
            r = sw.aggregate(np.zeros((0, 2)), sw.SwarmPotential(), steps=10**12)
            print("shape", r.shape)
        except sw.ScenarioError as e:
            print("error", e)
        """,
        timeout=20,
    )
    assert out.startswith(("shape (1000000000001, 0, 2)", "error")), out


# ----------------------------------------------------------------------------------
# scalars: wrong types, NaN/inf, negative/zero
# ----------------------------------------------------------------------------------
NONNUM = {"None": None, "str": "1.0", "list": [1.0], "complex": 1j, "object": object()}
# For eta/influence, None (default) and a one-element list (one per obstacle) are valid.
NONNUM_PER_OBSTACLE = {"str": "1.0", "complex": 1j, "object": object(), "list-2": [1.0, 2.0]}
NONFINITE = {"nan": math.nan, "inf": math.inf, "-inf": -math.inf}
NONPOS = {"zero": 0.0, "neg-zero": -0.0, "negative": -1.0}

SCALAR_ARGS = {
    # name: (call with the scalar, which classes of values are bad)
    "SwarmPotential.c1": (lambda x: sw.SwarmPotential(c1=x), "num,fin,pos,bool"),
    "SwarmPotential.c2": (lambda x: sw.SwarmPotential(c2=x), "num,fin,pos,bool"),
    "SwarmPotential.c3": (lambda x: sw.SwarmPotential(c3=x), "num,fin,pos,bool"),
    "with_spacing.delta": (lambda x: sw.SwarmPotential.with_spacing(x), "num,fin,pos,bool"),
    "with_spacing.c1": (lambda x: sw.SwarmPotential.with_spacing(100.0, c1=x), "num,fin,pos"),
    "with_spacing.c3": (lambda x: sw.SwarmPotential.with_spacing(100.0, c3=x), "num,fin,pos"),
    "formation.c1": (lambda x: sw.SwarmPotential.formation(FORM_D, c1=x), "num,fin,pos"),
    "formation.c3": (lambda x: sw.SwarmPotential.formation(FORM_D, c3=x), "num,fin,pos"),
    "Circle.radius": (lambda x: sw.Circle((0.0, 0.0), x), "num,fin,pos,bool"),
    "Ellipse.angle": (lambda x: sw.Ellipse((0.0, 0.0), (3.0, 1.0), x), "num,fin"),
    "aggregate.dt": (lambda x: sw.aggregate(X5, POT, dt=x, steps=3), "num,fin,pos,bool"),
    "aggregate.steps": (lambda x: sw.aggregate(X5, POT, steps=x), "num,neg,float"),
    "aggregate.integrator": (lambda x: sw.aggregate(X5, POT, steps=3, integrator=x), "str"),
    "aggregate.eta": (
        lambda x: sw.aggregate(X5, POT, steps=3, obstacles=[CIRCLE], eta=x),
        "per,fin,pos",
    ),
    "aggregate.influence": (
        lambda x: sw.aggregate(X5, POT, steps=3, obstacles=[CIRCLE], influence=x),
        "per,fin,pos",
    ),
    "obstacle_potential.eta": (
        lambda x: sw.obstacle_potential(QUERY, [CIRCLE], eta=x),
        "per,fin,pos",
    ),
    "obstacle_potential.influence": (
        lambda x: sw.obstacle_potential(QUERY, [CIRCLE], influence=x),
        "per,fin,pos",
    ),
    "round_path.turn_radius": (lambda x: sw.round_path(WAYPOINTS, x), "num,fin,pos"),
    "round_path.spacing": (lambda x: sw.round_path(WAYPOINTS, 800.0, x), "num,fin,pos"),
}


def _scalar_values(classes):
    out = {}
    for c in classes.split(","):
        if c == "num":
            out.update(NONNUM)
        elif c == "per":
            out.update(NONNUM_PER_OBSTACLE)
        elif c == "fin":
            out.update(NONFINITE)
        elif c == "pos":
            out.update(NONPOS)
        elif c == "bool":
            out.update({"True": True, "False": False})
        elif c == "neg":
            out.update({"-1": -1, "min-int64": -(2**63)})
        elif c == "float":
            out.update({"1.5": 1.5, "nan": math.nan, "2**64": 2**64, "str": "10"})
        elif c == "str":
            out.update({"unknown": "rk5", "empty": "", "None": None, "int": 4, "upper": "RK4 "})
    return out


BAD_SCALAR_CASES = [
    pytest.param(fn, v, id=f"{name}-{label}")
    for name, (fn, classes) in SCALAR_ARGS.items()
    for label, v in _scalar_values(classes).items()
]


@pytest.mark.parametrize("fn, value", BAD_SCALAR_CASES)
def test_bad_scalar_argument_raises(fn, value):
    """A wrong type, NaN/inf, zero/negative size or bool scalar is a clean error."""
    check_raises(lambda: fn(value))


@pytest.mark.parametrize(
    "obstacles",
    ["abc", 5, True, [5], [None], [CIRCLE, "x"], [[0.0, 0.0]], {"a": CIRCLE}, [POT]],
    ids=["str", "int", "bool", "[int]", "[None]", "[shape,str]", "[list]", "dict", "[pot]"],
)
def test_bad_obstacle_sequences_raise(obstacles):
    """Obstacles that are not a sequence of shapes are a clean error, in both entry points."""
    check_raises(lambda: sw.aggregate(X5, POT, steps=2, obstacles=obstacles))
    check_raises(lambda: sw.obstacle_potential(QUERY, obstacles))


@pytest.mark.parametrize("pot", [None, "pot", CIRCLE, 1.0], ids=["None", "str", "shape", "float"])
def test_aggregate_potential_must_be_a_swarm_potential(pot):
    """aggregate's potential argument must be a SwarmPotential."""
    check_raises(lambda: sw.aggregate(X5, pot, steps=2))


def test_formation_for_another_swarm_size_raises():
    """A formation for 3 agents applied to 5 positions is a clean error."""
    f = sw.SwarmPotential.formation(FORM_D)
    check_raises(lambda: f.gradient(X5))
    check_raises(lambda: f.energy(X5))
    check_raises(lambda: sw.aggregate(X5, f, steps=2))


def test_gradient_rate_shape_mismatch_raises():
    """X and V of different lengths are a clean error."""
    check_raises(lambda: POT.gradient_rate(X5, V5[:3]))


# ----------------------------------------------------------------------------------
# huge requests
# ----------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "x0, steps",
    [(X5, 10**12), (X5, 2**63 - 1), (np.zeros((1, 2)), 10**15), (np.zeros((10**3, 2)), 10**10)],
    ids=["5x1e12", "5xint64max", "1x1e15", "1000x1e10"],
)
def test_aggregate_too_many_steps_is_a_memory_error(x0, steps):
    """N·steps beyond memory is a ScenarioError naming memory, raised before any work."""
    e = check_raises(lambda: sw.aggregate(x0, POT, steps=steps), allowed=sw.ScenarioError)
    assert "steps" in str(e) and ("memory" in str(e) or "GB" in str(e)), str(e)


def test_aggregate_steps_beyond_int64_is_overflow():
    """steps ≥ 2**63 is an OverflowError (or ScenarioError), not a wrap-around."""
    check_raises(lambda: sw.aggregate(X5, POT, steps=2**64))
    check_raises(lambda: sw.aggregate(X5, POT, steps=10**30))


def test_aggregate_allocation_failure_under_a_memory_limit_is_an_error():
    """An aggregate allocation refused by the OS (ulimit -v) is a ScenarioError, no abort."""
    out = run_isolated(
        """
        import numpy as np, swarmsmc as sw
        x = np.random.default_rng(0).normal(size=(10, 2)) * 100
        try:
            sw.aggregate(x, sw.SwarmPotential(), steps=10**8)   # 16 GB of output
            print("returned")
        except sw.ScenarioError as e:
            print("error", e)
        """,
        timeout=30,
        address_space=3 * 2**30,
    )
    assert out.startswith("error") and "steps" in out, out


def test_recording_allocation_failure_under_a_memory_limit_is_an_error():
    """A recording the OS refuses (ulimit -v) is a ScenarioError at construction, no abort."""
    out = run_isolated(
        """
        import swarmsmc as sw
        sc = sw.Scenario.builtin("tracking").replace(**{
            "sim.duration": 1.5e5, "sim.record_every": 1, "mission.goal": [1.0e7, 0.0]})
        try:
            sw.Simulator(sc)          # about 8 GB of recording, below the 16 GB cap
            print("constructed")
        except sw.ScenarioError as e:
            print("error", e)
        """,
        timeout=60,
        address_space=3 * 2**30,
    )
    assert out.startswith("error") and "record" in out, out


def test_huge_swarm_count_fails_fast():
    """swarm.count far beyond memory gives a ScenarioError within seconds, no hang."""
    out = run_isolated(
        """
        import swarmsmc as sw
        try:
            # Validation may refuse it already (swarm.count is capped), or the run.
            sc = sw.Scenario.builtin("aggregation").replace(**{
                "swarm.count": 10**9, "sim.duration": 1.0})
            sw.simulate(sc)
            print("returned")
        except sw.ScenarioError as e:
            print("error", e)
        """,
        timeout=20,
        address_space=4 * 2**30,
    )
    assert out.startswith("error"), out


@pytest.mark.parametrize(
    "overrides",
    [
        {"sim.duration": 1e12, "sim.dt": 1e-3},
        {"sim.duration": 1e300},
        {"sim.dt": 1e-300, "sim.duration": 1.0},
        {"sim.duration": 1e9, "sim.record_every": 1},
    ],
    ids=["1e15-steps", "duration-1e300", "dt-1e-300", "record-every-1"],
)
def test_too_long_runs_are_rejected_up_front(overrides):
    """Durations whose step count or recording cannot fit are a ScenarioError at once
    (the step count when the scenario is made, the recording when the Simulator is)."""
    sc = sw.Scenario.builtin("tracking")
    check_raises(lambda: sw.Simulator(sc.replace(**overrides)), allowed=sw.ScenarioError)


def test_round_path_too_fine_is_rejected():
    """A sampling that would produce > 10**7 points is a ScenarioError, not a huge array."""
    check_raises(lambda: sw.round_path([[0.0, 0.0], [1e12, 0.0]], 800.0, 1.0))
    check_raises(lambda: sw.round_path([[0.0, 0.0], [1e300, 0.0]], 800.0, 1.0))


# ----------------------------------------------------------------------------------
# degenerate and extreme geometry
# ----------------------------------------------------------------------------------
DEGENERATE_POLYGONS = {
    "two-points": [[0, 0], [1, 1]],
    "collinear": [[0, 0], [1, 1], [2, 2]],
    "collinear-4": [[0, 0], [1, 0], [2, 0], [3, 0]],
    "all-same": [[5, 5]] * 6,
    "repeated-to-2": [[0, 0], [0, 0], [1, 0], [1, 0]],
    "bowtie": [[0, 0], [1, 1], [1, 0], [0, 1]],
    "figure-eight": [[0, 0], [2, 2], [4, 0], [4, 2], [2, 0], [0, 2]],
    "spike-back": [[0, 0], [2, 0], [2, 2], [2, -1]],
    "touching-vertex": [[0, 0], [4, 0], [2, 2], [3, 3], [1, 3], [2, 2]],
    "overlapping-edge": [[0, 0], [4, 0], [4, 2], [2, 2], [2, 0], [1, 0], [1, 2], [0, 2]],
    "zero-area-sliver": [[0, 0], [1, 0], [2, 0], [1, 0]],
    "overflow-area": [[0, 0], [1e308, 0], [0, 1e308]],
    "underflow-area": [[0, 0], [1e-300, 0], [0, 1e-300]],
    "subnormal": [[0, 0], [5e-324, 0], [0, 5e-324]],
    "closed-bowtie": [[0, 0], [1, 1], [1, 0], [0, 1], [0, 0]],
}


@pytest.mark.parametrize("verts", DEGENERATE_POLYGONS.values(), ids=DEGENERATE_POLYGONS.keys())
def test_degenerate_polygons_raise(verts):
    """Too few points, zero area or self-intersection is a ScenarioError from Polygon()."""
    check_raises(lambda: sw.Polygon(np.asarray(verts, dtype=float)), allowed=sw.ScenarioError)


def test_folded_spike_polygon_is_rejected_or_whole():
    """A zero-width spike (vertex 3 = midpoint of edge 1-2) is rejected or kept whole."""
    v = np.array([[85740.4, 3358.6], [88037.0, 115.2], [91668.8, 529.8], [89852.9, 322.5]])
    poly, err = call_clean(lambda: sw.Polygon(v))
    if err is not None:
        assert isinstance(err, sw.ScenarioError), err
        return
    d = poly.distance(v)
    assert np.all(d == 0.0), f"vertices {v[d > 0].tolist()} are {d[d > 0]} ft outside the polygon"
    assert np.all(poly.contains(v))


EXTREME_SHAPES = {
    "circle-huge": lambda: sw.Circle((1e308, 1e308), 1e308),
    "circle-tiny": lambda: sw.Circle((0.0, 0.0), 5e-324),
    "circle-far": lambda: sw.Circle((1e300, -1e300), 1.0),
    "ellipse-huge": lambda: sw.Ellipse((0.0, 0.0), (1e308, 1e308)),
    "ellipse-ratio": lambda: sw.Ellipse((0.0, 0.0), (1e300, 1e-300)),
    "ellipse-angle-1e300": lambda: sw.Ellipse((0.0, 0.0), (3.0, 1.0), 1e300),
    "polygon-thin": lambda: sw.Polygon([[0, 0], [1, 0], [0.5, 1e-12]]),
    "polygon-big": lambda: sw.Polygon([[0, 0], [1e150, 0], [0, 1e150]]),
    "polygon-concave-far": lambda: sw.Polygon(
        np.array([[0, 0], [3, 0], [3, 1], [1, 1], [1, 4], [0, 4]]) + 1e15
    ),
}
EXTREME_QUERIES = np.array(
    [
        [1e308, 1e308],
        [-1e308, -1e308],
        [1e308, -1e308],
        [1e300, 0.0],
        [1e200, -1e200],
        [1e155, 1e155],
        [0.0, 0.0],
        [1e-200, 0.0],
        [5e-324, 5e-324],
        [1.0, 1.0],
    ]
)
ORDINARY_SHAPES = {
    "circle": lambda: CIRCLE,
    "concave-polygon": lambda: CONCAVE,
    "ellipse": lambda: ELLIPSE,
    "square": lambda: sw.Polygon([[0, 0], [1, 0], [1, 1], [0, 1]]),
}


@pytest.mark.parametrize(
    "make", {**EXTREME_SHAPES, **ORDINARY_SHAPES}.values(), ids=[*EXTREME_SHAPES, *ORDINARY_SHAPES]
)
@pytest.mark.parametrize("method", ["distance", "closest_points", "normals", "contains"])
def test_extreme_finite_queries_never_panic_or_give_nan(make, method):
    """Finite shapes and finite points up to ±1e308: a clean error or NaN-free results."""
    shape, err = call_clean(make)
    if err is not None:
        assert isinstance(err, ValueError), err
        return
    out, err = call_clean(lambda: getattr(shape, method)(EXTREME_QUERIES))
    if err is not None:
        assert isinstance(err, ValueError), err
        return
    out = np.asarray(out)
    bad = ~np.isfinite(out) if out.dtype.kind == "f" else np.zeros(out.shape, bool)
    rows = sorted({int(i) for i in np.argwhere(bad)[:, 0]}) if bad.any() else []
    assert not rows, f"non-finite {method} for points {EXTREME_QUERIES[rows].tolist()}: {out[rows]}"


@pytest.mark.parametrize("eps", [1e-100, 1e-160, 1e-200, 1e-300, 5e-324])
def test_circle_closest_point_near_centre_is_on_the_circle(eps):
    """A point a hair off the centre projects onto the circle, not to NaN."""
    c = sw.Circle((0.0, 0.0), 2.0)
    q = c.closest_points(np.array([[eps, 0.0], [0.0, eps], [-eps, -eps]]))
    assert np.all(np.isfinite(q)), q
    assert np.allclose(np.hypot(q[:, 0], q[:, 1]), 2.0, rtol=0, atol=1e-12), q


def test_swarm_potential_on_extreme_positions_is_not_nan():
    """The gradient of far-apart or coincident agents is finite; J is never NaN."""
    for x in (
        np.array([[0.0, 0.0], [1e300, 1e300]]),
        np.array([[-1e308, 0.0], [1e308, 0.0]]),
        np.array([[0.0, 0.0], [1e-300, 0.0]]),
        np.zeros((4, 2)),
    ):
        g, err = call_clean(lambda x=x: POT.gradient(x))
        if err is None:
            assert np.all(np.isfinite(g)), (x.tolist(), g)
        e, err = call_clean(lambda x=x: POT.energy(x))
        if err is None:
            assert not math.isnan(e), x.tolist()


def test_aggregate_that_diverges_raises_simulation_error():
    """An unstable step size gives SimulationError naming the time, not NaN positions."""
    pot = sw.SwarmPotential(c1=1e3, c2=2e3, c3=1e4)
    e = check_raises(lambda: sw.aggregate(X5, pot, dt=1e3, steps=200), allowed=sw.SimulationError)
    assert "t =" in str(e)


# ----------------------------------------------------------------------------------
# the core Simulator: config dicts, step(), fail()
# ----------------------------------------------------------------------------------
def _cfg(name):
    sc = sw.Scenario.builtin(name).replace(**{"sim.duration": 1.0})
    return build(sc)[0]


CFG = {name: _cfg(name) for name in ("tracking", "foraging", "aggregation")}
# Keys that may legitimately be absent (None: not given).
OPTIONAL_KEYS = {"formation", "goal"}


MISSING_CASES = [
    pytest.param(name, key, id=f"{name}-{key}")
    for name, cfg in CFG.items()
    for key in cfg
    if key not in OPTIONAL_KEYS
]


@pytest.mark.parametrize("name, key", MISSING_CASES)
def test_simulator_config_missing_key_raises(name, key):
    """Each required key missing from the core config is a ScenarioError naming it."""
    cfg = dict(CFG[name])
    del cfg[key]
    e = check_raises(lambda: _core.Simulator(cfg), allowed=sw.ScenarioError)
    assert key in str(e), str(e)


@pytest.mark.parametrize(
    "name, key",
    [(n, k) for n, c in CFG.items() for k in c["guidance"]],
    ids=[f"{n}-guidance.{k}" for n, c in CFG.items() for k in c["guidance"]],
)
def test_simulator_config_missing_guidance_key_raises(name, key):
    """Each key missing from the guidance sub-dict is a ScenarioError."""
    cfg = dict(CFG[name])
    cfg["guidance"] = {k: v for k, v in cfg["guidance"].items() if k != key}
    check_raises(lambda: _core.Simulator(cfg), allowed=sw.ScenarioError)


WRONG_TYPES = {"object": object(), "str": "not-a-valid-value", "dict": {"x": 1}, "set": {1}}
WRONG_TYPE_CASES = [
    pytest.param(name, key, v, id=f"{name}-{key}-{label}")
    for name, cfg in CFG.items()
    for key in cfg
    for label, v in WRONG_TYPES.items()
]


@pytest.mark.parametrize("name, key, value", WRONG_TYPE_CASES)
def test_simulator_config_wrong_type_raises(name, key, value):
    """A value of the wrong type under any config key is a clean error at construction."""
    cfg = dict(CFG[name])
    cfg[key] = value
    check_raises(lambda: _core.Simulator(cfg))


NUMERIC_KEYS = [
    "dt",
    "duration",
    "c1",
    "c2",
    "c3",
    "v_min",
    "v_max",
    "u1_max",
    "u2_max",
    "boundary_layer",
    "epsilon",
    "goal_tolerance",
    "collision_distance",
]
NAN_CASES = [
    pytest.param(name, key, v, id=f"{name}-{key}-{label}")
    for name in CFG
    for key in NUMERIC_KEYS
    for label, v in NONFINITE.items()
] + [
    pytest.param(name, f"guidance.{key}", v, id=f"{name}-guidance.{key}-{label}")
    for name, cfg in CFG.items()
    for key, val in cfg["guidance"].items()
    if isinstance(val, float)
    for label, v in NONFINITE.items()
]


@pytest.mark.parametrize("name, key, value", NAN_CASES)
def test_simulator_config_non_finite_number_raises_at_construction(name, key, value):
    """NaN/±inf in any numeric config value is a ScenarioError from the constructor."""
    cfg = dict(CFG[name])
    if key.startswith("guidance."):
        cfg["guidance"] = dict(cfg["guidance"])
        cfg["guidance"][key.split(".", 1)[1]] = value
    else:
        cfg[key] = value
    check_raises(lambda: _core.Simulator(cfg), allowed=sw.ScenarioError)


@pytest.mark.parametrize(
    "key, value",
    [
        ("positions", np.zeros((0, 2))),
        ("positions", np.array([[0.0, np.nan]] * 6)),
        ("speeds", np.full(5, 200.0)),
        ("speeds", np.full(6, 1e6)),
        ("headings", np.full(7, 0.0)),
        ("phases", np.zeros((3, 2))),
        ("record_every", 0),
        ("record_every", -5),
        ("record_every", 2.5),
        ("record_every", 2**70),
        ("dt", 0.0),
        ("dt", -0.01),
        ("duration", -1.0),
        ("model", "rocket"),
        ("integrator", "rk45"),
        ("switching", "relay"),
        ("gain", "best"),
        ("gain", -1.0),
        ("gain", math.nan),
        ("v_min", 400.0),
        ("formation", np.full((7, 7), 100.0)),
        ("formation", np.full((6, 5), 100.0)),
        ("failures", [(99, 1.0)]),
        ("failures", [(-1, 1.0)]),
        ("failures", [(0, -1.0)]),
        ("failures", [(0, math.nan)]),
        ("failures", [(0,)]),
        ("failures", [("a", 1.0)]),
        ("failures", [(2**70, 1.0)]),
        ("failures", [None]),
        ("obstacles", [1]),
        ("obstacles", [{}]),
        ("obstacles", [{"shape": CIRCLE}]),
        ("obstacles", [{"shape": 5, "eta": 1.0, "influence": 1.0, "reshape": True}]),
        (
            "obstacles",
            [{"shape": CIRCLE, "eta": -1.0, "influence": 1.0, "reshape": True}],
        ),
        (
            "obstacles",
            [
                {
                    "shape": CIRCLE,
                    "eta": 1.0,
                    "influence": 1.0,
                    "reshape": True,
                    "appear_at": -3.0,
                }
            ],
        ),
        (
            "obstacles",
            [
                {
                    "shape": CIRCLE,
                    "eta": 1.0,
                    "influence": 1.0,
                    "reshape": "yes",
                }
            ],
        ),
        (
            "obstacles",
            [
                {
                    "shape": CIRCLE,
                    "eta": 1.0,
                    "influence": 1.0,
                    "reshape": True,
                    "appear_at": 1.0,
                    "detect_range": -1.0,
                }
            ],
        ),
        ("guidance", {"kind": "teleport"}),
        ("guidance", None),
        ("guidance", []),
    ],
    ids=lambda v: _short(v)[:40],
)
def test_simulator_config_bad_values_raise(key, value):
    """Bad values in the tracking config (sizes, choices, failures, obstacles) raise."""
    cfg = dict(CFG["tracking"])
    cfg[key] = value
    check_raises(lambda: _core.Simulator(cfg))


@pytest.mark.parametrize(
    "config", [None, [], "cfg", 5, {}], ids=["None", "list", "str", "int", "{}"]
)
def test_simulator_config_not_a_full_dict_raises(config):
    """A config that is not a dict (or is empty) is a clean error."""
    check_raises(lambda: _core.Simulator(config))


def _fresh():
    return _core.Simulator(CFG["tracking"])


@pytest.mark.parametrize(
    "call",
    [
        lambda s: s.step(-1),
        lambda s: s.step(-(2**63)),
        lambda s: s.step(2**64),
        lambda s: s.step(None),
        lambda s: s.step(1.5),
        lambda s: s.step("10"),
        lambda s: s.fail(-1),
        lambda s: s.fail(99),
        lambda s: s.fail(6),
        lambda s: s.fail(2**63 - 1),
        lambda s: s.fail(2**64),
        lambda s: s.fail(None),
        lambda s: s.fail(0.5),
    ],
    ids=[
        "step(-1)",
        "step(-2**63)",
        "step(2**64)",
        "step(None)",
        "step(1.5)",
        "step('10')",
        "fail(-1)",
        "fail(99)",
        "fail(6)",
        "fail(2**63-1)",
        "fail(2**64)",
        "fail(None)",
        "fail(0.5)",
    ],
)
def test_simulator_bad_step_and_fail_arguments_raise(call):
    """step()/fail() with negative, out-of-range or non-integer arguments raise cleanly."""
    s = _fresh()
    s.step(3)
    check_raises(lambda: call(s))
    # ... and leave the simulator usable and unchanged.
    assert s.steps_taken == 3 and all(s.active)
    assert s.step(2) == 2


def test_wrapper_simulator_bad_arguments_raise():
    """The Python Simulator wrapper passes fail(-1)/fail(99)/step(-1) errors through."""
    sim = sw.Simulator(sw.Scenario.builtin("tracking").replace(**{"sim.duration": 1.0}))
    for call in (lambda: sim.step(-1), lambda: sim.fail(-1), lambda: sim.fail(99)):
        check_raises(call, allowed=sw.ScenarioError)
    assert sim.time == 0.0


def test_simulator_survives_failing_every_uav_and_stepping_past_the_end():
    """Failing all UAVs (twice), then stepping far past the end, stays clean and finite."""
    s = _fresh()
    s.step(10)
    for i in range(6):
        s.fail(i)
        _, err = call_clean(lambda i=i: s.fail(i))
    assert not any(s.active)
    _, err = call_clean(lambda: s.step(2**62))
    assert err is None or isinstance(err, sw.SimulationError), err
    assert s.step(10**6) == 0 and s.done
    rec = s.recorded()
    # With no UAV left there is no SGC: NaN there, never the origin (a false tracking
    # error); everything else stays finite.
    none_left = ~rec["active"].any(axis=1)
    assert none_left[-1] and np.isnan(rec["sgc"][none_left]).all()
    rec["sgc"] = rec["sgc"][~none_left]
    # A UAV out of the swarm has no SGC estimate: NaN exactly there.
    est = rec.pop("sgc_estimates")
    assert np.isfinite(est[rec["active"]]).all() and np.isnan(est[~rec["active"]]).all()
    for k, v in rec.items():
        if v.dtype.kind == "f":
            assert np.all(np.isfinite(v)), k


# ----------------------------------------------------------------------------------
# Python-layer entry points that take files and names
# ----------------------------------------------------------------------------------
def test_result_load_of_garbage_raises(tmp_path):
    """Result.load of a missing, empty, non-npz or foreign npz file raises cleanly."""
    empty = tmp_path / "empty.npz"
    empty.write_bytes(b"")
    text = tmp_path / "text.npz"
    text.write_text("hello")
    foreign = tmp_path / "foreign.npz"
    np.savez(foreign, a=np.arange(3))
    for p in (tmp_path / "missing.npz", empty, text, foreign, tmp_path):
        check_raises(
            lambda p=p: sw.Result.load(p), allowed=(ValueError, OSError, KeyError, EOFError)
        )


@pytest.mark.parametrize(
    "name",
    ["", "no-such-scenario", "../tracking", None, 5],
    ids=["empty", "unknown", "..", "None", "int"],
)
def test_unknown_scenario_names_raise(name):
    """simulate/builtin of an unknown name (or a non-string) is a clean error."""
    check_raises(lambda: sw.Scenario.builtin(name), allowed=(sw.ScenarioError, TypeError))


@pytest.mark.parametrize(
    "overrides",
    [
        {"no.such.key": 1},
        {"sim.dt": "fast"},
        {"sim.dt": math.nan},
        {"obstacle[99].radius": 1.0},
        {"sim..dt": 1.0},
        {"swarm.count": -3},
    ],
    ids=["unknown", "str", "nan", "index", "empty-part", "negative"],
)
def test_bad_overrides_raise(overrides):
    """replace() with unknown keys, bad indices or bad values is a ScenarioError."""
    sc = sw.Scenario.builtin("tracking")
    check_raises(lambda: sc.replace(**overrides), allowed=sw.ScenarioError)


@pytest.mark.parametrize(
    "grid, needle",
    [({"nope.key": [1.0]}, "nope"), ({"controller.boundary_layer": [-1.0]}, "boundary_layer")],
    ids=["unknown-key", "bad-value"],
)
def test_sweep_with_bad_grid_fails_cleanly(grid, needle):
    """A bad sweep grid raises ScenarioError, or every row carries an error naming the key."""
    sc = sw.Scenario.builtin("tracking").replace(**{"sim.duration": 0.5})
    table, err = call_clean(lambda: sw.sweep(sc, seeds=[0, 1], grid=grid))
    if err is not None:
        assert isinstance(err, ValueError) and needle in str(err), err
        return
    rows = table.to_records()
    assert len(rows) == 2
    for r in rows:
        assert r["error"] and needle in r["error"], r


# ----------------------------------------------------------------------------------
# subprocess helper
# ----------------------------------------------------------------------------------
def run_isolated(code, timeout, address_space=None):
    """Runs `code` in a fresh interpreter; returns its stdout. Fails on timeout, on a
    signal (abort) or a non-zero exit, with the tail of stderr."""

    def limit():
        if address_space is not None:
            resource.setrlimit(resource.RLIMIT_AS, (address_space, address_space))

    try:
        p = subprocess.run(
            [sys.executable, "-c", textwrap.dedent(code)],
            capture_output=True,
            text=True,
            timeout=timeout,
            preexec_fn=limit,
        )
    except subprocess.TimeoutExpired:
        pytest.fail(f"no answer within {timeout} s (hang)")
    assert p.returncode == 0, f"exit {p.returncode}: {p.stderr[-2000:]}"
    return p.stdout.strip()
