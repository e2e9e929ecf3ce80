"""How large the viewer's pages are and how long they take to open: a 256³
voxel scene (the 3D S-field, and a field of random boxes) with the answer
of a 20-module 3-RPS chain, its loop animated, in headless Chromium.

    python benches/view_page.py [--out DIR] [--loads 3]

Prints a markdown table (benches/view-results.md has one). Needs plotly,
selenium, Pillow, chromium and chromedriver. Each page is opened `--loads`
times in a fresh tab; the times are medians, from the navigation's start:
the document parsed (DOMContentLoaded: plotly.js read and compiled), the
figure drawn (Plotly.newPlot's promise, the page's post script), and the
first WebGL frame after it (the next animation frame). Then the time to
show another frame of the animation (Plotly.animate to it, redrawn), and
of turning the camera (Plotly.relayout of scene.camera.eye, redrawn; the
median of 8 turns).
"""

from __future__ import annotations

import argparse
import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import dahm

N = 256
MARK = (
    "window.dahmDrawn = performance.now();"
    " requestAnimationFrame(function () { requestAnimationFrame(function () {"
    " window.dahmFirstFrame = performance.now(); }); });"
)


def boxes_field(n: int, count: int, seed: int) -> np.ndarray:
    """A random-ish n³ occupancy: `count` boxes of 2–24 cells a side, none within n/8 of the base."""
    rng = np.random.default_rng(seed)
    occ = np.zeros((n, n, n), dtype=bool)
    c = n // 2
    placed = 0
    while placed < count:
        size = rng.integers(2, 25, 3)
        lo = rng.integers(0, n - size)
        centre = lo + size / 2
        if np.all(np.abs(centre - c) < n // 8 + size / 2):
            continue
        occ[lo[0] : lo[0] + size[0], lo[1] : lo[1] + size[1], lo[2] : lo[2] + size[2]] = True
        placed += 1
    return occ


def scenes():
    m = dahm.Manipulator.rps(20)
    # The field's walls keep their cell offsets at any n (docs/algorithm.md §4.5): the paper's cell size
    # (3/80) puts them where the paper has them, the grid reaching ±4.8.
    yield "3D S-field, n = 256", m, dahm.ObstacleGrid.s_field(dim=3, n=N, half_size=1.5 * N / 80), 3
    yield "400 random boxes, n = 256", m, dahm.ObstacleGrid(boxes_field(N, 400, 1), m.reach), 2


def driver():
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    options = webdriver.ChromeOptions()
    options.binary_location = shutil.which("chromium") or shutil.which("google-chrome")
    for arg in (
        "--headless=new",
        "--use-angle=swiftshader",
        "--enable-unsafe-swiftshader",
        "--no-sandbox",
        "--disable-dev-shm-usage",
        "--window-size=1200,900",
        "--host-resolver-rules=MAP * ~NOTFOUND",
        "--proxy-server=127.0.0.1:9",
    ):
        options.add_argument(arg)
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    return webdriver.Chrome(service=Service(shutil.which("chromedriver")), options=options)


def open_times(d, path: Path, loads: int) -> dict[str, float]:
    """Median times (ms) of opening the page, and of showing its last frame."""
    runs = []
    for _ in range(loads):
        d.get("about:blank")
        d.get(path.as_uri())
        deadline = time.time() + 120
        while d.execute_script("return window.dahmFirstFrame === undefined"):
            assert time.time() < deadline, f"{path.name} was not drawn in 120 s"
            time.sleep(0.05)
        t = d.execute_script(
            "const n = performance.getEntriesByType('navigation')[0];"
            "return [n.domContentLoadedEventEnd, window.dahmDrawn, window.dahmFirstFrame];"
        )
        frame = d.execute_async_script(
            "const done = arguments[arguments.length - 1], g = document.querySelector('.js-plotly-plot');"
            "const names = (g._transitionData._frames || []).map(f => f.name);"
            "if (!names.length) { done(null); return; }"
            "const t0 = performance.now();"
            "Plotly.animate(g, [names[0]], {mode: 'immediate', frame: {duration: 0, redraw: true},"
            " transition: {duration: 0}}).then(() => requestAnimationFrame(() => done(performance.now() - t0)));"
        )
        turn = d.execute_async_script(
            "const done = arguments[arguments.length - 1], g = document.querySelector('.js-plotly-plot');"
            "const times = []; let k = 0;"
            "function step() {"
            "  if (k >= 8) { times.sort((a, b) => a - b); done(times[4]); return; }"
            "  const t0 = performance.now(), a = 0.4 * ++k;"
            "  Plotly.relayout(g, {'scene.camera.eye': {x: 1.8 * Math.cos(a), y: 1.8 * Math.sin(a), z: 1.0}})"
            "    .then(() => requestAnimationFrame(() => { times.push(performance.now() - t0); step(); }));"
            "}"
            "step();"
        )
        severe = [e["message"] for e in d.get_log("browser") if e["level"] == "SEVERE"]
        assert not severe, severe
        runs.append((*t, frame, turn))
    d.save_screenshot(str(path.with_suffix(".png")))  # the last frame shown
    med = [statistics.median(r[k] for r in runs) if runs[0][k] is not None else float("nan") for k in range(5)]
    return dict(parsed=med[0], drawn=med[1], first_frame=med[2], frame_change=med[3], turn=med[4])


def main(argv: list[str]) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--out", type=Path, default=None, help="where to write the pages (default a temporary folder)")
    p.add_argument("--loads", type=int, default=3)
    args = p.parse_args(argv)
    out = args.out or Path(tempfile.mkdtemp(prefix="dahm-view-bench-"))
    out.mkdir(parents=True, exist_ok=True)
    d = driver()
    rows = []
    try:
        # The floor: plotly.js alone, one 3D point.
        import plotly.graph_objects as go

        page = out / "baseline.html"
        go.Figure(go.Scatter3d(x=[0], y=[0], z=[0])).write_html(page, post_script=MARK)
        times = open_times(d, page, args.loads)
        rows.append(("plotly.js alone", 0, "one 3D point", 0.0, 0.0, page.stat().st_size / 1e6, float("nan"), times))
        for name, m, grid, seed in scenes():
            t0 = time.perf_counter()
            quads = len(grid._core.surface())
            print(f"{name}: the core's merged surface in {time.perf_counter() - t0:.2f} s", file=sys.stderr)
            targets, _ = dahm.real_targets(m, grid, count=1, seed=seed)
            sol = dahm.solve(m, targets[0], grid, seed=seed)
            for what, label in ((sol.config, "answer"), (sol, f"loop ({len(sol.trace)} steps)")):
                t0 = time.perf_counter()
                fig = dahm.view(m, what, grid)
                built = time.perf_counter() - t0
                page = out / f"{name.split(',')[0].replace(' ', '-')}-{label.split()[0]}.html"
                t0 = time.perf_counter()
                fig.write_html(page, post_script=MARK)
                written = time.perf_counter() - t0
                cdn = page.with_suffix(".cdn.html")
                fig.write_html(cdn, include_plotlyjs="cdn", post_script=MARK)
                times = open_times(d, page, args.loads)
                rows.append(
                    (name, quads, label, built, written, page.stat().st_size / 1e6, cdn.stat().st_size / 1e6, times)
                )
                print(rows[-1], file=sys.stderr, flush=True)
    finally:
        d.quit()
    print(
        "| scene | merged faces | shown | build (s) | write (s) | page (MB) | page, CDN (MB) "
        "| parsed (ms) | drawn (ms) | first frame (ms) | next frame (ms) | camera turn (ms) |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for name, quads, label, built, written, size, cdn, t in rows:
        frame = "—" if np.isnan(t["frame_change"]) else f"{t['frame_change']:.0f}"
        small = "—" if np.isnan(cdn) else f"{cdn:.2f}"
        print(
            f"| {name} | {quads} | {label} | {built:.2f} | {written:.2f} | {size:.2f} | {small} "
            f"| {t['parsed']:.0f} | {t['drawn']:.0f} | {t['first_frame']:.0f} | {frame} | {t['turn']:.0f} |"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
