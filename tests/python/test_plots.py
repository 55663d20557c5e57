"""swarmsmc.plot: every drawing function draws on the Axes it is given (no new figure)
and returns it; compare() covers its metrics; animate() writes a GIF of the run, an
.mp4 only with ffmpeg; `swarmsmc run --animate` writes PNGs and a GIF."""

import dataclasses
import os
import subprocess
import sys
import time
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pytest
import swarmsmc as sw
from matplotlib import animation
from PIL import Image
from swarmsmc import plot

SCRIPT = Path(sys.executable).with_name("swarmsmc")


def n_artists(ax) -> int:
    """Lines, patches, collections, texts and images on one Axes."""
    return sum(len(x) for x in (ax.lines, ax.patches, ax.collections, ax.texts, ax.images))


def png_stats(path):
    """(width, pixel standard deviation) of an image file."""
    with Image.open(path) as im:
        a = np.asarray(im.convert("L"), dtype=float)
        return im.size[0], float(a.std())


@pytest.fixture(scope="module")
def tracking():
    """The built-in tracking run (6 UAVs, about 150 s, three known threats)."""
    return sw.simulate("tracking")


@pytest.fixture(scope="module")
def tactical():
    """The built-in tactical run, with its two pop-up threats."""
    return sw.simulate("tactical")


@pytest.fixture
def fresh_ax():
    """A new Axes, the figure count once it exists, and cleanup afterwards."""
    fig, ax = plt.subplots()
    yield ax, len(plt.get_fignums())
    plt.close(fig)


def drew_here(ax, before_figs, before_artists, returned):
    """The call returned `ax`, put artists on it and opened no figure."""
    assert returned is ax
    assert n_artists(ax) > before_artists
    assert len(plt.get_fignums()) == before_figs


def test_trajectories_draws_on_the_given_axes(fresh_ax, tracking):
    """trajectories(ax=) draws the tracks on that Axes and returns it."""
    ax, figs = fresh_ax
    out = plot.trajectories(tracking, ax=ax)
    drew_here(ax, figs, 0, out)
    assert len(ax.lines) >= tracking.positions.shape[1]


def test_zoom_draws_on_the_given_axes(fresh_ax, tactical):
    """zoom(ax=) draws on that Axes, returns it and sets the requested window."""
    ax, figs = fresh_ax
    out = plot.zoom(tactical, (46336.0, 33642.0), 3000.0, ax=ax, title="P1")
    drew_here(ax, figs, 0, out)
    assert ax.get_xlim() == pytest.approx((43336.0, 49336.0))
    assert ax.get_title() == "P1"


def test_time_series_draws_on_the_given_axes(tracking):
    """time_series(axes=) draws a line on each of the four given Axes and returns them."""
    fig, axes = plt.subplots(4, 1)
    try:
        figs = len(plt.get_fignums())
        out = plot.time_series(tracking, axes=axes)
        assert out is axes
        assert all(len(a.lines) > 0 for a in axes)
        assert len(plt.get_fignums()) == figs
    finally:
        plt.close(fig)


def test_potential_field_draws_on_the_given_axes(fresh_ax):
    """potential_field(ax=) puts its contours on that Axes, in the same figure."""
    ax, figs = fresh_ax
    out = plot.potential_field(sw.Scenario.builtin("foraging"), ax=ax, resolution=40)
    drew_here(ax, figs, 0, out)


def test_draw_obstacles_draws_on_the_given_axes(fresh_ax, tactical):
    """draw_obstacles(ax, ...) adds the field and, with a result, the pop-up ovals."""
    ax, figs = fresh_ax
    out = plot.draw_obstacles(ax, sw.Scenario.builtin("tactical"))
    drew_here(ax, figs, 0, out)
    n = n_artists(ax)
    plot.draw_obstacles(ax, tactical.scenario, tactical)
    ovals = sum(e.kind == "popup" and e.detail["reshaped"] for e in tactical.events)
    assert ovals == 2
    assert n_artists(ax) >= 2 * n + ovals


def test_draw_obstacles_can_leave_popups_out(fresh_ax):
    """popups=False draws fewer artists than the full field (the two pop-ups are left out)."""
    ax, _ = fresh_ax
    sc = sw.Scenario.builtin("tactical")
    plot.draw_obstacles(ax, sc, labels=False)
    full = n_artists(ax)
    ax.cla()
    plot.draw_obstacles(ax, sc, labels=False, popups=False)
    assert n_artists(ax) == full - 2 * 2


@pytest.mark.parametrize("metric", plot.COMPARE_METRICS)
def test_compare_draws_each_metric_on_the_given_axes(fresh_ax, tracking, tactical, metric):
    """compare(ax=, metric=) draws a line or bars per run on that Axes, with a legend."""
    ax, figs = fresh_ax
    out = plot.compare([tracking, tactical], ["tracking", "tactical"], ax=ax, metric=metric)
    drew_here(ax, figs, 0, out)
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert labels == ["tracking", "tactical"]
    if metric in ("tracking_error", "sliding", "speed", "nearest"):
        assert len(ax.lines) == 2
        assert np.all(np.isfinite(ax.lines[0].get_ydata()))


def test_compare_bars_match_table1_and_reference(fresh_ax, tactical):
    """Bar heights are the Table 1 minima; reference= adds one more bar per UAV."""
    from swarmsmc.reproduce import PAPER_TABLE1

    ax, _ = fresh_ax
    plot.compare(
        [tactical],
        ["swarmsmc"],
        ax=ax,
        metric="min_inter_uav",
        reference={"paper": PAPER_TABLE1["inter_uav"]},
    )
    heights = [p.get_height() for p in ax.patches]
    n = len(tactical.min_distances())
    assert len(heights) == 2 * n
    assert heights[:n] == pytest.approx(list(tactical.min_distances().inter_uav))
    assert heights[n:] == pytest.approx(PAPER_TABLE1["inter_uav"])


def test_compare_tracking_error_is_the_result_method(fresh_ax, tracking):
    """The tracking_error lines are Result.tracking_error() against Result.t."""
    ax, _ = fresh_ax
    plot.compare([tracking], ["a"], ax=ax)
    np.testing.assert_allclose(ax.lines[0].get_xdata(), tracking.t)
    np.testing.assert_allclose(ax.lines[0].get_ydata(), tracking.tracking_error())


def test_compare_rejects_bad_input(tracking):
    """An unknown metric or a label count that does not match raises ValueError."""
    with pytest.raises(ValueError, match="unknown metric"):
        plot.compare([tracking], ["a"], metric="nope")
    with pytest.raises(ValueError, match="label"):
        plot.compare([tracking], ["a", "b"])
    plt.close("all")


def test_animate_writes_a_gif_quickly(tmp_path, tracking):
    """A short run animates to a GIF of more than 10 frames within a few seconds."""
    figs = len(plt.get_fignums())
    t0 = time.perf_counter()
    out = plot.animate(tracking, tmp_path / "run.gif", max_frames=60)
    wall = time.perf_counter() - t0
    assert out == tmp_path / "run.gif"
    with Image.open(out) as im:
        assert 10 < im.n_frames <= 60
        assert im.size[0] >= 200
    assert wall < 10.0
    assert len(plt.get_fignums()) == figs


def test_animate_subsamples_to_max_frames(tmp_path, tracking):
    """The frame count is min(max_frames, recorded frames), the run is not cut short."""
    out = plot.animate(tracking, tmp_path / "few.gif", max_frames=12, trail=3)
    with Image.open(out) as im:
        assert im.n_frames == 12
        first = np.asarray(im.convert("RGB"), dtype=int)
        im.seek(im.n_frames - 1)
        last = np.asarray(im.convert("RGB"), dtype=int)
    assert np.abs(first - last).sum() > 0


def test_animate_shows_popups_at_their_event_time(tactical):
    """Each pop-up is scheduled at its "popup" event time, circle and oval both."""
    sched = plot._popup_schedule(tactical, tactical.scenario)
    events = [e for e in tactical.events if e.kind == "popup"]
    assert [p["t"] for p in sched] == [e.t for e in events]
    for p, e in zip(sched, events, strict=True):
        r = np.hypot(*(p["circle"] - e.detail["center"]).T)
        assert r == pytest.approx(np.full(len(r), min(e.detail["semi_axes"])), rel=1e-6)
        assert p["oval"] is not None
        r = np.hypot(*(p["oval"] - e.detail["center"]).T)
        assert r.max() == pytest.approx(max(e.detail["semi_axes"]), rel=1e-3)


def test_animate_tactical_popups_appear_at_event_time(tmp_path, tactical):
    """With the swarm held still, red appears only after P1's event: circle, then oval."""
    still = dataclasses.replace(
        tactical,
        positions=np.broadcast_to(tactical.positions[:1], tactical.positions.shape),
        sgc=np.broadcast_to(tactical.sgc[:1], tactical.sgc.shape),
    )
    out = plot.animate(still, tmp_path / "tac.gif", max_frames=30, trail=0)
    t = tactical.t[plot._frame_indices(len(tactical.t), 30)]
    t1 = min(e.t for e in tactical.events if e.kind == "popup")
    kb = int(np.searchsorted(t, t1)) - 1  # the last frame before P1 is detected

    def red(k):
        im.seek(k)
        a = np.asarray(im.convert("RGB"), dtype=int)
        return int(np.sum((a[..., 0] > 150) & (a[..., 1] < 140) & (a[..., 2] < 140)))

    with Image.open(out) as im:
        assert im.n_frames == 30
        r0, rb, circle, oval = red(0), red(kb), red(kb + 1), red(kb + 2)
    assert rb == r0
    assert circle > rb
    assert oval > circle


def test_animate_mp4_works_or_says_ffmpeg_is_missing(tmp_path, tracking):
    """An .mp4 is written with ffmpeg, or a clear RuntimeError says to install it."""
    path = tmp_path / "run.mp4"
    if animation.FFMpegWriter.isAvailable():
        out = plot.animate(tracking, path, max_frames=20)
        assert out.stat().st_size > 0
    else:
        with pytest.raises(RuntimeError, match=r"^ffmpeg not found: install ffmpeg or write"):
            plot.animate(tracking, path, max_frames=20)
        assert not path.exists()


def test_animate_rejects_other_formats(tmp_path, tracking):
    """A suffix other than .gif or .mp4 raises ValueError."""
    with pytest.raises(ValueError, match=r"\.gif or an \.mp4"):
        plot.animate(tracking, tmp_path / "run.avi")


@pytest.fixture(scope="module")
def cli_run(tmp_path_factory):
    """One `swarmsmc run tracking --out res --animate` in a fresh directory."""
    cwd = tmp_path_factory.mktemp("cli")
    cmd = [str(SCRIPT)] if SCRIPT.exists() else [sys.executable, "-m", "swarmsmc.cli"]
    env = dict(os.environ, MPLBACKEND="Agg", PYTHONIOENCODING="utf-8")
    proc = subprocess.run(
        [*cmd, "run", "tracking", "--out", "res", "--animate", "--no-progress"],
        cwd=cwd,
        env=env,
        capture_output=True,
        text=True,
        encoding="utf-8",
        timeout=120,
    )
    return proc, cwd / "res"


@pytest.mark.parametrize("name", ["trajectory.png", "time_series.png"])
def test_cli_pngs_are_wide_and_not_blank(cli_run, name):
    """`swarmsmc run tracking` writes PNGs at least 800 px wide with visible content."""
    proc, out = cli_run
    assert proc.returncode == 0, proc.stderr
    width, std = png_stats(out / name)
    assert width >= 800
    assert std > 5.0


def test_cli_animate_writes_and_prints_the_gif(cli_run):
    """`--animate` writes DIR/trajectory.gif (many frames) and prints its path."""
    proc, out = cli_run
    assert proc.returncode == 0, proc.stderr
    gif = out / "trajectory.gif"
    assert f"wrote {Path('res') / 'trajectory.gif'}" in proc.stdout
    with Image.open(gif) as im:
        assert im.n_frames > 10


def test_trajectories_draw_the_zones_where_they_act(tmp_path):
    """The `decentralized` built-in's jamming zone J1 (centre (16000, 8000), radius
    1500 ft) is drawn: a dotted red outline through the circle's top, labelled, and a
    run without zones draws no such line."""
    from swarmsmc import plot

    res = sw.simulate(sw.Scenario.builtin("decentralized"))
    ax = plot.trajectories(res)
    dotted = [ln for ln in ax.lines if ln.get_linestyle() == ":" and ln.get_color() == "#d62728"]
    assert len(dotted) == 1
    x, y = dotted[0].get_data()
    assert np.allclose(np.hypot(x - 16000.0, y - 8000.0), 1500.0, atol=1.0)
    assert any("J1 (jamming)" in t.get_text() for t in ax.texts)
    bare = plot.trajectories(sw.simulate(sw.Scenario.builtin("tracking")))
    assert not [
        ln for ln in bare.lines if ln.get_color() == "#d62728" and ln.get_linestyle() == ":"
    ]


def test_a_refused_reference_opens_no_figure(tracking):
    # Guards compare(): reference= with a time-history metric raised only after it had
    # opened a pyplot figure, which was left open.
    before = plt.get_fignums()
    with pytest.raises(ValueError, match="reference= only applies to the Table 1 metrics"):
        plot.compare([tracking], metric="tracking_error", reference={"paper": [1.0] * 6})
    assert plt.get_fignums() == before


@pytest.mark.parametrize("name", ["aggregation", "formation"])
def test_the_potential_field_of_a_world_with_neither_goal_nor_obstacle_is_flat(name):
    """Third hostile review: plot.potential_field raised "cannot reshape array of size
    1" for the built-ins with no goal and no obstacle (the field was the scalar 0). It
    draws the flat field: every contour value is 0."""
    ax = plot.potential_field(sw.Scenario.builtin(name))
    cs = [c for c in ax.collections if hasattr(c, "levels")]
    assert cs and np.allclose(np.asarray(cs[0].get_array(), dtype=float), 0.0)
    plt.close(ax.figure)
