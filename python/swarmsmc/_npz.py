"""Reading a saved run (``Result.save``'s .npz) that may be damaged or hostile.

Everything is checked before it is used, and every problem is a ``ScenarioError``
naming the file and what is wrong:

- the zip directory first: every member a Result needs, none holding pickled Python
  objects; each member's *declared* uncompressed size must be what its array should
  take, so nothing is decompressed beyond that (a small zip bomb that would inflate
  to gigabytes is refused before any of it is read);
- the JSON part (events, scenario, metadata), at most :data:`MAX_JSON_BYTES` and not
  nested deeper than Python can parse;
- each array's dtype and shape, all of them agreeing on the number of frames T and of
  UAVs N; the times finite and non-decreasing; the events well formed.

What the arrays "should take" is known before any array is read: T from the run's
metadata (``steps`` and ``sim.record_every``; at most one frame per step, plus the
first) and N from its scenario, where the file has them; and in any case from the
headers of ``t`` and ``positions``, which every other array must agree with.
"""

from __future__ import annotations

import json
import math
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

from ._core import ScenarioError

#: The largest JSON part read (events, scenario, metadata); a real run's is far smaller.
MAX_JSON_BYTES = 256 * 2**20
#: The largest npy header accepted (numpy's own default limit).
MAX_HEADER_BYTES = 10_000
#: DEFLATE inflates at most ~1032-fold: a member declaring more than this many times its
#: compressed size (plus a little) lies about its size.
MAX_RATIO = 1100

#: name -> (dtype kind, shape in the symbols T, N, P (the path's points), D (2, or 3 for
#: a 3-D run: the positions' last axis)).
SPEC: dict[str, tuple[str, tuple[str | int, ...]]] = {
    "t": ("f", ("T",)),
    "positions": ("f", ("T", "N", "D")),
    "velocities": ("f", ("T", "N", "D")),
    "speeds": ("f", ("T", "N")),
    "headings": ("f", ("T", "N")),
    "controls": ("f", ("T", "N", "D")),
    "sliding": ("f", ("T", "N", "D")),
    "sgc": ("f", ("T", "D")),
    "reference": ("f", ("T", "D")),
    "active": ("b", ("T", "N")),
    "path": ("f", ("P", "D")),
    "min_inter_uav": ("f", ("N",)),
    "min_known_obstacle": ("f", ("N",)),
    "min_popup": ("f", ("N",)),
}
#: Arrays a file may have (written since they were added; an older file has none).
OPTIONAL: dict[str, tuple[str, tuple[str | int, ...]]] = {
    "sgc_estimates": ("f", ("T", "N", "D")),
    "components": ("i", ("T",)),
    "nominal_controls": ("f", ("T", "N", "D")),
    "safety": ("u", ("T", "N")),
    "flight_path": ("f", ("T", "N")),
}
_KIND = {
    "f": "floating-point",
    "b": "boolean",
    "U": "text",
    "i": "integer",
    "u": "unsigned integer",
}
_TYPE = {"f": np.float64, "b": bool, "i": np.int64, "u": np.uint8}


class _Bad(Exception):
    pass


def _fail(path, what: str) -> ScenarioError:
    return ScenarioError(f"{path}: not a usable swarmsmc result file: {what}")


def read(path: str | Path) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """The arrays of :data:`SPEC` (as float64 and bool) and the JSON document, checked."""
    p = Path(path)
    if not p.is_file():
        raise ScenarioError(f"{p}: no such file" if not p.exists() else f"{p}: not a regular file")
    try:
        with zipfile.ZipFile(p) as zf:
            return _read(zf, p)
    except _Bad as e:
        raise _fail(p, str(e)) from None
    except (zipfile.BadZipFile, zipfile.LargeZipFile, EOFError, OSError, ValueError) as e:
        why = "not a zip archive" if isinstance(e, zipfile.BadZipFile) else type(e).__name__
        raise _fail(p, f"{why} ({e}); swarmsmc view and Result.load take a run's .npz") from None


def _members(zf: zipfile.ZipFile) -> dict[str, zipfile.ZipInfo]:
    info = {}
    for i in zf.infolist():
        name = i.filename.removesuffix(".npy")
        if name in info:
            raise _Bad(f"member {i.filename!r} is there twice")
        info[name] = i
    missing = [k for k in [*SPEC, "json"] if k not in info]
    if missing:
        raise _Bad(f"missing {', '.join(repr(k) for k in missing)}")
    return info


def _header(zf: zipfile.ZipFile, i: zipfile.ZipInfo) -> tuple[np.dtype, tuple[int, ...], int]:
    """The npy header of member `i`: dtype, shape, and where the data starts. Only the
    first bytes of the member are decompressed."""
    with zf.open(i) as f:
        try:
            version = np.lib.format.read_magic(f)
            if version == (1, 0):
                shape, fortran, dtype = np.lib.format.read_array_header_1_0(
                    f, max_header_size=MAX_HEADER_BYTES
                )
            elif version in ((2, 0), (3, 0)):
                shape, fortran, dtype = np.lib.format.read_array_header_2_0(
                    f, max_header_size=MAX_HEADER_BYTES
                )
            else:
                raise ValueError(f"npy version {version}")
        except (ValueError, SyntaxError, EOFError) as e:
            raise _Bad(f"{i.filename!r} is not a numpy array ({e})") from None
        return dtype, shape, f.tell()


def _check_size(i: zipfile.ZipInfo, dtype: np.dtype, shape, offset: int) -> None:
    """The declared uncompressed size must be the header plus the array's bytes."""
    want = offset + math.prod(shape) * dtype.itemsize
    if i.compress_type != zipfile.ZIP_STORED and i.file_size > MAX_RATIO * i.compress_size + 2**16:
        raise _Bad(
            f"{i.filename!r} declares {i.file_size} bytes uncompressed from "
            f"{i.compress_size} compressed, more than DEFLATE can give: refused before reading"
        )
    if i.file_size != want:
        raise _Bad(
            f"{i.filename!r} declares {i.file_size} bytes uncompressed, but its array "
            f"{dtype.str}{list(shape)} takes {want}: refused before reading (a damaged "
            "file, or a zip bomb)"
        )


def _frames_bound(doc: dict[str, Any]) -> tuple[int | None, int | None]:
    """At most how many frames the run recorded, and how many UAVs it had, from its
    metadata and scenario (None where the file does not say)."""
    meta, sc = doc.get("meta"), doc.get("scenario")
    t_max = n = None
    sim = sc.get("sim") if isinstance(sc, dict) else None
    steps = meta.get("steps") if isinstance(meta, dict) else None
    every = sim.get("record_every", 1) if isinstance(sim, dict) else 1
    if isinstance(steps, int) and isinstance(every, int) and steps >= 0 and every >= 1:
        t_max = steps // every + 2
    swarm = sc.get("swarm") if isinstance(sc, dict) else None
    if isinstance(swarm, dict) and isinstance(swarm.get("count"), int):
        n = swarm["count"]
    return t_max, n


def _read_json(zf: zipfile.ZipFile, info: dict[str, zipfile.ZipInfo]) -> dict[str, Any]:
    i = info["json"]
    if i.compress_type not in (zipfile.ZIP_STORED, zipfile.ZIP_DEFLATED):
        raise _Bad(f"'json.npy' is compressed with method {i.compress_type}, not DEFLATE")
    if i.file_size > MAX_JSON_BYTES:
        raise _Bad(
            f"its JSON part declares {i.file_size} bytes uncompressed, more than "
            f"{MAX_JSON_BYTES}: refused before reading"
        )
    dtype, shape, offset = _header(zf, i)
    if dtype.kind != "U" or shape != ():
        raise _Bad(f"'json' must be one text string, got {dtype.str}{list(shape)}")
    _check_size(i, dtype, shape, offset)
    with zf.open(i) as f:
        text = str(np.lib.format.read_array(f, allow_pickle=False))
    try:
        doc = json.loads(text)
    except RecursionError:
        raise _Bad("its JSON part is nested too deeply") from None
    except ValueError as e:
        raise _Bad(f"its JSON part is not JSON ({e})") from None
    if not isinstance(doc, dict):
        raise _Bad(f"its JSON part must be an object, got {type(doc).__name__}")
    for k, typ in (("events", list), ("scenario", dict), ("meta", dict)):
        if not isinstance(doc.get(k), typ):
            raise _Bad(f"JSON {k!r} must be a{'n' if k == 'events' else ''} {typ.__name__}")
    if "provenance" in doc and not isinstance(doc["provenance"], dict):
        raise _Bad("JSON 'provenance' must be an object")
    return doc


def _read(zf: zipfile.ZipFile, p: Path) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    info = _members(zf)
    doc = _read_json(zf, info)
    t_max, n_said = _frames_bound(doc)
    spec = {**SPEC, **{k: v for k, v in OPTIONAL.items() if k in info}}
    heads = {k: _header(zf, info[k]) for k in spec}
    for k, (dtype, shape, _offset) in heads.items():
        kind, dims = spec[k]
        if dtype.hasobject or dtype.kind != kind:
            raise _Bad(
                f"{k!r} must hold {_KIND[kind]} numbers, got {dtype.str}"
                + (" (Python objects: never unpickled)" if dtype.hasobject else "")
            )
        if len(shape) != len(dims):
            raise _Bad(f"{k!r} must have {len(dims)} dimension(s), got shape {list(shape)}")
    sym = {
        "T": heads["t"][1][0],
        "N": heads["positions"][1][1],
        "P": heads["path"][1][0],
        "D": heads["positions"][1][2],
    }
    if sym["D"] not in (2, 3):
        raise _Bad(
            f"'positions' must have 2 or 3 coordinates, got shape {list(heads['positions'][1])}"
        )
    if t_max is not None and sym["T"] > t_max:
        raise _Bad(
            f"'t' holds {sym['T']} frames, but the run took {doc['meta']['steps']} steps "
            f"(at most {t_max} frames): refused before reading"
        )
    if n_said is not None and sym["N"] != n_said:
        raise _Bad(f"'positions' holds {sym['N']} UAVs, the scenario has {n_said}")
    for k, (dtype, shape, offset) in heads.items():
        want = tuple(sym[d] if isinstance(d, str) else d for d in spec[k][1])
        if tuple(shape) != want:
            raise _Bad(
                f"{k!r} has shape {list(shape)}, expected {list(want)} "
                f"(T = {sym['T']} frames, N = {sym['N']} UAVs)"
            )
        _check_size(info[k], dtype, shape, offset)
    arrays = {}
    for k in spec:
        with zf.open(info[k]) as f:
            a = np.lib.format.read_array(f, allow_pickle=False)
        arrays[k] = a.astype(_TYPE[spec[k][0]], copy=False)
    t = arrays["t"]
    if not np.isfinite(t).all() or (t.size > 1 and np.any(np.diff(t) < 0)):
        raise _Bad("'t' must be finite and non-decreasing")
    for k in _STATE:  # a run writes them finite (a UAV that failed keeps its last state)
        if k in arrays and not np.isfinite(arrays[k]).all():
            frame, uav = (int(x) for x in np.argwhere(~np.isfinite(arrays[k]))[0][:2])
            raise _Bad(f"{k!r} holds NaN or inf (frame {frame}, UAV {uav}): not a run's state")
    _check_filter_arrays(arrays, heads)
    _check_events(doc["events"], sym["N"])
    return arrays, doc


#: The state arrays, finite in every file a run writes.
_STATE = ("positions", "velocities", "speeds", "headings")


def _check_filter_arrays(arrays: dict[str, np.ndarray], heads: dict) -> None:
    """The safety filter's record: both arrays or neither, `safety` as written (uint8,
    one of 0 kept, 1 changed, 2 no safe command)."""
    have = [k for k in ("nominal_controls", "safety") if k in arrays]
    if len(have) == 1:
        other = ({"nominal_controls", "safety"} - set(have)).pop()
        raise _Bad(f"{have[0]!r} without {other!r}: a filtered run writes both")
    if "safety" in arrays:
        if heads["safety"][0].itemsize != 1:
            raise _Bad(f"'safety' must be uint8, got {heads['safety'][0].str}")
        if arrays["safety"].size and int(arrays["safety"].max()) > 2:
            raise _Bad("'safety' must hold 0 (kept), 1 (changed) or 2 (no safe command)")


def _check_events(events: list, n: int) -> None:
    for j, e in enumerate(events):
        ok = isinstance(e, list) and len(e) == 4
        if ok:
            t, kind, agent, detail = e
            ok = (
                isinstance(t, int | float)
                and not isinstance(t, bool)
                and math.isfinite(t)
                and isinstance(kind, str)
                and (agent is None or (type(agent) is int and 0 <= agent < max(n, 1)))
                and isinstance(detail, dict)
            )
        if not ok:
            raise _Bad(
                f"event {j} must be [t, kind, agent, detail] with a finite t, a kind, "
                f"no agent or one of 0..{n - 1}, and a dict; got {str(e)[:120]}"
            )
