"""What the viewer's browser tests share: opening a page in the session's chromium,
its severe console messages, and reading pixels off a canvas; the chromium session."""

import io
import shutil

import numpy as np
import pytest
from selenium import webdriver
from selenium.webdriver.chrome.service import Service
from selenium.webdriver.common.by import By
from selenium.webdriver.support.ui import WebDriverWait


def _binary(*names: str) -> str:
    for n in names:
        p = shutil.which(n)
        if p:
            return p
    pytest.fail(f"none of {names} on PATH: .ci/run installs Debian's chromium and chromium-driver")


def chromium():
    """A headless chromium session (a fixture's body: yields the driver, then quits)."""
    opts = webdriver.ChromeOptions()
    opts.binary_location = _binary("chromium", "chromium-browser")
    for a in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage"):
        opts.add_argument(a)
    opts.add_argument("--window-size=1400,1000")
    opts.add_argument("--force-device-scale-factor=1")
    opts.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    drv = webdriver.Chrome(service=Service(_binary("chromedriver")), options=opts)
    yield drv
    drv.quit()


def _open(browser, path):
    browser.get_log("browser")  # drop what an earlier page logged
    browser.get(path.as_uri())
    WebDriverWait(browser, 30).until(
        lambda b: b.execute_script("return document.body.dataset.ready === '1'")
    )
    return browser


def _severe(browser) -> list[str]:
    return [e["message"] for e in browser.get_log("browser") if e["level"] == "SEVERE"]


def _pixels(browser, element_id: str) -> np.ndarray:
    from matplotlib import image

    png = browser.find_element(By.ID, element_id).screenshot_as_png
    return (image.imread(io.BytesIO(png))[..., :3] * 255).round()


def _rgb(hexcolor: str) -> np.ndarray:
    return np.array([int(hexcolor[i : i + 2], 16) for i in (1, 3, 5)], dtype=float)


def _near(img: np.ndarray, xy, rgb: np.ndarray, r: int = 3, tol: float = 40.0) -> bool:
    x, y = round(xy[0]), round(xy[1])
    patch = img[max(y - r, 0) : y + r + 1, max(x - r, 0) : x + r + 1].reshape(-1, 3)
    return bool(np.any(np.abs(patch - rgb).max(axis=1) <= tol))
