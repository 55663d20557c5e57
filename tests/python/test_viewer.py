"""The HTML replay and the sweep report, opened in a real browser (Debian's headless
chromium through chromedriver and selenium): no JavaScript error, nothing fetched, a
drawing that is not blank and puts each UAV where the .npz says, and a timeline that
shows the .npz's positions at the time it is moved to."""

from __future__ import annotations

import copy
import math
import re
import time

import numpy as np
import pytest
import swarmsmc as sw
from _browser import _near, _open, _pixels, _rgb, _severe, chromium
from selenium.webdriver.common.action_chains import ActionChains
from selenium.webdriver.common.actions.wheel_input import ScrollOrigin
from selenium.webdriver.common.by import By
from selenium.webdriver.common.keys import Keys
from selenium.webdriver.support.ui import WebDriverWait
from swarmsmc import cli
from swarmsmc.result import Result
from swarmsmc.sweep import METRICS
from swarmsmc.viewer import obstacle_tracks, sweep_report

PALETTE = ["#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b"]


@pytest.fixture(scope="module")
def browser():
    yield from chromium()


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    """Tactical up to just after the second pop-up (both pop-ups, their ovals), saved to
    .npz and written as HTML by `swarmsmc view`; the .npz is the oracle."""
    d = tmp_path_factory.mktemp("viewer")
    sc = sw.Scenario.builtin("tactical").replace(**{"sim.duration": 560.0})
    npz = sw.simulate(sc).save(d / "run.npz")
    html = d / "run.html"
    assert cli.main(["view", str(npz), "--out", str(html)]) == 0
    return Result.load(npz), html


def _screen(browser, p) -> list[float]:
    js = "return window.swarmViewer.toScreen(arguments[0], arguments[1])"
    return browser.execute_script(js, float(p[0]), float(p[1]))


def _zoom_onto(browser, p, px_per_ft: float) -> None:
    """Zooms with the mouse wheel, over world point `p`, until the page draws at least
    `px_per_ft` (the wheel zooms about the cursor, so `p` stays under it)."""
    canvas = browser.find_element(By.ID, "map")
    w, h = canvas.size["width"], canvas.size["height"]
    for _ in range(40):
        if browser.execute_script("return window.swarmViewer.scale()") >= px_per_ft:
            return
        x, y = _screen(browser, p)
        origin = ScrollOrigin.from_element(canvas, round(x - w / 2), round(y - h / 2))
        ActionChains(browser).scroll_from_origin(origin, 0, -400).perform()
    pytest.fail(f"the wheel did not zoom to {px_per_ft} px/ft")


def _table_positions(browser) -> np.ndarray:
    rows = browser.find_elements(By.CSS_SELECTOR, "#uavs tbody tr")
    return np.array(
        [[float(td.text) for td in r.find_elements(By.TAG_NAME, "td")[1:3]] for r in rows]
    )


def _expected_frame(t: np.ndarray, time_s: float) -> int:
    """The recorded frame nearest to `time_s` (the later one on a tie)."""
    d = np.abs(t - time_s)
    return int(np.flatnonzero(d == d.min())[-1])


def test_replay_opens_without_errors_and_fetches_nothing(browser, run):
    """No JavaScript error (console or window.onerror), no resource loaded: the page is
    self-contained."""
    res, html = run
    _open(browser, html)
    assert _severe(browser) == []
    assert browser.execute_script("return window.__errors") == []
    assert browser.execute_script("return performance.getEntriesByType('resource').length") == 0
    text = html.read_text(encoding="utf-8")
    assert "<link" not in text and " src=" not in text
    assert (
        browser.execute_script("return document.querySelectorAll('#uavs tbody tr').length")
        == (res.positions.shape[1])
    )


def test_drawing_is_not_blank_and_puts_uavs_where_the_npz_says(browser, run):
    """The field has content, the time-series panel has curves, and at a chosen frame
    each UAV's marker colour is found at the .npz position mapped to the screen."""
    res, html = run
    _open(browser, html)
    k = _expected_frame(res.t, 300.0)
    browser.execute_script("window.swarmViewer.seek(arguments[0])", float(res.t[k]))
    img = _pixels(browser, "map")
    nonwhite = np.mean(np.abs(img - 255).max(axis=-1) > 10)
    assert nonwhite > 0.01, f"only {nonwhite:.2%} of the field is drawn on"
    assert len(np.unique(img.reshape(-1, 3), axis=0)) > 20
    _zoom_onto(browser, res.positions[k].mean(axis=0), px_per_ft=0.4)
    img = _pixels(browser, "map")
    for i, p in enumerate(res.positions[k]):
        xy = browser.execute_script(
            "return window.swarmViewer.toScreen(arguments[0], arguments[1])", *map(float, p)
        )
        assert _near(img, xy, _rgb(PALETTE[i])), f"UAV {i} not drawn at {p}"
    plots = _pixels(browser, "series")
    assert np.mean(np.abs(plots - 255).max(axis=-1) > 10) > 0.02


@pytest.mark.parametrize("time_s", [0.0, 123.4, 250.05, 555.0])
def test_goto_time_shows_the_npz_positions(browser, run, time_s):
    """Typing a time in the page's 'go to t' box shows the frame nearest that time, and
    the positions the page lists are the .npz's at that frame (2 decimals shown)."""
    res, html = run
    _open(browser, html)
    box = browser.find_element(By.ID, "goto")
    box.clear()
    box.send_keys(f"{time_s}", Keys.ENTER)
    k = _expected_frame(res.t, time_s)
    clock = browser.find_element(By.ID, "clock")
    assert int(clock.get_attribute("data-frame")) == k
    assert float(clock.get_attribute("data-t")) == pytest.approx(res.t[k], abs=1e-9)
    np.testing.assert_allclose(_table_positions(browser), res.positions[k], atol=0.006)
    assert _severe(browser) == []


def test_timeline_keyboard_moves_to_its_ends(browser, run):
    """The timeline slider, moved with the keyboard, shows the first and last frames."""
    res, html = run
    _open(browser, html)
    slider = browser.find_element(By.ID, "timeline")
    slider.send_keys(Keys.END)
    np.testing.assert_allclose(_table_positions(browser), res.positions[-1], atol=0.006)
    slider.send_keys(Keys.HOME, Keys.ARROW_RIGHT, Keys.ARROW_RIGHT)
    np.testing.assert_allclose(_table_positions(browser), res.positions[2], atol=0.006)


def test_panel_cursor_follows_the_timeline(browser, run):
    """The panel's cursor moves with the timeline, in proportion to time: against the
    picture at a reference time, the picture at each of four other times differs in
    two column clusters only (the two cursors), and the cursors' columns are an
    affine function of the frame times (within a pixel), increasing."""
    res, html = run
    _open(browser, html)

    def at(ts):
        browser.execute_script("window.swarmViewer.seek(arguments[0])", float(ts))
        return _pixels(browser, "series")

    ref_t = 0.1 * res.t[-1]
    ref = at(ref_t)
    times = [f * res.t[-1] for f in (0.3, 0.5, 0.7, 0.9)]
    diffs = [set(np.flatnonzero(np.abs(at(ts) - ref).max(axis=(0, 2)) > 0)) for ts in times]
    common = set.intersection(*diffs)  # the reference cursor's columns
    assert common and max(common) - min(common) <= 3
    xs = []
    for d in diffs:
        cols = sorted(d - common)
        assert cols and cols[-1] - cols[0] <= 3, cols  # one thin cursor, nothing else
        xs.append(np.mean(cols))
    ts = np.array([res.t[_expected_frame(res.t, x)] for x in times])
    b, a = np.polyfit(ts, xs, 1)
    assert b > 0
    assert np.abs(a + b * ts - xs).max() <= 1.0
    t_ref = res.t[_expected_frame(res.t, ref_t)]
    assert abs(a + b * t_ref - np.mean(sorted(common))) <= 1.5


def test_event_links_jump_to_their_times(browser, run):
    """Each pop-up event is listed, and clicking it shows the frame at its time."""
    res, html = run
    _open(browser, html)
    pops = [(n, e) for n, e in enumerate(res.events) if e.kind == "popup"]
    assert len(pops) == 2
    for n, e in pops:
        link = browser.find_element(By.ID, f"event-{n}")
        assert "popup" in link.text and e.detail["name"] in link.text
        link.click()
        clock = browser.find_element(By.ID, "clock")
        assert int(clock.get_attribute("data-frame")) == _expected_frame(res.t, e.t)


def test_popup_appears_at_its_time_with_its_oval(browser, run):
    """Pop-up P1 is not drawn before its appear_at and is drawn (its fill colour at its
    centre) after; its oval's outline passes through the oval's end point."""
    res, html = run
    _open(browser, html)
    p1 = next(o for o in res.meta["obstacles"] if o["name"] == "P1")
    ev = next(e for e in res.events if e.kind == "popup" and e.detail["name"] == "P1")
    fill = np.array([214, 39, 40]) * 0.45 + 255 * 0.55

    def at(time_s):
        browser.execute_script("window.swarmViewer.seek(arguments[0])", time_s)
        return _pixels(browser, "map")

    def screen(x, y):
        return browser.execute_script(
            "return window.swarmViewer.toScreen(arguments[0], arguments[1])", x, y
        )

    before = at(p1["appear_at"] - 20.0)
    assert not _near(before, screen(*p1["center"]), fill, r=1, tol=12)
    after = at(ev.t + 5.0)
    assert _near(after, screen(*p1["center"]), fill, r=1, tol=12)
    (cx, cy), (a, _), th = ev.detail["center"], ev.detail["semi_axes"], ev.detail["angle"]
    tip = screen(cx + a * math.cos(th), cy + a * math.sin(th))
    assert _near(after, tip, _rgb("#d62728"), r=3, tol=60)


def test_hover_shows_that_uavs_details(browser, run):
    """Moving the mouse onto UAV 0 shows a tooltip with its .npz position and speed (UAVs
    are numbered from 0 everywhere, as in the events and `[[failure]] agent`)."""
    res, html = run
    _open(browser, html)
    k = _expected_frame(res.t, 100.0)
    browser.execute_script("window.swarmViewer.seek(arguments[0])", float(res.t[k]))
    _zoom_onto(browser, res.positions[k, 0], px_per_ft=0.4)
    x, y = _screen(browser, res.positions[k, 0])
    canvas = browser.find_element(By.ID, "map")
    w, h = canvas.size["width"], canvas.size["height"]
    ActionChains(browser).move_to_element_with_offset(
        canvas, round(x - w / 2), round(y - h / 2)
    ).perform()
    tip = browser.find_element(By.ID, "tip")
    assert tip.is_displayed()
    assert tip.text.startswith("UAV 0")
    assert f"x = {res.positions[k, 0, 0]:.1f} ft" in tip.text
    assert f"V = {res.speeds[k, 0]:.1f} ft/s" in tip.text


def test_play_advances_and_pause_stops(browser, run):
    """Play moves the frame forward; pause holds it."""
    res, html = run
    _open(browser, html)
    browser.find_element(By.ID, "play").click()
    time.sleep(0.5)
    browser.find_element(By.ID, "play").click()
    k = int(browser.find_element(By.ID, "clock").get_attribute("data-frame"))
    assert k > 0
    time.sleep(0.3)
    assert int(browser.find_element(By.ID, "clock").get_attribute("data-frame")) == k


def _over(bg: np.ndarray, rgb, alpha: float) -> np.ndarray:
    return np.asarray(rgb, dtype=float) * alpha + bg * (1 - alpha)


def test_moving_obstacle_is_drawn_where_its_track_says(browser, run, tmp_path):
    """With run-time tracks (the `obstacle_tracks()` contract), a radar is drawn at its
    scenario position plus that frame's offset, and no longer where it started."""
    res, _ = run
    moving = copy.copy(res)
    tracks = obstacle_tracks(res)
    i = next(n for n, o in enumerate(tracks) if o["kind"] == "radar")
    off = np.zeros((len(res.t), 2))
    off[:, 0] = np.linspace(0.0, 8000.0, len(res.t))
    tracks[i] = {**tracks[i], "offset": off}
    moving.obstacle_tracks = lambda: tracks
    html = moving.to_html(tmp_path / "moving.html")
    _open(browser, html)
    k = len(res.t) - 1
    browser.execute_script("window.swarmViewer.setFrame(arguments[0])", k)
    img = _pixels(browser, "map")
    sh = tracks[i]["shape"]
    p = np.asarray(sh.center) + [0.0, 0.5 * sh.radius]  # off the label at the centre
    # white, under the danger area's orange at 0.10, under the radar's red at 0.30
    fill = _over(_over(np.full(3, 255.0), (255, 160, 0), 0.10), (214, 39, 40), 0.30)
    assert _near(img, _screen(browser, p + off[k]), fill, r=1, tol=12)
    assert not _near(img, _screen(browser, p), fill, r=1, tol=12)


def test_static_tracks_follow_the_scenario(run):
    """The tracks of a loaded .npz with fixed obstacles: the scenario's shapes, zero
    offsets, a pop-up visible from its appear_at on and a known obstacle always."""
    res, _ = run
    sc = sw.Scenario.from_dict(res.scenario)
    tracks = obstacle_tracks(res)
    obs = sc.obstacles()
    assert [o["label"] for o in tracks] == [o["label"] for o in obs]
    for tr, o in zip(tracks, obs, strict=True):
        assert np.ravel(tr["shape"].aabb()) == pytest.approx(np.ravel(o["shape"].aabb()))
        assert tr["offset"].shape == (len(res.t), 2) and not tr["offset"].any()
        want = res.t >= o["appear_at"] if o["popup"] else np.ones(len(res.t), bool)
        np.testing.assert_array_equal(tr["visible"], want)


def test_sweep_report_table_and_plots(browser, tmp_path):
    """The sweep report lists one summary row per grid point whose mean matches the
    mean of the records computed here, has a plot per (grid key, finite metric), and
    opens without JavaScript errors."""
    sc = sw.Scenario.builtin("tracking").replace(**{"sim.duration": 20.0})
    table = sw.sweep(sc, seeds=2, grid={"controller.boundary_layer": [1.0, 3.0]}, executor="serial")
    html = sweep_report(table, tmp_path / "sweep.html")
    _open_plain(browser, html)
    assert _severe(browser) == []
    rows = browser.find_elements(By.CSS_SELECTOR, "#summary tbody tr")
    assert len(rows) == 2
    head = [th.text for th in browser.find_elements(By.CSS_SELECTOR, "#summary th")]
    col = head.index("tracking_rms")
    recs = table.to_records()
    for r, phi in zip(rows, (1.0, 3.0), strict=True):
        cell = r.find_elements(By.TAG_NAME, "td")[col].text
        want = np.mean([x["tracking_rms"] for x in recs if x["controller.boundary_layer"] == phi])
        assert float(cell.split(" ± ")[0]) == pytest.approx(want, rel=1e-3)
    finite = [m for m in METRICS if np.isfinite([float(x[m]) for x in recs]).any()]
    assert len(browser.find_elements(By.CSS_SELECTOR, ".plots svg")) == len(finite)


def _open_plain(browser, path):
    browser.get_log("browser")
    browser.get(path.as_uri())
    WebDriverWait(browser, 30).until(
        lambda b: b.execute_script("return document.readyState") == "complete"
    )


def _page_json(html) -> dict:
    import json
    import re

    text = html.read_text(encoding="utf-8")
    m = re.search(r'<script id="swarm-data" type="application/json">(.*?)</script>', text, re.S)
    return json.loads(m.group(1))


def test_cli_run_html_writes_the_replay_of_that_run(tmp_path):
    """`swarmsmc run ... --html` writes out/trajectory.html for the run it saved."""
    out = tmp_path / "out"
    argv = ["run", "tracking", "--set", "sim.duration=12", "--out", str(out)]
    assert cli.main([*argv, "--no-plot", "--no-progress", "--html"]) == 0
    res = Result.load(out / "trajectory.npz")
    d = _page_json(out / "trajectory.html")
    assert (d["T"], d["N"]) == res.positions.shape[:2]
    assert d["limits"]["u1"] == pytest.approx(1.5 * 32.174)  # tracking: the default limits
    assert d["limits"]["V"] == [100.0, 300.0]


def test_cli_view_bad_file_is_a_clear_error(tmp_path, capsys):
    """`swarmsmc view` on a file that is not a result exits 2 and names the file."""
    bad = tmp_path / "nope.npz"
    bad.write_text("not a zip")
    assert cli.main(["view", str(bad)]) == 2
    assert "nope.npz" in capsys.readouterr().err
    assert cli.main(["view", str(tmp_path / "missing.csv")]) == 2
    assert "missing.csv" in capsys.readouterr().err


def test_cli_view_sweep_csv_writes_its_report(tmp_path):
    """`swarmsmc view sweep.csv` writes the report beside it, one summary row per point."""
    sc = sw.Scenario.builtin("tracking").replace(**{"sim.duration": 10.0})
    table = sw.sweep(sc, seeds=2, grid={"swarm.speed": [180.0, 200.0]}, executor="serial")
    csv = table.to_csv(tmp_path / "sweep.csv")
    assert cli.main(["view", str(csv)]) == 0
    text = (tmp_path / "sweep.html").read_text(encoding="utf-8")
    assert text.count("<tr>") == 2 + len(table.summary()) + len(table)  # 2 header rows


def test_sweep_report_without_a_grid_plots_against_the_seed(tmp_path):
    """A seeds-only sweep still gets one plot per finite metric (against the seed) and
    a one-row summary."""
    sc = sw.Scenario.builtin("tracking").replace(**{"sim.duration": 10.0})
    table = sw.sweep(sc, seeds=3, executor="serial")
    text = sweep_report(table, tmp_path / "seeds.html").read_text(encoding="utf-8")
    recs = table.to_records()
    finite = [m for m in METRICS if np.isfinite([float(x[m]) for x in recs]).any()]
    assert text.count("<svg") == len(finite)
    assert text.count("<tr>") == 2 + 1 + len(recs)


def test_a_double_integrators_replay_names_its_inertial_controls(browser, tmp_path):
    """In a real browser: a hover run opens without errors and its table and panels say
    u_x and u_y (inertial), not the point mass's u1 and u2."""
    sc = sw.Scenario.builtin("hover").replace(**{"sim.duration": 60.0})
    html = sw.simulate(sc).to_html(tmp_path / "hover.html")
    _open(browser, html)
    assert _severe(browser) == []
    assert browser.execute_script("return window.__errors") == []
    heads = browser.execute_script(
        "return [...document.querySelectorAll('#uavs thead th')].map(h => h.textContent)"
    )
    assert heads[5:7] == ["u_x", "u_y"]


# -- issue 23, item 14 -----------------------------------------------------------------
@pytest.fixture(scope="module")
def relocated(tmp_path_factory):
    """`swarmsmc run relocate --html`, the built-in. Before, it crashed with "Out of
    range float values are not JSON compliant" (res.path joins the paths flown with a
    NaN row) and wrote no page."""
    out = tmp_path_factory.mktemp("relocate") / "out"
    argv = ["run", "relocate", "--out", str(out), "--no-plot", "--no-progress", "--html"]
    assert cli.main(argv) == 0
    return Result.load(out / "trajectory.npz"), out / "trajectory.html"


def test_a_relocated_run_replays_in_the_browser_with_every_path(browser, relocated):
    """The page opens in chromium without errors, and it carries each path flown (the
    .npz's `res.paths`, split at its NaN rows) as its own polyline, point for point."""
    res, html = relocated
    assert len(res.paths) == 2 and np.isnan(res.path[:, 0]).any()
    _open(browser, html)
    assert _severe(browser) == []
    assert browser.execute_script("return window.__errors") == []
    js = "return JSON.parse(document.getElementById('swarm-data').textContent).paths"
    paths = browser.execute_script(js)
    assert len(paths) == len(res.paths)
    for got, want in zip(paths, res.paths, strict=True):
        np.testing.assert_array_equal(np.array(got), want)
    # `swarmsmc view` of the saved run writes the same page
    again = html.with_name("again.html")
    assert cli.main(["view", str(html.with_suffix(".npz")), "--out", str(again)]) == 0
    assert again.read_bytes() == html.read_bytes()


HOSTILE_NAME = "a</script><!--<script>b & c > d \u2028 e"


def test_a_name_with_script_markup_does_not_stop_the_page(browser, tmp_path):
    """A scenario and an obstacle named with `</script><!--<script>`: before, the
    parser read the rest of the page as script data and the page never ran (no
    `ready`). Now the embedded JSON carries no raw `<`, `>` or `&`, the page runs,
    and the browser shows the names as given."""
    sc = sw.Scenario.builtin("tactical").replace(
        **{"name": HOSTILE_NAME, "sim.duration": 30.0, "obstacle[0].name": HOSTILE_NAME}
    )
    html = sw.simulate(sc).to_html(tmp_path / "hostile.html")
    text = html.read_text(encoding="utf-8")
    data = text.split('<script id="swarm-data" type="application/json">')[1].split("</script>")[0]
    assert not set(data) & {"<", ">", "&", "\u2028", "\u2029"}
    _open(browser, html)
    assert _severe(browser) == [] and browser.execute_script("return window.__errors") == []
    assert browser.title == f"{HOSTILE_NAME}: 6 UAVs, {_page_json(html)['T']} frames"
    labels = browser.execute_script(
        "return JSON.parse(document.getElementById('swarm-data').textContent)"
        ".obstacles.map(o => o.label)"
    )
    assert HOSTILE_NAME in labels


def test_a_lone_surrogate_in_a_name_gives_a_whole_page(browser, tmp_path):
    """Before, the page was cut where the name came (UTF-8 cannot hold a lone
    surrogate): 0 bytes of a ~50 kB page were written. Now the whole page is valid
    UTF-8, runs, and shows U+FFFD in the title for the surrogate. (A scenario name
    with one is refused at load since; a title passed to to_html is the way in.)"""
    sc = sw.Scenario.builtin("tracking").replace(**{"sim.duration": 10.0})
    html = sw.simulate(sc).to_html(tmp_path / "surrogate.html", title="bad\ud800name: 6 UAVs")
    text = html.read_bytes().decode("utf-8")  # strict: it would raise on a cut character
    assert text.rstrip().endswith("</html>")
    _open(browser, html)
    assert _severe(browser) == [] and browser.execute_script("return window.__errors") == []
    assert browser.title.startswith("bad\ufffdname: 6 UAVs")


def test_a_non_finite_number_for_the_page_is_a_clear_error(tmp_path):
    """A NaN where the page needs a number says where it is, and writes nothing."""
    import dataclasses

    res = sw.simulate(sw.Scenario.builtin("tracking").replace(**{"sim.duration": 5.0}))
    bad = dataclasses.replace(res, events=[*res.events, sw.Event(math.nan, "goal", None, {})])
    where = re.escape(f"page['events'][{len(res.events)}]['t']")
    with pytest.raises(sw.ScenarioError, match=f"to_html: {where} is not a finite number"):
        bad.to_html(tmp_path / "x.html")
    assert not (tmp_path / "x.html").exists()


def test_a_decentralized_run_shows_links_estimates_and_zones(browser, tmp_path):
    """A run whose UAVs sense within 250 ft and estimate the SGC by consensus, through a
    jamming zone: the page opens without errors, offers the links and estimates toggles,
    draws a link (grey) at the midpoint of a pair within range only while links are on,
    each UAV's estimate (+ in its colour) where the .npz says, and the zone's outline."""
    d = (
        sw.Scenario.builtin("tracking")
        .replace(
            **{
                "sim.duration": 20.0,
                "sensing.range": 250.0,
                "communication.sgc": "consensus",
                "communication.latency": 0.5,
            }
        )
        .to_dict()
    )
    d["zone"] = [
        {"effect": "jamming", "kind": "circle", "center": [0.0, 0.0], "radius": 800.0, "name": "J"}
    ]
    res = sw.simulate(sw.Scenario.from_dict(d))
    html = res.to_html(tmp_path / "dec.html")
    b = _open(browser, html)
    assert not _severe(b)
    assert b.find_element(By.ID, "links-box").is_displayed()
    assert b.find_element(By.ID, "est-box").is_displayed()
    k = len(res.t) - 1
    b.execute_script("window.swarmViewer.setFrame(arguments[0])", k)
    x = res.positions[k]
    dd = np.hypot(*(x[:, None] - x[None]).transpose(2, 0, 1))
    dd[dd > 250.0] = -1.0  # the widest pair within range: room between its two UAVs
    i, j = np.unravel_index(np.argmax(dd), dd.shape)
    assert 0 < dd[i, j] <= 250.0
    _zoom_onto(b, (x[i] + x[j]) / 2, 150.0 / dd[i, j])
    mid = _screen(b, (x[i] + x[j]) / 2)
    off = _pixels(b, "map")
    b.find_element(By.ID, "links").click()
    on = _pixels(b, "map")
    grey = np.array([191.0, 191.0, 191.0])  # 25 % black on white
    assert _near(on, mid, grey, r=1, tol=30) and not _near(off, mid, grey, r=1, tol=30)
    # The estimates (+ in the UAVs' colours; they overlap within a foot, so the last
    # drawn shows) where the .npz has them, and nothing of those colours without them.
    e0 = _screen(b, res.sgc_estimates[k, 0])
    cols = ["#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b"]
    assert any(_near(on, e0, _rgb(c), r=2, tol=40) for c in cols)
    b.find_element(By.ID, "est").click()
    bare = _pixels(b, "map")
    assert not any(_near(bare, e0, _rgb(c), r=2, tol=40) for c in cols)
    # The zone's outline at the top of its circle, away from the trails along the path
    # (fit first).
    b.find_element(By.ID, "fit").click()
    full = _pixels(b, "map")
    c = (0.0, 800.0)
    px, py = (round(v) for v in _screen(b, c))
    patch = full[py - 3 : py + 4, px - 3 : px + 4].reshape(-1, 3)
    red = (patch[:, 0] - patch[:, 1] > 50) & (patch[:, 0] - patch[:, 2] > 50)
    assert red.any(), "the jamming zone's (red, dotted) outline is not drawn there"


def _head_on(tmp_path):
    """Two double integrators ordered at each other; the filter keeps them 30 ft apart."""
    sc = sw.Scenario.from_dict(
        {
            "sim": {"dt": 0.01, "duration": 25.0, "record_every": 5},
            "swarm": {
                "model": "double-integrator",
                "positions": [[-300.0, 0.0], [300.0, 0.0]],
                "speed": 0.0,
                "c1": 0.01,
                "c3": 2000.0,
                "spacing": 100.0,
            },
            "vehicle": {"speed_range": [0.0, 100.0], "accel_max_g": 1.0},
            "mission": {"start": [0.0, 0.0], "goal": [0.0, 50000.0], "speed": 10.0},
            "safety": {"filter": "cbf", "distance": 30.0},
        }
    )
    sim = sw.Simulator(sc)
    sim.command(0, [20.0, 0.0])
    sim.command(1, [-20.0, 0.0])
    sim.run()
    return sim.result()


def test_the_filter_rings_the_uavs_whose_command_it_changed(browser, tmp_path):
    """A run with the safety filter: the page offers its toggle, and at a frame where the
    .npz says the filter changed UAV 0's command, an orange ring surrounds UAV 0 (and is
    gone with the toggle off); at a frame where it kept the command, no ring."""
    res = _head_on(tmp_path)
    changed = np.flatnonzero(res.safety[:, 0] == 1)
    kept = np.flatnonzero(res.safety[:, 0] == 0)
    assert changed.size and kept.size
    b = _open(browser, res.to_html(tmp_path / "shield.html"))
    assert not _severe(b)
    assert b.find_element(By.ID, "shield-box").is_displayed()

    def ring(k: int) -> bool:
        b.execute_script("window.swarmViewer.setFrame(arguments[0])", int(k))
        img = _pixels(b, "map")
        x, y = _screen(b, res.positions[k, 0])
        scale = b.execute_script("return window.swarmViewer.scale()")
        r = max(4.0, min(9.0, 0.5 * 100.0 * scale)) + 4.0
        hits = 0
        for a in np.linspace(0, 2 * np.pi, 24, endpoint=False):
            p = (x + r * np.cos(a), y + r * np.sin(a))
            hits += _near(img, p, _rgb("#ff8c00"), r=1, tol=30)
        return hits >= 12

    k_on = int(changed[len(changed) // 2])
    _zoom_onto(b, res.positions[k_on, 0], 3.0)
    assert ring(k_on)
    assert not ring(int(kept[0]))
    b.find_element(By.ID, "shield").click()
    assert not ring(k_on)


def test_follow_mode_keeps_the_swarm_centred_and_large(browser, run):
    """Guards issue 26's follow camera: in the fitted view the 6-UAV swarm is a few
    pixels across; with "follow" on, the view is centred on the SGC of the frame shown
    (the .npz's), the SGC's black dot is at the canvas centre, the scale is many times the
    fitted one, and each UAV's triangle is drawn at its .npz position in its colour;
    moving to another frame keeps the SGC centred; "f" turns it off again."""
    res, html = run
    b = _open(browser, html)
    k = len(res.t) // 2
    b.execute_script("window.swarmViewer.setFrame(arguments[0])", k)
    fitted = b.execute_script("return window.swarmViewer.scale()")
    b.find_element(By.ID, "follow").click()
    assert b.execute_script("return window.swarmViewer.scale()") > 10 * fitted
    for kk in (k, k + 40):
        b.execute_script("window.swarmViewer.setFrame(arguments[0])", kk)
        cx, cy = b.execute_script("return window.swarmViewer.centre()")
        assert (cx, cy) == pytest.approx(tuple(res.sgc[kk]), rel=1e-5, abs=0.05)
        img = _pixels(b, "map")
        h, w = img.shape[:2]
        assert _near(img, (w / 2, h / 2), np.zeros(3), r=2, tol=40), "no SGC dot at the centre"
        cols = ["#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b"]
        for i in range(res.positions.shape[1]):
            assert _near(img, _screen(b, res.positions[kk, i]), _rgb(cols[i]), r=2, tol=40), i
    b.find_element(By.TAG_NAME, "body").send_keys("f")
    b.execute_script("window.swarmViewer.setFrame(arguments[0])", k + 80)
    cx, cy = b.execute_script("return window.swarmViewer.centre()")
    assert (cx, cy) == pytest.approx(tuple(res.sgc[k + 40]), rel=1e-5, abs=0.05)


def _through_a_circle():
    """One point mass flown by command (nothing turns it) through a circle of 200 ft."""
    sc = sw.Scenario.from_dict(
        {
            "sim": {"dt": 0.01, "duration": 30.0, "record_every": 10},
            "swarm": {
                "positions": [[0.0, 0.0]],
                "speed": 200.0,
                "heading_deg": 0.0,
                "c1": 0.01,
                "c3": 2000.0,
                "spacing": 100.0,
            },
            "mission": {
                "start": [0.0, 0.0],
                "goal": [9000.0, 0.0],
                "speed": 200.0,
                "waypoints": [[0.0, 0.0], [9000.0, 0.0]],
            },
            "obstacle": [{"kind": "circle", "name": "C", "center": [3000.0, 0.0], "radius": 200.0}],
        }
    )
    sim = sw.Simulator(sc)
    sim.command(0, [0.0, 0.0])
    return sim.run()


def test_the_goal_collisions_and_near_misses_are_marked(browser, tmp_path):
    """Guards issue 26's markers: a point mass flown (by command, so nothing turns it)
    through a circle: a red × where the .npz has it at the collision's start, not drawn
    before that time; a red tick on the timeline at that time; the goal's green
    circle where the scenario puts it."""
    res = _through_a_circle()
    hit = next(e for e in res.events if e.kind == "collision")
    k_hit = int(np.searchsorted(res.t, hit.t))
    b = _open(browser, res.to_html(tmp_path / "marks.html"))
    assert not _severe(b)
    red = _rgb("#d62728")
    b.execute_script("window.swarmViewer.setFrame(arguments[0])", len(res.t) - 1)
    img = _pixels(b, "map")
    x, y = _screen(b, res.positions[k_hit, 0])
    assert _near(img, (x + 4, y + 4), red, r=1, tol=40)
    tol = sw.Scenario.from_dict(res.scenario)["mission.goal_tolerance"]
    on_ring = [
        _near(img, _screen(b, (9000.0 + tol * np.cos(a), tol * np.sin(a))), _rgb("#2ca02c"), r=2)
        for a in np.linspace(0, 2 * np.pi, 24, endpoint=False)
    ]
    assert sum(on_ring) >= 8, "no goal circle (dashed green, of the goal tolerance)"
    b.execute_script("window.swarmViewer.setFrame(arguments[0])", max(k_hit - 5, 0))
    before = _pixels(b, "map")
    assert not _near(before, (x + 4, y + 4), red, r=1, tol=40)
    tx, ty = b.execute_script("return window.swarmViewer.timelineMark(arguments[0])", hit.t)
    assert _near(_pixels(b, "series"), (tx, ty), red, r=1, tol=40)
    b.find_element(By.ID, "marks").click()
    b.execute_script("window.swarmViewer.setFrame(arguments[0])", len(res.t) - 1)
    assert not _near(_pixels(b, "map"), (x + 4, y + 4), red, r=1, tol=40)


def test_the_pngs_mark_collisions_and_near_misses(tmp_path):
    """Guards issue 26: the trajectory plot marks where a collision began (a red ×, at
    the UAV's recorded position then) and where each near miss began in the frames (an
    orange ○ at the pair's midpoint), counted in the legend; checked against the events
    and a brute-force pair search over the recorded frames."""
    import matplotlib

    matplotlib.use("Agg")
    from swarmsmc import plot

    res = sw.simulate(sw.Scenario.builtin("crossing"))  # seed 0: a pair squeezed to 11.5 ft
    ax = plot.trajectories(res)
    d = res.stats["near_miss_distance"]
    x = res.positions
    dd = np.linalg.norm(x[:, :, None] - x[:, None], axis=-1)
    close = (dd < d) & ~np.eye(x.shape[1], dtype=bool)
    starts = close[1:] & ~close[:-1]
    want = int(close[0].sum() // 2 + starts.sum() // 2)
    assert want >= 1
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert f"near miss ({want} in the frames)" in labels
    assert not any(lab.startswith("collision") for lab in labels)  # none in this run
    hit = _through_a_circle()
    (e,) = [e for e in hit.events if e.kind == "collision"]
    ax2 = plot.trajectories(hit)
    assert "collision (1 episode(s))" in [t.get_text() for t in ax2.get_legend().get_texts()]
    (pts,) = [c for c in ax2.collections if c.get_label().startswith("collision")]
    k = int(np.searchsorted(hit.t, e.t))
    np.testing.assert_allclose(pts.get_offsets()[0], hit.positions[k, 0])
    import matplotlib.pyplot as plt

    plt.close("all")
