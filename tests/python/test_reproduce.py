"""swarmsmc.reproduce: one run of reproduce() writes every figure of §5 and report.md;
the figures are real pictures and the report's Table 1 is the saved run's minima."""

import math
import re

import numpy as np
import pytest
import swarmsmc as sw
from PIL import Image
from swarmsmc.reproduce import PAPER_TABLE1, reproduce

FIGURES = [
    "fig4a_aggregation",
    "fig4b_formation",
    "fig5_potential",
    "fig6_foraging",
    "fig7_tracking",
    "fig7_time_series",
    "fig8_tactical",
    "fig9_N1",
    "fig10_N2",
    "fig11_P1",
    "fig12_P2",
    "tactical_time_series",
    "beyond_decentralized",
]


@pytest.fixture(scope="module")
def out(tmp_path_factory):
    """The directory of one reproduce() run (about 5 s), shared by this module."""
    d = tmp_path_factory.mktemp("reproduce")
    report = reproduce(d)
    assert report == d / "report.md"
    return d


@pytest.fixture(scope="module")
def report(out):
    """The text of report.md."""
    return (out / "report.md").read_text(encoding="utf-8")


def table1(report):
    """The rows of the report's Table 1, as lists of cell strings."""
    part = report.split("### Table 1", 1)[1]
    rows = []
    for ln in part.splitlines()[1:]:
        if rows and not ln.startswith("|"):
            break
        if re.match(r"^\|\s*\d+\s*\|", ln):
            rows.append([c.strip() for c in ln.strip().strip("|").split("|")])
    return rows


@pytest.mark.parametrize("name", FIGURES)
def test_figure_is_written_wide_and_not_blank(out, name):
    """Each listed PNG exists, is at least 800 px wide and is not a blank canvas."""
    path = out / f"{name}.png"
    assert path.is_file()
    with Image.open(path) as im:
        assert im.format == "PNG"
        assert im.size[0] >= 800
        a = np.asarray(im.convert("L"), dtype=float)
    assert a.std() > 5.0


def test_report_and_run_are_written(out, report):
    """report.md and the tactical run's tactical.npz are written, the report has sections."""
    assert (out / "tactical.npz").is_file()
    for head in ("## Fig. 4a", "## Fig. 4b", "## Figs 5 and 6", "## Fig. 7", "### Table 1"):
        assert head in report


def test_report_links_only_written_images(out, report):
    """Every image the report links to exists, and every listed figure is linked."""
    links = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", report)
    assert links
    for link in links:
        assert (out / link).is_file(), link
    assert {f"{n}.png" for n in FIGURES} <= set(links)


def test_table1_equals_the_saved_runs_minima(out, report):
    """Table 1 prints Result.load(tactical.npz).min_distances() to two decimals."""
    m = sw.Result.load(out / "tactical.npz").min_distances()
    rows = table1(report)
    assert len(rows) == len(m) == 6
    for i, row in enumerate(rows):
        assert row[0] == str(i)  # 0-based, like Event.agent and [[failure]] agent
        for col, field in ((1, "inter_uav"), (3, "known_obstacle"), (5, "popup")):
            v = float(m[field][i])
            if math.isnan(v):
                assert row[col] == "—"
            else:
                assert float(row[col]) == pytest.approx(v, abs=0.005 + 1e-9)
                assert row[col] == f"{v:.2f}"


def test_table1_quotes_the_papers_numbers(report):
    """The paper columns of Table 1 are the paper's values."""
    rows = table1(report)
    for i, row in enumerate(rows):
        assert float(row[2]) == PAPER_TABLE1["inter_uav"][i]
        assert float(row[4]) == PAPER_TABLE1["known_obstacle"][i]
        assert float(row[6]) == PAPER_TABLE1["popup"][i]


def test_report_states_275_7_against_273(report):
    """The δ row gives eq. (7)'s 275.7 ft beside the paper's 273 ft."""
    delta = math.sqrt(1e4 * math.log(20.0 / 0.01))
    assert f"{delta:.1f}" == "275.7"
    line = next(ln for ln in report.splitlines() if "275.7" in ln)
    assert "273" in line
    assert sw.Scenario.builtin("aggregation").spacing == pytest.approx(delta, rel=1e-9)


# -- the decentralized section (issue 24) -----------------------------------------------
DECENTRAL = "## Decentralized: the paper's method without exact information"


def decentral_rows(report):
    """The section's table as {(varied, value): [cells]}."""
    part = report.split(DECENTRAL, 1)[1].split("\n## ", 1)[0]
    rows = {}
    for ln in part.splitlines():
        cells = [c.strip() for c in ln.strip().strip("|").split("|")]
        if ln.startswith("|") and len(cells) == 9 and cells[0] not in ("varied", "---"):
            rows[(cells[0], cells[1])] = cells[2:]
    return rows


def cell(a):
    a = np.asarray(a)
    return f"{a.mean():.2f} [{a.min():.2f}–{a.max():.2f}]"


def test_decentral_section_has_every_point(report):
    """One row for the exact reference and one per latency, loss and sensing range."""
    rows = decentral_rows(report)
    want = [("exact SGC (the paper)", "—")]
    want += [("latency", f"{v:g} s") for v in (0.0, 0.1, 0.2, 0.5, 1.0)]
    want += [("loss", f"{v:g}") for v in (0.0, 0.1, 0.2, 0.3, 0.5)]
    want += [("sensing range", f"{v:g} δ") for v in (2, 4, 6, 10)]
    assert list(rows) == want
    for cells in rows.values():
        assert cells[4] == "3/3" and cells[5] == "0"  # every run arrives, no collision


@pytest.mark.parametrize(
    ("row", "overrides"),
    [
        (("latency", "0.2 s"), {"communication.latency": 0.2}),
        (("sensing range", "2 δ"), {"sensing.range": 200.0}),
    ],
)
def test_decentral_numbers_are_direct_simulate_calls(report, row, overrides):
    """A point of the table, recomputed here from sw.simulate on `tracking` with
    sgc = "consensus" and seeds 0, 1, 2, without the section's helpers."""
    sc = sw.Scenario.builtin("tracking")
    runs = [
        sw.simulate(sc.replace(**{"communication.sgc": "consensus", "sim.seed": s, **overrides}))
        for s in (0, 1, 2)
    ]
    got = decentral_rows(report)[row]
    assert got[0] == cell([r.tracking_rms() for r in runs])
    assert got[1] == cell([r.stats["sgc_estimate_rms"] for r in runs])
    assert got[2] == cell([np.nanmin(r.min_distances().inter_uav) for r in runs])
    assert got[3] == cell([np.nanmin(r.min_distances().known_obstacle) for r in runs])


def test_decentral_exact_row_is_the_papers_run(report):
    """The reference row is `tracking` as the paper flies it (exact SGC): no estimate
    error, and the same tracking RMS as a plain run of each seed."""
    sc = sw.Scenario.builtin("tracking")
    runs = [sw.simulate(sc.replace(**{"sim.seed": s})) for s in (0, 1, 2)]
    got = decentral_rows(report)[("exact SGC (the paper)", "—")]
    assert got[0] == cell([r.tracking_rms() for r in runs])
    assert got[1] == "0.00 [0.00–0.00]"
