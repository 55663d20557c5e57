"""What the viewer's browser tests share: opening a page in the session's chromium,
its severe console messages, and reading pixels off a canvas."""

import io

import numpy as np
from selenium.webdriver.common.by import By
from selenium.webdriver.support.ui import WebDriverWait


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
