"""A run as one offline HTML page: a hand-written canvas viewer (``replay.html``) fed
with the run's arrays as base64 float32 in the page itself. Nothing is fetched."""

from __future__ import annotations

import base64
import html
import json
import math
import re
import zlib
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from .. import _core
from .._incidents import _depth
from .._information import zone_shape
from ..physics import accel_limits, control_names
from .tracks import obstacle_tracks

SPEEDS = (0.25, 0.5, 1, 2, 5, 10, 20, 50, 100)


def _b64(a: np.ndarray, dtype) -> dict[str, Any]:
    """An array for the page: raw little-endian bytes, base64 (the page decodes it)."""
    b = np.ascontiguousarray(a, dtype=dtype).tobytes()
    return {"dtype": np.dtype(dtype).str[1:], "b64": base64.b64encode(b).decode("ascii")}


def _packed(a: np.ndarray) -> dict[str, Any]:
    """A (T, ...) float32 array for the page, lossless and small: each column's int32
    bit patterns differenced along time (when that packs smaller), the four byte planes
    split apart, then zlib. The page undoes the three steps (DecompressionStream)."""
    x = np.ascontiguousarray(a, dtype="<f4").reshape(len(a), -1)
    bits = x.view("<i4")
    best = None
    for delta in (False, True):
        v = np.diff(bits, axis=0, prepend=np.zeros((1, bits.shape[1]), "<i4")) if delta else bits
        planes = np.ascontiguousarray(v.view(np.uint8).reshape(-1, 4).T).tobytes()
        z = zlib.compress(planes, 6)
        if best is None or len(z) < len(best[1]):
            best = (delta, z)
    delta, z = best
    return {
        "dtype": "f4",
        "z": True,
        "delta": delta,
        "cols": int(x.shape[1]),
        "b64": base64.b64encode(z).decode("ascii"),
    }


def _shape_json(shape) -> dict[str, Any]:
    if isinstance(shape, _core.Circle):
        return {"type": "circle", "c": list(shape.center), "r": shape.radius}
    if isinstance(shape, _core.Ellipse):
        return {
            "type": "ellipse",
            "c": list(shape.center),
            "ab": list(shape.semi_axes),
            "angle": shape.angle,
        }
    v = np.asarray(shape.vertices, dtype=float)
    return {"type": "polygon", "v": v.tolist(), "c": v.mean(axis=0).tolist()}


def _obstacles(result) -> tuple[list[dict[str, Any]], list[np.ndarray]]:
    """The obstacles for the page, and their outlines' corners over the run (for the
    initial view)."""
    out, corners = [], []
    for o in obstacle_tracks(result):
        off = np.asarray(o["offset"], dtype=float).reshape(-1, 2)
        vis = np.asarray(o["visible"], dtype=bool)
        (x0, y0), (x1, y1) = o["shape"].aabb()
        reach = max(o["danger_radius"] or 0.0, 0.0)
        cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
        x0, x1 = min(x0, cx - reach), max(x1, cx + reach)
        y0, y1 = min(y0, cy - reach), max(y1, cy + reach)
        if off.size:
            corners.append(np.array([[x0, y0], [x1, y1]]) + off.min(axis=0))
            corners.append(np.array([[x0, y0], [x1, y1]]) + off.max(axis=0))
        moving = bool(np.any(off != 0.0))
        out.append(
            {
                "label": str(o["label"]),
                "kind": str(o["kind"]),
                "shape": _shape_json(o["shape"]),
                "size": float(max(x1 - x0, y1 - y0)),
                "danger_radius": o["danger_radius"],
                "popup": bool(o["popup"]),
                "offset": _packed(off) if moving else None,
                "visible": None if vis.all() else _b64(vis, "u1"),
            }
        )
    return out, corners


def _limits(sc) -> dict[str, Any]:
    """The limits drawn on the panel (None: not drawn)."""
    if sc is None:
        return {"u1": None, "u2": None, "V": None, "s": None}
    phi = sc["controller.boundary_layer"] if sc["controller.switching"] in ("sat", "tanh") else None
    return {
        "u1": accel_limits(sc._d)[0],
        "u2": accel_limits(sc._d)[1],
        "V": list(sc["vehicle.speed_range"]),
        "s": phi,
    }


def _events(result) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    events, ovals = [], []
    for v in result.popup_ovals():
        off = np.asarray(v["offset"], dtype=float).reshape(-1, 2)
        e = v["shape"]
        ovals.append(
            {
                "t": v["t"],
                "cx": e.center[0],
                "cy": e.center[1],
                "a": e.semi_axes[0],
                "b": e.semi_axes[1],
                "angle": e.angle,
                "reshaped": True,
                # a moving threat's oval moves with it (its translation at each frame)
                "offset": _packed(off) if np.any(off != 0.0) else None,
            }
        )
    for e in result.events:
        who = f" UAV {e.agent}" if e.agent is not None else ""
        d = e.detail
        if e.kind == "popup":
            what = f" {d.get('name', '')} detected"
        elif e.kind == "collision":
            what = f" with {d.get('name') or d.get('with', '')}"
            depth = _depth(e) if d.get("with") == "obstacle" else None
            if depth is not None:
                what += f" (inside it, {depth:.1f} ft deep at most)"
        elif e.kind == "goal":
            what = f" reached (distance {d.get('distance', math.nan):.0f} ft)"
        elif e.kind == "safety_infeasible":
            what = (
                f": no safe command for {d.get('steps', 0)} steps, up to "
                f"{d.get('violation', math.nan):.2f} ft/s² short"
            )
        else:
            what = ""
        events.append({"t": e.t, "kind": e.kind, "text": f"t = {e.t:.2f} s  {e.kind}{who}{what}"})
    return events, ovals


def _bounds(result, corners: list[np.ndarray]) -> list[float]:
    pts = [result.positions.reshape(-1, 2), result.reference, result.path.reshape(-1, 2)]
    pts += corners
    p = np.concatenate([np.asarray(a, dtype=float).reshape(-1, 2) for a in pts if np.size(a)])
    p = p[np.isfinite(p).all(axis=1)]
    if not p.size:
        return [-1.0, -1.0, 1.0, 1.0]
    lo, hi = p.min(axis=0), p.max(axis=0)
    return [float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1])]


def page_data(result, title: str | None = None) -> dict[str, Any]:
    """Everything the page draws, as JSON-ready values (arrays base64-encoded)."""
    T, N = result.positions.shape[:2]
    if T == 0:
        raise _core.ScenarioError("to_html: the run has no recorded frame")
    if getattr(result, "dimension", 2) == 3:
        return _page_data3d(result, title)
    sc = result._resolved_scenario()
    obstacles, corners = _obstacles(result)
    events, ovals = _events(result)
    s = np.hypot(result.sliding[..., 0], result.sliding[..., 1])
    name = sc.name if sc is not None else "swarmsmc run"
    return {
        "title": title or f"{name}: {N} UAVs, {T} frames",
        "subtitle": result.summary(),
        "T": int(T),
        "N": int(N),
        **_frames(result, result.positions, result.sgc, result.reference, s),
        # one polyline per path flown: `result.path` joins them with NaN rows, which JSON
        # cannot carry
        "paths": [q.tolist() for q in result.paths],
        "obstacles": obstacles,
        "ovals": ovals,
        "events": events,
        "limits": _limits(sc),
        "bounds": _bounds(result, corners),
        **_settings(result, sc),
    }


def _frames(result, pos, sgc, ref, s) -> dict[str, Any]:
    """The frames both the 2-D page and a 3-D run's top view draw, in x–y (`pos`, `sgc`
    and `ref` already planar; `s` the sliding variable's norm)."""
    return {
        "t": _b64(result.t, "<f8"),
        "pos": _packed(pos),
        "heading": _packed(result.headings),
        "V": _packed(result.speeds),
        "u1": _packed(result.controls[..., 0]),
        "u2": _packed(result.controls[..., 1]),
        "s": _packed(s),
        "active": _b64(result.active, "u1"),
        "sgc": _packed(sgc),
        "ref": _packed(ref),
    }


def _settings(result, sc) -> dict[str, Any]:
    """The replay speed, spacing, control names, information and marks of both pages."""
    dur = float(result.t[-1] - result.t[0])
    return {
        "speed": min(SPEEDS, key=lambda v: abs(v - dur / 60.0)) if dur > 0 else 1,
        "spacing": sc.spacing if sc is not None else None,
        "controls": list(control_names(sc["swarm.model"] if sc is not None else None)),
        **_information(result),
        **_marks(result, sc),
    }


def _thin(a: np.ndarray, n: int) -> np.ndarray:
    """At most about `n` rows of `a`, its first and last kept."""
    if len(a) <= n:
        return a
    return a[np.unique(np.r_[np.linspace(0, len(a) - 1, n).round().astype(int)])]


def _obstacles3d(result) -> tuple[list[dict[str, Any]], list[np.ndarray], list[dict[str, Any]]]:
    """A 3-D run's obstacles for the page: their footprints for the top view (as the
    2-D page draws its obstacles, moving and appearing as the tracks say), their
    corners over the run, and their sections along the side view's ground track."""
    from .. import plot3d

    tables = list(result.meta.get("obstacles") or [])
    tracks = obstacle_tracks(result)
    x, ground = plot3d.along_track(result)
    if x is None:
        x = np.asarray(result.t, dtype=float)
    out, corners, sections = [], [], []
    for o, tr in zip(tables, tracks, strict=False):
        off = np.asarray(tr["offset"], dtype=float).reshape(len(result.t), -1)
        vis = np.asarray(tr["visible"], dtype=bool)
        kind = str(o["kind"])
        if kind in ("sphere", "cylinder", "radar"):
            c = o["center"]
            shape = {"type": "circle", "c": [float(c[0]), float(c[1])], "r": float(o["radius"])}
        else:
            v = plot3d.footprint(o, 96)[:-1]
            shape = {"type": "polygon", "v": v.tolist(), "c": v.mean(axis=0).tolist()}
        fp = plot3d.footprint(o, 96)
        reach = float(o.get("danger_radius") or 0.0) if kind == "radar" else 0.0
        lo, hi = fp.min(axis=0), fp.max(axis=0)
        cx, cy = (lo + hi) / 2
        lo = np.minimum(lo, [cx - reach, cy - reach])
        hi = np.maximum(hi, [cx + reach, cy + reach])
        box = np.array([lo, hi])
        corners += [box + off[:, :2].min(axis=0), box + off[:, :2].max(axis=0)]
        moving = bool(np.any(off != 0.0))
        bottom, top = plot3d.vertical_extent(o)
        out.append(
            {
                "label": str(tr["label"]),
                "kind": kind,
                "shape": shape,
                "size": float(max(hi - lo)),
                "danger_radius": (
                    float(o["danger_radius"])
                    if kind == "radar" and o.get("danger_radius")
                    else None
                ),
                "popup": bool(tr["popup"]),
                "offset": _packed(off[:, :2]) if moving else None,
                "visible": None if vis.all() else _b64(vis, "u1"),
                "bottom": float(bottom),
                "top": float(top),
            }
        )
        parts = []
        for xs, zb, zt in plot3d.silhouette(o, ground, x, samples=512):
            q = np.column_stack([xs, zb, zt])
            q = _thin(q[np.isfinite(q).all(axis=1)], 600)
            if len(q) > 1:
                parts.append(np.round(q, 3).tolist())
        sections.append(
            {
                "label": str(tr["label"]),
                "parts": parts,
                "dz": _packed(off[:, 2]) if off.shape[1] > 2 and np.any(off[:, 2] != 0.0) else None,
                "visible": out[-1]["visible"],
                "moving": moving,
            }
        )
    return out, corners, sections


def _page_data3d(result, title: str | None) -> dict[str, Any]:
    """A 3-D run for the page: what the 2-D page draws, in x–y (the top view), and the
    side view's data: altitude against the distance along the reference's ground track
    (each UAV and the SGC at that distance plus their offset along the track's
    direction), or against time where the run has no path."""
    from .. import plot3d

    P = np.asarray(result.positions, dtype=float)
    T, N = P.shape[:2]
    sc = result._resolved_scenario()
    obstacles, corners, sections = _obstacles3d(result)
    events, ovals = _events(result)
    s = np.sqrt(np.sum(np.asarray(result.sliding, dtype=float) ** 2, axis=-1))
    name = sc.name if sc is not None else "swarmsmc run"
    ref = np.asarray(result.reference, dtype=float).reshape(T, 3)
    sgc = np.asarray(result.sgc, dtype=float).reshape(T, 3)
    x, ground = plot3d.along_track(result)
    if x is None:  # no path: against time, every UAV at its frame's time
        xa = np.asarray(result.t, dtype=float)
        ua = np.repeat(xa[:, None], N, axis=1)
        ga, label = xa, "t (s)"
    else:
        g = np.asarray(ground, dtype=float)
        d = np.gradient(np.nan_to_num(g), axis=0) if T > 1 else np.zeros((T, 2))
        n = np.hypot(d[:, 0], d[:, 1])
        tan = np.zeros((T, 2))
        last = np.array([1.0, 0.0])
        for k in range(T):  # the track's direction (the last one where it stood still)
            if n[k] > 0:
                last = d[k] / n[k]
            tan[k] = last
        base = np.nan_to_num(g)
        ua = x[:, None] + np.einsum("tnc,tc->tn", P[..., :2] - base[:, None, :], tan)
        ga = x + np.einsum("tc,tc->t", sgc[:, :2] - base, tan)
        xa, label = x, "distance along the reference's ground track (ft)"
    zs = [P[..., 2].ravel(), sgc[:, 2], ref[:, 2]]
    ss = [ua.ravel(), ga, xa]
    for sec in sections:
        for q in sec["parts"]:
            q = np.asarray(q)
            ss.append(q[:, 0])
            zs += [q[:, 1], q[:, 2]]
    zz, sa = np.concatenate(zs), np.concatenate(ss)
    zz, sa = zz[np.isfinite(zz)], sa[np.isfinite(sa)]
    z0, z1 = (float(min(zz.min(), 0.0)), float(zz.max())) if zz.size else (0.0, 1.0)
    s0, s1 = (float(sa.min()), float(sa.max())) if sa.size else (0.0, 1.0)
    paths = [q[:, :2].tolist() for q in result.paths]
    return {
        "title": title or f"{name}: {N} UAVs, {T} frames (3-D)",
        "subtitle": result.summary(),
        "T": int(T),
        "N": int(N),
        "dim": 3,
        **_frames(result, P[..., :2], sgc[:, :2], ref[:, :2], s),
        "paths": paths,
        "obstacles": obstacles,
        "ovals": ovals,
        "events": events,
        "limits": _limits(sc),
        "bounds": _bounds2(P, ref, result.paths, corners),
        **_settings(result, sc),
        # the side view
        "z": _packed(P[..., 2]),
        "gamma": _packed(plot3d.flight_path(result)),
        "sgcz": _packed(sgc[:, 2]),
        "refz": _packed(ref[:, 2]),
        "ua": _packed(ua),
        "sgca": _packed(ga),
        "refa": _packed(xa),
        "side_label": label,
        "sections": sections,
        "side_bounds": [s0, z0, s1, z1],
    }


def _bounds2(P, ref, paths, corners) -> list[float]:
    pts = [P[..., :2].reshape(-1, 2), ref[:, :2]] + [np.asarray(q)[:, :2] for q in paths]
    return _bounds_of(pts + corners)


def _bounds_of(pts) -> list[float]:
    p = np.concatenate([np.asarray(a, dtype=float).reshape(-1, 2) for a in pts if np.size(a)])
    p = p[np.isfinite(p).all(axis=1)]
    if not p.size:
        return [-1.0, -1.0, 1.0, 1.0]
    lo, hi = p.min(axis=0), p.max(axis=0)
    return [float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1])]


def _marks(result, sc) -> dict[str, Any]:
    """What the page marks on the field and the timeline: the goal in force (with its
    tolerance) from each time on, where each collision episode began, and where each
    near miss began in the recorded frames (:mod:`swarmsmc._incidents`)."""
    from .._incidents import collision_marks, near_miss_marks

    goals = []
    if sc is not None and sc["mission"] is not None and sc["mission.goal"] is not None:
        g, tol = sc["mission.goal"], float(sc["mission.goal_tolerance"])
        goals.append({"t": float(result.t[0]), "x": float(g[0]), "y": float(g[1]), "tol": tol})
        for e in result.events:
            if e.kind == "relocate":
                x, y = e.detail["goal"]
                goals.append({"t": float(e.t), "x": float(x), "y": float(y), "tol": tol})
    near, total = near_miss_marks(result)
    return {"goals": goals, "hits": collision_marks(result), "near": near, "near_total": total}


def _information(result) -> dict[str, Any]:
    """What the UAVs knew, for the page: each UAV's own SGC estimate (when they
    estimated it), the sensing range (links drawn within it), and the zones with their
    motion and times (docs/decentralized.md)."""
    meta = result.meta
    comm = meta.get("communication") or {}
    est = result.sgc_estimates
    out: dict[str, Any] = {
        "sensing_range": (meta.get("sensing") or {}).get("range"),
        "zones": [
            {
                "label": str(z.get("label", "")),
                "effect": str(z.get("effect", "")),
                "shape": _shape_json(zone_shape(z["geometry"])),
                "velocity": list(z.get("velocity") or [0.0, 0.0]),
                "t_ref": float(z.get("added_at") or 0.0),
                "from": z.get("appear_at"),
                "until": z.get("disappear_at"),
            }
            for z in meta.get("zones") or []
        ],
    }
    consensus = comm.get("sgc") == "consensus" or any(
        e.kind == "communication" for e in result.events
    )
    if consensus and est is not None and np.size(est):
        out["est"] = _packed(np.nan_to_num(est, nan=0.0))
    # Where the safety filter acted (docs/safety.md): 1 changed, 2 no safe command.
    if result.safety is not None and np.size(result.safety):
        out["shield"] = _b64(result.safety, "u1")
    return out


#: What may not appear raw inside a <script> element: ``<`` (``</script>``, ``<!--``
#: with ``<script`` switch the HTML parser's state), ``>`` and ``&`` for good measure,
#: and U+2028/2029 (line breaks in older JavaScript). JSON's \uXXXX escapes are the
#: same characters to JSON.parse.
_SCRIPT_UNSAFE = {
    "<": "\\u003c",
    ">": "\\u003e",
    "&": "\\u0026",
    "\u2028": "\\u2028",
    "\u2029": "\\u2029",
}


def _non_finite(x: Any, where: str = "page") -> str | None:
    """Where the first NaN or infinity is in `x` (JSON has neither), or None."""
    if isinstance(x, float):
        return None if math.isfinite(x) else where
    if isinstance(x, dict):
        items = x.items()
    elif isinstance(x, list | tuple):
        items = enumerate(x)
    else:
        return None
    for k, v in items:
        bad = _non_finite(v, f"{where}[{k!r}]")
        if bad:
            return bad
    return None


def script_json(data: Any) -> str:
    """`data` as JSON that is safe inside a <script> element of an HTML page (ASCII
    only, no ``<``, ``>``, ``&``, U+2028/2029). A NaN or infinity is a ScenarioError
    that says where it is."""
    try:
        text = json.dumps(data, allow_nan=False, separators=(",", ":"), ensure_ascii=True)
    except ValueError:
        raise _core.ScenarioError(
            f"to_html: {_non_finite(data)} is not a finite number; the page cannot show it"
        ) from None
    for ch, esc in _SCRIPT_UNSAFE.items():
        text = text.replace(ch, esc)
    return text


def _html_text(s: str) -> str:
    """`s` escaped for HTML text, a lone surrogate (which UTF-8 cannot hold) as U+FFFD."""
    s = s.encode("utf-16", "surrogatepass").decode("utf-16", "replace")
    return html.escape(s)


def render(result, title: str | None = None) -> str:
    """The page as a string."""
    d = page_data(result, title)
    data = script_json(d)
    tpl = _template(d.get("dim") == 3)
    return tpl.replace("__TITLE__", _html_text(d["title"])).replace("__DATA__", data)


#: The 3-D page's additions in replay.html: ``/*3D{*/ … /*}3D*/`` (script and style)
#: and ``<!--3D{--> … <!--}3D-->`` (markup). A 2-D page drops them, markers and all (so
#: it is the 2-D page byte for byte); a 3-D page keeps their content.
_BLOCK3D = re.compile(r"/\*3D\{\*/(.*?)/\*\}3D\*/|<!--3D\{-->(.*?)<!--\}3D-->", re.S)


def _template(three_d: bool) -> str:
    tpl = resources.files(__package__).joinpath("replay.html").read_text(encoding="utf-8")
    if three_d:
        return _BLOCK3D.sub(lambda m: m.group(1) if m.group(1) is not None else m.group(2), tpl)
    return _BLOCK3D.sub("", tpl)


def to_html(result, path: str | Path, title: str | None = None) -> Path:
    """Writes the run as one self-contained HTML file that replays it offline: play,
    pause, speed and a timeline; pan and zoom to scale; obstacles, danger areas,
    pop-ups and their ovals; trails, SGC and reference point; ‖s‖, u1, u2 and V with
    their limits; the events as links; per-UAV details on hover. Returns the path."""
    from .._io import write_text

    return write_text(Path(path), render(result, title))
