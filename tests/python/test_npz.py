"""swarmsmc._npz, behind Result.load and `swarmsmc view`: a damaged, inconsistent or
hostile .npz is a ScenarioError naming the file and the problem (issue 23, item 14).

Each case starts from a good saved run (the oracle: it loads and equals the Result
that wrote it) and breaks one thing. Before the fix, of the 13 cases below 9 loaded
without complaint (8 then made a page drawn from nonsense, 1 failed in to_html with a
KeyError), 2 raised a raw traceback (RecursionError, TypeError) and 2 gave a message;
the zip bomb (a 450 kB file declaring 400 MB of zeros) was inflated in full, 401 MiB
allocated. Now every case is a one-line ScenarioError, and the bomb is refused with
0.3 MiB allocated, before any of it is inflated."""

from __future__ import annotations

import json
import time
import tracemalloc
import zipfile

import numpy as np
import pytest
import swarmsmc as sw
from swarmsmc.cli import main


@pytest.fixture(scope="module")
def good(tmp_path_factory):
    sc = sw.Scenario.builtin("tracking").replace(**{"sim.duration": 5.0})
    res = sw.simulate(sc)
    p = res.save(tmp_path_factory.mktemp("npz") / "good.npz")
    assert sw.Result.load(p) == res
    return res, p


def parts(p):
    with np.load(p) as z:
        arrays = {k: z[k] for k in z.files}
    return arrays, json.loads(str(arrays["json"]))


def write(path, arrays, doc=None, pickle=False):
    if doc is not None:
        arrays = {**arrays, "json": np.array(json.dumps(doc))}
    if pickle:
        np.savez(path, **arrays)  # object arrays are pickled by np.save
    else:
        np.savez_compressed(path, **arrays)
    return path


def _cases(p, tmp_path):
    a, doc = parts(p)
    T, N = a["positions"].shape[:2]
    out = {}

    def case(name, match, arrays=None, d=None, **kw):
        out[name] = (write(tmp_path / f"{name}.npz", arrays or a, d, **kw), match)

    case("missing-key", "missing 'sliding'", {k: v for k, v in a.items() if k != "sliding"})
    # A NaN in the state loaded and was drawn by `swarmsmc view` (exit 0).
    nan_pos = a["positions"].copy()
    nan_pos[3, 5, 0] = np.nan
    case(
        "nan-state", r"'positions' holds NaN or inf \(frame 3, UAV 5\)", {**a, "positions": nan_pos}
    )
    case(
        "wrong-shape",
        r"'positions' must have 2 or 3 coordinates, got shape \[51, 6, 4\]",
        {**a, "positions": np.zeros((T, N, 4))},
    )
    # 3 coordinates are a 3-D run's: then every (T, N, D) array must have 3 as well.
    case(
        "mixed-dimensions",
        r"'velocities' has shape \[51, 6, 2\], expected \[51, 6, 3\]",
        {**a, "positions": np.zeros((T, N, 3))},
    )
    case("wrong-ndim", "'speeds' must have 2 dimension", {**a, "speeds": np.zeros(T)})
    case("frames-disagree", r"'speeds' has shape \[50, 6\]", {**a, "speeds": a["speeds"][1:]})
    case(
        "wrong-dtype",
        "'positions' must hold floating-point",
        {**a, "positions": a["positions"].astype(str)},
    )
    case("int-active", "'active' must hold boolean", {**a, "active": a["active"].astype(np.int64)})
    obj = a["positions"].astype(object)
    case("pickled", "never unpickled", {**a, "positions": obj}, pickle=True)
    case("nan-time", "'t' must be finite", {**a, "t": np.r_[a["t"][:-1], np.nan]})
    deep = "[" * 50000 + "]" * 50000
    case("deep-json", "nested too deeply", {**a, "json": np.array(f'{{"x": {deep}}}')})
    case("json-list", "must be an object", d=[1, 2])
    case("bad-event", "event 0 must be", d={**doc, "events": [[0.0, "goal", 99, {}]]})
    meta = {**doc["meta"], "obstacles": [{"kind": "known"}]}
    case("bad-metadata", "metadata is inconsistent", d={**doc, "meta": meta})
    case(
        "more-uavs-than-the-scenario",
        "holds 7 UAVs, the scenario has 6",
        {
            **{
                k: np.concatenate([v, v[:, :1]], axis=1)
                for k, v in a.items()
                if v.ndim >= 2 and k != "path"
            },
            **{k: np.r_[v, v[:1]] for k, v in a.items() if k.startswith("min_")},
            **{k: v for k, v in a.items() if k in ("t", "sgc", "reference", "path", "json")},
        },
    )
    return out


def test_each_hostile_file_is_a_clear_error(good, tmp_path, capsys):
    res, p = good
    for name, (path, match) in _cases(p, tmp_path).items():
        with pytest.raises(sw.ScenarioError, match=match) as ei:
            sw.Result.load(path)
        msg = str(ei.value)
        assert msg.startswith(f"{path}: not a usable swarmsmc result file: "), (name, msg)
        assert "\n" not in msg, name
        # swarmsmc view: exit 2, one line, no page
        capsys.readouterr()
        assert main(["view", str(path), "--out", str(tmp_path / f"{name}.html")]) == 2, name
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "Traceback" not in err[0], (name, err)
        assert not (tmp_path / f"{name}.html").exists()


def test_not_an_npz_says_what_view_takes(tmp_path):
    txt = tmp_path / "x.npz"
    txt.write_text("hello")
    with pytest.raises(sw.ScenarioError, match="not a zip archive.*take a run's .npz"):
        sw.Result.load(txt)
    with pytest.raises(sw.ScenarioError, match="no such file"):
        sw.Result.load(tmp_path / "missing.npz")


def _bomb(p, path, frames: int, steps: int | None):
    """The good run with `positions` replaced by `frames` frames of zeros (streamed
    into the zip, so the test never holds them), and the other arrays' headers left
    as they are. 400 MB of zeros deflate to about 400 kB."""
    a, doc = parts(p)
    if steps is not None:
        doc["meta"]["steps"] = steps
    a["json"] = np.array(json.dumps(doc))
    N = a["positions"].shape[1]
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as zf:
        for k, v in a.items():
            if k == "positions":
                with zf.open("positions.npy", "w", force_zip64=True) as f:
                    np.lib.format.write_array_header_2_0(
                        f, {"descr": "<f8", "fortran_order": False, "shape": (frames, N, 2)}
                    )
                    chunk = bytes(2**22)
                    left = frames * N * 2 * 8
                    while left:
                        f.write(chunk[: min(left, len(chunk))])
                        left -= min(left, len(chunk))
            else:
                with zf.open(f"{k}.npy", "w") as f:
                    np.lib.format.write_array(f, v, allow_pickle=False)
    return path


@pytest.mark.parametrize("steps", [500, None], ids=["frames-beyond-the-steps", "frames-disagree"])
def test_a_zip_bomb_is_refused_before_it_is_inflated(good, tmp_path, steps):
    """Before, Result.load inflated the whole member (here 400 MB; the 3 MB bomb of
    the issue reached 4.4 GB). Now the zip directory and the npy headers are read
    first: the frames are more than the run's 500 steps can have recorded, or more
    than `t` has, and the file is refused with under 20 MB allocated."""
    _, p = good
    frames = 400 * 2**20 // (6 * 2 * 8)
    bomb = _bomb(p, tmp_path / "bomb.npz", frames, steps)
    assert bomb.stat().st_size < 2 * 2**20
    tracemalloc.start()
    t0 = time.perf_counter()
    try:
        with pytest.raises(sw.ScenarioError, match="refused before reading|expected"):
            sw.Result.load(bomb)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 20 * 2**20, peak
    assert time.perf_counter() - t0 < 5.0


def test_a_member_that_lies_about_its_size_is_refused(good, tmp_path):
    """A header of 51 frames whose zip entry declares 400 MB: refused from the zip
    directory alone."""
    _, p = good
    a, doc = parts(p)
    path = tmp_path / "lie.npz"
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as zf:
        for k, v in a.items():
            with zf.open(f"{k}.npy", "w", force_zip64=True) as f:
                np.lib.format.write_array(f, v, allow_pickle=False)
                if k == "velocities":
                    f.write(bytes(400 * 2**20))
    with pytest.raises(sw.ScenarioError, match="'velocities.npy' declares .* bytes"):
        sw.Result.load(path)
