"""The HTML replay of a 3-D run (issue 27), opened in Debian's headless chromium as
test_viewer.py does: no JavaScript error, a top view and a side view that are both
drawn, the page's data equal to the .npz's arrays, the timeline's last frame showing the
final state; and the 2-D page unchanged, byte for byte."""

from __future__ import annotations

import base64
import hashlib
import json
import re
import zlib

import numpy as np
import pytest
import swarmsmc as sw
from _browser import _near, _open, _pixels, _rgb, _severe, chromium
from selenium.webdriver.common.by import By
from selenium.webdriver.common.keys import Keys
from swarmsmc import cli
from swarmsmc.result import Result
from swarmsmc.viewer.replay import render

PALETTE = ["#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b"]

#: SHA-256 of python/swarmsmc/viewer/replay.html at 729bc94, before the 3-D viewer:
#: the 2-D page's template, which a 2-D page must still be made of.
TEMPLATE_2D_SHA256 = "916423a0016ac8473db3b588b182e1bd49b5b48b3d9ff640499e56dda54296dc"
#: SHA-256 of the whole page of tactical cut at 120 s (wall time set to 1 s, the one
#: thing in the page that changes from run to run) rendered by 729bc94's viewer.
TACTICAL_120_SHA256 = "650bedd9e9b2109279d7679c3fd21573c594e199031a3714d702e05cfb3bfcca"


@pytest.fixture(scope="module")
def browser():
    yield from chromium()


@pytest.fixture(scope="module")
def run3d(tmp_path_factory):
    """The terrain built-in (3-D), saved to .npz and written as HTML by `swarmsmc view`;
    the .npz is the oracle."""
    d = tmp_path_factory.mktemp("viewer3d")
    npz = sw.simulate("terrain").save(d / "run3d.npz")
    html = d / "run3d.html"
    assert cli.main(["view", str(npz), "--out", str(html)]) == 0
    res = Result.load(npz)
    assert res.dimension == 3 and res.positions.shape[-1] == 3
    return res, html


def _page_json(text: str) -> dict:
    m = re.search(r'<script id="swarm-data" type="application/json">(.*?)</script>', text, re.S)
    assert m, "no embedded data"
    return json.loads(m.group(1))


def _unpack(a: dict) -> np.ndarray:
    """The page's packed float32 array, undone here without the viewer's code (the
    format docs/viewer.md describes: zlib, four byte planes, optionally int32 deltas
    along time)."""
    raw = base64.b64decode(a["b64"])
    if not a.get("z"):
        return np.frombuffer(raw, dtype="<" + a["dtype"])
    planes = np.frombuffer(zlib.decompress(raw), dtype=np.uint8).reshape(4, -1)
    bits = np.ascontiguousarray(planes.T).view("<i4").reshape(-1, a["cols"])
    if a["delta"]:
        bits = np.cumsum(bits, axis=0, dtype=np.int64).astype(np.int64)
        bits = ((bits + 2**31) % 2**32 - 2**31).astype("<i4")
    return bits.view("<f4").ravel()


def test_the_3d_page_opens_without_errors_and_fetches_nothing(browser, run3d):
    res, html = run3d
    _open(browser, html)
    assert _severe(browser) == []
    assert browser.execute_script("return window.__errors") == []
    assert browser.execute_script("return performance.getEntriesByType('resource').length") == 0
    text = html.read_text(encoding="utf-8")
    assert "<link" not in text and " src=" not in text
    for cid in ("map", "side-view"):
        assert browser.find_element(By.ID, cid).size["height"] > 100, cid
    n_rows = browser.execute_script("return document.querySelectorAll('#uavs tbody tr').length")
    assert n_rows == res.positions.shape[1]


def test_both_views_are_drawn_with_the_uavs_where_the_npz_says(browser, run3d):
    """Neither canvas is blank, and at the last frame the last UAV's colour is at its x–y
    in the top view and at its altitude (the .npz's z) in the side view."""
    res, html = run3d
    _open(browser, html)
    browser.execute_script("window.swarmViewer.setFrame(arguments[0])", len(res.t) - 1)
    top, side = _pixels(browser, "map"), _pixels(browser, "side-view")
    for name, img in (("top", top), ("side", side)):
        non_white = np.mean(np.any(img < 235, axis=-1))
        assert non_white > 0.02, f"the {name} view is blank ({non_white:.3%} drawn)"
        assert len(np.unique(img.reshape(-1, 3), axis=0)) > 20, name
    i = res.positions.shape[1] - 1
    x, y, z = res.positions[-1, i]
    xy = browser.execute_script(
        "return window.swarmViewer.toScreen(arguments[0], arguments[1])", x, y
    )
    assert _near(top, xy, _rgb(PALETTE[i]), r=4), "top view: the UAV's colour is not at its x–y"
    a = browser.execute_script("return window.swarmViewer.side.abscissa()")[i]
    sz = browser.execute_script(
        "return window.swarmViewer.side.toScreen(arguments[0], arguments[1])", a, z
    )
    assert _near(side, sz, _rgb(PALETTE[i]), r=4), "side view: the UAV's colour is not at its z"
    # the side view's altitude axis: higher z is higher on the screen
    lo = browser.execute_script("return window.swarmViewer.side.toScreen(arguments[0], 0)", a)
    assert lo[1] > sz[1]


def test_the_embedded_data_is_the_npz(run3d):
    """x, y (top view) and z (side view) in the page are the .npz's positions as float32
    (the page's precision), decoded here with numpy alone; the SGC and reference too."""
    res, html = run3d
    d = _page_json(html.read_text(encoding="utf-8"))
    T, N = res.positions.shape[:2]
    assert (d["T"], d["N"], d["dim"]) == (T, N, 3)
    pos = _unpack(d["pos"]).reshape(T, N, 2)
    z = _unpack(d["z"]).reshape(T, N)
    np.testing.assert_array_equal(pos, res.positions[..., :2].astype("<f4"))
    np.testing.assert_array_equal(z, res.positions[..., 2].astype("<f4"))
    np.testing.assert_array_equal(_unpack(d["sgcz"]), res.sgc[:, 2].astype("<f4"))
    np.testing.assert_array_equal(_unpack(d["refz"]), res.reference[:, 2].astype("<f4"))
    np.testing.assert_array_equal(_unpack(d["sgc"]).reshape(T, 2), res.sgc[:, :2].astype("<f4"))
    # the side view's abscissa of the reference is its distance flown over the ground
    step = np.hypot(*np.diff(res.reference[:, :2], axis=0).T)
    np.testing.assert_allclose(
        _unpack(d["refa"]), np.r_[0.0, np.cumsum(step)], rtol=1e-6, atol=1e-2
    )
    # each obstacle of the run is on the page, and those the track passes under have a
    # section as high as their ceiling
    names = [o["label"] for o in res.meta["obstacles"]]
    assert [o["label"] for o in d["obstacles"]] == names
    for o, sec in zip(res.meta["obstacles"], d["sections"], strict=True):
        for part in sec["parts"]:
            assert max(p[2] for p in part) == pytest.approx(o["ceiling"])


def test_the_timeline_s_last_frame_shows_the_final_state(browser, run3d):
    """End on the slider: the clock says the last time, the table and the page's state
    give the .npz's final x, y and z."""
    res, html = run3d
    _open(browser, html)
    browser.find_element(By.ID, "timeline").send_keys(Keys.END)
    T = len(res.t)
    clock = browser.find_element(By.ID, "clock")
    assert int(clock.get_attribute("data-frame")) == T - 1
    assert float(clock.get_attribute("data-t")) == pytest.approx(res.t[-1])
    rows = browser.find_elements(By.CSS_SELECTOR, "#uavs tbody tr")
    table = np.array(
        [[float(r.find_elements(By.TAG_NAME, "td")[c].text) for c in (1, 2, 8)] for r in rows]
    )
    np.testing.assert_allclose(table, res.positions[-1], atol=0.006)
    got = np.array(browser.execute_script("return window.swarmViewer.side.positions()"))
    np.testing.assert_allclose(got, res.positions[-1], rtol=1e-6, atol=1e-3)
    sgc = browser.execute_script("return window.swarmViewer.side.sgc()")
    assert sgc[1] == pytest.approx(res.sgc[-1, 2], rel=1e-6)
    assert browser.execute_script("return window.__errors") == []


def test_a_2d_page_is_byte_for_byte_what_it_was():
    """A 2-D run's page is the page before the 3-D viewer: the same bytes for tactical
    cut at 120 s, and no trace of the side view."""
    sc = sw.Scenario.builtin("tactical").replace(**{"sim.duration": 120.0})
    res = sw.simulate(sc)
    res.meta["wall_time"] = 1.0
    text = render(res)
    assert "side-view" not in text and "3D{" not in text and "drawSide" not in text
    # the template: the page with its title and data put back as placeholders
    d = _page_json(text)
    m = re.search(r'(<script id="swarm-data" type="application/json">)(.*?)(</script>)', text, re.S)
    tpl = text[: m.start(2)] + "__DATA__" + text[m.end(2) :]
    tpl = re.sub(r"<title>.*?</title>", "<title>__TITLE__</title>", tpl, count=1, flags=re.S)
    assert d["T"] == len(res.t)
    assert hashlib.sha256(tpl.encode("utf-8")).hexdigest() == TEMPLATE_2D_SHA256
    # 729bc94's page with the one wording the summary has changed since (a failed UAV
    # is out of the flight: "no UAV in the swarm closer than", 9d2ad05) put back.
    then = text.replace("no UAV in the swarm closer than", "no UAV closer than")
    assert then != text
    assert hashlib.sha256(then.encode("utf-8")).hexdigest() == TACTICAL_120_SHA256


def test_cli_view_writes_the_3d_page(tmp_path, capsys):
    """`swarmsmc view run3d.npz` exits 0 and writes the 3-D page next to the .npz."""
    res = sw.simulate(sw.Scenario.builtin("terrain").replace(**{"sim.duration": 20.0}))
    npz = res.save(tmp_path / "run3d.npz")
    assert cli.main(["view", str(npz)]) == 0
    out = tmp_path / "run3d.html"
    assert out.is_file() and "wrote" in capsys.readouterr().out
    d = _page_json(out.read_text(encoding="utf-8"))
    assert d["dim"] == 3 and d["T"] == len(res.t)
    assert 'id="side-view"' in out.read_text(encoding="utf-8")
