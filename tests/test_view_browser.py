"""The viewer's pages in a real browser: headless Chromium driven by
selenium, with no network. For a 2D and a 3D page of each kind (a solution
with its trace, a plan, a workspace map): the page opens with no console
error, the figure holds the traces the Python figure has, the screenshot is
not blank and shows the manipulator's colour where the manipulator is, and
pressing play or moving the slider changes the frame shown; in 2D, the
mouse on a module shows its hover label.

Skipped, saying why, where selenium, chromium or chromedriver is missing;
with DAHM_REQUIRE_BROWSER=1 (CI sets it) they fail instead. Headless
Chromium draws WebGL (plotly's 3D) only with its software renderer, hence
--use-angle=swiftshader --enable-unsafe-swiftshader.
"""

from __future__ import annotations

import io
import os
import re
import shutil
import time
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

import dahm
from dahm.viewer import COLOURS

REQUIRED = os.environ.get("DAHM_REQUIRE_BROWSER") == "1"
BROWSERS = ("chromium", "chromium-browser", "google-chrome")
WINDOW = (1000, 760)


def _missing() -> tuple[str | None, str | None, str | None]:
    """(chromium, chromedriver, what is missing)."""
    for module in ("selenium", "plotly", "PIL"):
        try:
            __import__(module)
        except ImportError:
            return None, None, f"the Python package {module} is not installed (pip install '.[test]')"
    browser = next((p for p in map(shutil.which, BROWSERS) if p), None)
    driver = shutil.which("chromedriver")
    if browser is None or driver is None:
        what = " and ".join(n for n, p in (("chromium", browser), ("chromedriver", driver)) if p is None)
        return None, None, f"{what} not found on PATH (Debian: apt-get install chromium chromium-driver)"
    return browser, driver, None


@pytest.fixture(scope="module")
def browser():
    binary, driver_path, missing = _missing()
    if missing:
        if REQUIRED:
            pytest.fail(f"DAHM_REQUIRE_BROWSER=1, but {missing}")
        pytest.skip(f"no browser for the viewer's browser tests: {missing}")
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    options = webdriver.ChromeOptions()
    options.binary_location = binary
    for arg in (
        "--headless=new",
        "--use-angle=swiftshader",
        "--enable-unsafe-swiftshader",
        "--no-sandbox",
        "--disable-dev-shm-usage",
        f"--window-size={WINDOW[0]},{WINDOW[1]}",
        "--force-device-scale-factor=1",
        "--hide-scrollbars",
        # No network: every host resolves to nothing, every request goes to a closed proxy.
        "--host-resolver-rules=MAP * ~NOTFOUND",
        "--proxy-server=127.0.0.1:9",
    ):
        options.add_argument(arg)
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    driver = webdriver.Chrome(service=Service(driver_path), options=options)
    driver.set_page_load_timeout(60)
    yield driver
    driver.quit()


# ----------------------------------------------------------------- the pages
@dataclass(frozen=True)
class PlanLike:
    configs: np.ndarray
    switches: tuple
    status: str = "ok"
    collision_free: bool = True


def plan_between(start, goal) -> PlanLike:
    cfg = np.array(start, dtype=np.int64)
    configs, switches = [cfg.copy()], []
    for i in [i for i in range(len(cfg)) if cfg[i] != goal[i]][::-1]:
        switches.append(((i, int(cfg[i]), int(goal[i])),))
        cfg[i] = goal[i]
        configs.append(cfg.copy())
    return PlanLike(np.array(configs), tuple(switches))


@dataclass
class Page:
    path: Path
    fig: object
    m: dahm.Manipulator
    config: np.ndarray | None  # the configuration the page opens on (None: a map)


@pytest.fixture(scope="module")
def pages(tmp_path_factory, browser):
    out = tmp_path_factory.mktemp("pages")
    made = {}
    for dim in (2, 3):
        m = dahm.Manipulator.vgt(20) if dim == 2 else dahm.Manipulator.rps(10)
        grid = dahm.ObstacleGrid.s_field() if dim == 2 else dahm.ObstacleGrid.s_field(dim=3, n=32, half_size=m.reach)
        frames, configs = dahm.real_targets(m, grid, 2, seed=7 if dim == 2 else 3)
        sol = dahm.solve(m, frames[0], grid, seed=7 if dim == 2 else 3)
        assert len(sol.trace) > 3
        plan = plan_between(configs[0], configs[1])
        small = dahm.Manipulator.vgt(6) if dim == 2 else dahm.Manipulator.rps(4)
        small_grid = dahm.ObstacleGrid.s_field(dim=dim, n=32, half_size=small.reach)
        ws = dahm.workspace(small, small_grid, n=48 if dim == 2 else 24)
        for kind, fig, man, config in (
            ("solution", dahm.view(m, sol, grid), m, sol.config),
            ("plan", dahm.view(m, plan, grid, samples=3), m, plan.configs[0]),
            ("workspace", dahm.view(small, ws, small_grid), small, None),
        ):
            path = out / f"{dim}d-{kind}.html"
            fig.write_html(path)  # the default page: plotly.js embedded
            made[f"{dim}d-{kind}"] = Page(path, fig, man, config)
    return made


# ----------------------------------------------------------------- reading the page
READY = """
const g = document.querySelector('.js-plotly-plot');
if (!g || !g._fullLayout || !g.querySelector('.main-svg')) return false;
if (g._fullLayout.scene && !(g._fullLayout.scene._scene && g._fullLayout.scene._scene.glplot)) return false;
return true;
"""

# Screen position (CSS pixels of the window) of data points: 2D through the axes, 3D through the WebGL camera.
PROJECT = """
const g = document.querySelector('.js-plotly-plot'), L = g._fullLayout, box = g.getBoundingClientRect();
const out = [];
if (!L.scene) {
  for (const p of arguments[0]) {
    out.push([box.left + L.xaxis._offset + L.xaxis.l2p(p[0]), box.top + L.yaxis._offset + L.yaxis.l2p(p[1])]);
  }
  return out;
}
const s = L.scene._scene, c = s.glplot.cameraParams, r = s.glplot.canvas.getBoundingClientRect();
function mul(m, v) {
  const o = [0, 0, 0, 0];
  for (let i = 0; i < 4; i++) for (let k = 0; k < 4; k++) o[i] += m[k * 4 + i] * v[k];
  return o;
}
for (const p of arguments[0]) {
  const v = [p[0] * s.dataScale[0], p[1] * s.dataScale[1], p[2] * s.dataScale[2], 1];
  const q = mul(c.projection, mul(c.view, mul(c.model, v)));
  out.push([r.left + (q[0] / q[3] + 1) / 2 * r.width, r.top + (1 - q[1] / q[3]) / 2 * r.height]);
}
return out;
"""


def open_page(driver, page: Page) -> None:
    driver.get_log("browser")  # what earlier pages logged
    driver.get(page.path.as_uri())
    deadline = time.time() + 30
    while not driver.execute_script(READY):
        assert time.time() < deadline, f"{page.path.name}: the figure was not drawn within 30 s"
        time.sleep(0.1)
    time.sleep(0.4)  # the first WebGL frame


def screenshot(driver) -> np.ndarray:
    from PIL import Image

    return np.asarray(Image.open(io.BytesIO(driver.get_screenshot_as_png())).convert("RGB")).astype(int)


def rgb(colour: str) -> np.ndarray:
    return np.array([int(colour[k : k + 2], 16) for k in (1, 3, 5)])


def near(img: np.ndarray, xy, colour: str, radius: int = 4, tol: float = 60.0) -> bool:
    """Whether a pixel within `radius` of `xy` has (nearly) the colour."""
    x, y = (int(round(v)) for v in xy)
    patch = img[max(0, y - radius) : y + radius + 1, max(0, x - radius) : x + radius + 1]
    return bool((np.linalg.norm(patch - rgb(colour), axis=2) < tol).any())


def severe(driver) -> list[str]:
    return [e["message"] for e in driver.get_log("browser") if e["level"] == "SEVERE"]


def title(driver) -> str:
    return driver.execute_script("return document.querySelector('.js-plotly-plot')._fullLayout.title.text")


def click_button(driver, label: str) -> None:
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.by import By

    (button,) = [b for b in driver.find_elements(By.CSS_SELECTOR, "g.updatemenu-button") if b.text.strip() == label]
    ActionChains(driver).move_to_element(button).click().perform()


def click_slider(driver, share: float) -> None:
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.by import By

    rail = driver.find_element(By.CSS_SELECTOR, "rect.slider-rail-touch-rect")
    w = rail.rect["width"]
    ActionChains(driver).move_to_element_with_offset(rail, int((share - 0.5) * w), 0).click().perform()


# ----------------------------------------------------------------- the tests
KINDS = [f"{d}d-{k}" for d in (2, 3) for k in ("solution", "plan", "workspace")]


@pytest.mark.parametrize("name", KINDS)
def test_the_page_opens_shows_the_figure_and_plays(browser, pages, name):
    page = pages[name]
    open_page(browser, page)
    assert severe(browser) == [], f"{name}: console errors"
    shown = browser.execute_script(
        "const g = document.querySelector('.js-plotly-plot');"
        "return [g.data.map(t => [t.type, t.name || '']), (g._transitionData._frames || []).length];"
    )
    assert shown[0] == [[t.type, t.name or ""] for t in page.fig.data]
    assert shown[1] == len(page.fig.frames)
    img = screenshot(browser)
    assert (np.abs(img - 255).sum(axis=2) > 30).mean() > 0.02, f"{name}: the screenshot is blank"
    if page.config is None:
        check_map(browser, page, img)
    else:
        check_modules(browser, page, img, name)
        if name == "2d-solution":
            check_hover(browser, page)
        if name.endswith("solution"):
            check_play(browser, page, img, name)
        else:
            check_slider(browser, page, img, name)
    assert severe(browser) == [], f"{name}: console errors"


def check_map(browser, page, img) -> None:
    """A map's densest cell is drawn in the colour scale's top (viridis yellow), where the cell is (2D);
    in 3D, the scale's colours are on the page."""
    trace = page.fig.data[0]
    if trace.type == "heatmap":
        z = np.asarray(trace.z, dtype=float)
        iy, ix = np.unravel_index(np.nanargmax(z), z.shape)
        (xy,) = browser.execute_script(PROJECT, [[float(trace.x[ix]), float(trace.y[iy])]])
        assert near(img, xy, "#fde725", radius=3, tol=70)
    else:
        viridis = np.array([[68, 1, 84], [59, 82, 139], [33, 145, 140], [94, 201, 98], [253, 231, 37]])
        hues = np.linalg.norm(img[:, :, None, :] - viridis[None, None], axis=3).min(axis=2) < 40
        assert hues.sum() > 200, "no colour of the map's scale on the page"


def check_modules(browser, page, img, name) -> None:
    """The manipulator's colour where its modules are (each module of the frame shown, at the centre of its
    corners), and not far from them."""
    m = page.m
    frames = m.module_frames(page.config)
    centres = []
    for i, (mod, j) in enumerate(zip(m.modules, page.config)):
        g = frames[i]
        c = mod.corners[j] @ g[:-1, :-1].T + g[:-1, -1]
        centres.append(c.mean(axis=0).tolist())
    where = browser.execute_script(PROJECT, centres)
    free = [near(img, xy, COLOURS["free"], radius=4 if m.dim == 2 else 6, tol=70) for xy in where]
    assert np.mean(free) > 0.6, f"{name}: the modules' colour is missing at {sum(not f for f in free)} modules"
    far = browser.execute_script(PROJECT, [[-1.4, -1.4] if m.dim == 2 else [-0.7, 0.7, -0.7]])[0]
    assert not near(img, far, COLOURS["free"], radius=4, tol=50)


def check_hover(browser, page) -> None:
    """The mouse on a module's corner shows a hover label: the module (a corner is shared with a
    neighbour: either), its state, what it meets."""
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.by import By

    m, i = page.m, 10
    g = m.module_frames(page.config)[i]
    corner = m.modules[i].corners[page.config[i]][1] @ g[:2, :2].T + g[:2, 2]
    ((x, y),) = browser.execute_script(PROJECT, [corner.tolist()])
    body = browser.find_element(By.TAG_NAME, "body")
    w, h = body.rect["width"], body.rect["height"]
    ActionChains(browser).move_to_element_with_offset(body, int(x - w / 2), int(y - h / 2)).perform()
    time.sleep(0.5)
    labels = [e.text for e in browser.find_elements(By.CSS_SELECTOR, "g.hovertext")]
    shown = [re.match(r"module (\d+)state (\d+)collides: no", t) for t in labels]
    assert any(s and int(s[1]) in (i - 1, i, i + 1) and int(s[2]) == page.config[int(s[1])] for s in shown), labels
    ActionChains(browser).move_by_offset(-int(x) + 5, -int(y) + 5).perform()  # away, before the screenshots


def changed(browser, img) -> float:
    return float((np.abs(screenshot(browser) - img).sum(axis=2) > 60).mean())


def check_play(browser, page, img, name) -> None:
    """Play, from the answer shown, starts the loop again at its first step; pause stops it."""
    before = title(browser)
    assert "step" in before and f"/{len(page.fig.frames)}" in before
    click_button(browser, "▶ play")
    time.sleep(1.2)
    click_button(browser, "pause")
    time.sleep(0.3)
    assert title(browser) != before, f"{name}: play did not change the frame"
    assert changed(browser, img) > 0.001, f"{name}: the picture did not change"


def check_slider(browser, page, img, name) -> None:
    """The slider's far end shows the plan's last switches."""
    before = title(browser)
    click_slider(browser, 0.98)
    time.sleep(0.8)
    active = browser.execute_script("return document.querySelector('.js-plotly-plot')._fullLayout.sliders[0].active")
    assert active > len(page.fig.frames) // 2, f"{name}: the slider did not move"
    assert title(browser) != before and "switch" in title(browser)
    assert changed(browser, img) > 0.001, f"{name}: the picture did not change"


def test_the_page_of_a_track_that_stopped_plays_to_the_target_not_reached(browser, tmp_path):
    """A `no-plan` track from dahm.track: the page opens with no console error and its slider's far end
    shows the target no plan reached, marked so."""
    m, grid = dahm.Manipulator.vgt(20), dahm.ObstacleGrid.s_field()
    frames, configs = dahm.real_targets(m, grid, 2, seed=3)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", dahm.DahmWarning)  # the refine answers' own notes
        track = dahm.track(m, frames, grid, start=configs[0])
    assert track.status == "no-plan"
    fig = dahm.view(m, track, grid, samples=3)
    page = Page(tmp_path / "2d-track.html", fig, m, track.plans[0].configs[0])
    fig.write_html(page.path)
    open_page(browser, page)
    assert severe(browser) == []
    img = screenshot(browser)
    check_modules(browser, page, img, "2d-track")
    assert "NOT REACHED" not in title(browser)
    click_slider(browser, 0.999)
    time.sleep(0.8)
    assert "NOT REACHED" in title(browser) and "not reached" in title(browser)
    assert changed(browser, img) > 0.001
    assert severe(browser) == []


def test_a_title_is_shown_as_typed_not_read_as_markup(browser, tmp_path):
    """Adversarial run 7, G4: a scene file named '<b>B....toml' bolded the page's title (plotly reads
    <, > and & in titles as markup)."""
    from selenium.webdriver.common.by import By

    m = dahm.Manipulator.vgt(4)
    typed = "<b>B<img src=x> & co.toml"
    fig = dahm.view(m, np.zeros(4, dtype=int), title=typed)
    page = Page(tmp_path / "title.html", fig, m, np.zeros(4, dtype=int))
    fig.write_html(page.path)
    open_page(browser, page)
    assert severe(browser) == []
    shown = browser.find_element(By.CSS_SELECTOR, "g.g-gtitle text")
    assert shown.text.startswith(typed)
    assert shown.find_elements(By.CSS_SELECTOR, "tspan[style*='bold']") == []
