"""Size and time to open of the HTML replay (``Result.to_html``) in headless chromium.

    .venv/bin/python benches/viewer_open.py [--rounds R] [--out DIR]

Runs ``tactical`` (6 UAVs), ``tracking`` with 200 UAVs (spawn radius 2000 ft) and
``tactical`` with 200 UAVs (spawn radius 3000 ft: a long, crowded run), writes
each as HTML, then opens each file R times in a fresh tab of Debian's headless chromium
(chromedriver + selenium) and reports the file size, the time to write it, and the time
from navigation start to the end of the page's first drawing (``swarmViewer.readyAt``,
``performance.now()``: parsing, decoding the arrays, drawing the field and the panel),
median and max over the rounds; then the drawing rate while playing (frames drawn in
2 s of playback divided by 2 s). Needs the ``test`` extra and ``chromium chromium-driver``.
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

import swarmsmc as sw

RUNS = {
    "tactical": ("tactical", {}),
    "tracking-200": ("tracking", {"swarm.count": 200, "swarm.spawn.radius": 2000.0}),
    "tactical-200": ("tactical", {"swarm.count": 200, "swarm.spawn.radius": 3000.0}),
}


def _browser():
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    opts = webdriver.ChromeOptions()
    opts.binary_location = "/usr/bin/chromium"
    for a in ("--headless=new", "--no-sandbox", "--disable-gpu", "--window-size=1400,1000"):
        opts.add_argument(a)
    return webdriver.Chrome(service=Service("/usr/bin/chromedriver"), options=opts)


def _open_ms(drv, path: Path) -> float:
    from selenium.webdriver.support.ui import WebDriverWait

    drv.get("about:blank")
    drv.get(path.as_uri())
    WebDriverWait(drv, 120).until(
        lambda b: b.execute_script("return document.body.dataset.ready === '1'")
    )
    errors = drv.execute_script("return window.__errors")
    if errors:
        raise RuntimeError(f"{path}: {errors}")
    return float(drv.execute_script("return window.swarmViewer.readyAt"))


def _fps(drv) -> float:
    n0 = drv.execute_script("window.swarmViewer.play(); return window.swarmViewer.drawn()")
    time.sleep(2.0)
    n1 = drv.execute_script(
        "const n = window.swarmViewer.drawn(); window.swarmViewer.pause(); return n"
    )
    return (n1 - n0) / 2.0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--out", default="target/viewer-bench")
    a = ap.parse_args()
    out = Path(a.out).resolve()
    out.mkdir(parents=True, exist_ok=True)
    files = {}
    for name, (base, over) in RUNS.items():
        sc = sw.Scenario.builtin(base).replace(**over) if over else sw.Scenario.builtin(base)
        res = sw.simulate(sc)
        t0 = time.perf_counter()
        p = res.to_html(out / f"{name}.html")
        files[name] = (p, time.perf_counter() - t0, res.positions.shape)
    drv = _browser()
    try:
        print(
            f"{'run':14} {'UAVs':>5} {'frames':>7} {'size MB':>8} {'write s':>8} "
            f"{'open ms (median)':>17} {'open ms (max)':>14} {'play fps':>9}"
        )
        for name, (p, wt, (T, N, _)) in files.items():
            ms = [_open_ms(drv, p) for _ in range(a.rounds)]
            fps = _fps(drv)
            print(
                f"{name:14} {N:>5} {T:>7} {p.stat().st_size / 1e6:>8.2f} {wt:>8.2f} "
                f"{statistics.median(ms):>17.0f} {max(ms):>14.0f} {fps:>9.0f}"
            )
    finally:
        drv.quit()


if __name__ == "__main__":
    main()
