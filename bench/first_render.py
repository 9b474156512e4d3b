"""How long each lesson takes to appear in a real browser, on a warm server.

    PYTHONPATH=. python bench/first_render.py            # every lesson, 3 visits each
    PYTHONPATH=. python bench/first_render.py --visits 5

Starts its own ``streamlit run app.py`` on loopback and warms it up: one visit to every
lesson, so every import is made and every process-wide cache is filled. Then, per
lesson and visit, a fresh Chromium tab (a new Streamlit session) opens the lesson's URL
and the clock runs from ``goto`` until the page's script has finished (Streamlit's
running indicator gone) with the lesson's title on screen. Prints each lesson's times
and the slowest.
"""

from __future__ import annotations

import argparse
import re
import statistics
import tempfile
import time
from pathlib import Path

from bench.appserver import RUNNING, chromium, running_app, visit_home
from ddpg_core.ui.lessons import LESSONS


def url_path(lesson_path: str) -> str:
    """Streamlit's URL for a page file: its name without the number prefix (home is /)."""
    name = re.sub(r"^\d+_", "", Path(lesson_path).stem)
    return "" if name == "home" else name


def first_render_s(browser, url: str) -> float:
    context = browser.new_context(viewport={"width": 1400, "height": 1000})
    page = context.new_page()
    page.set_default_timeout(120_000)
    start = time.perf_counter()
    page.goto(url)
    page.locator("h1").first.wait_for()
    page.wait_for_timeout(100)  # a run that has just been asked for shows its indicator
    page.wait_for_selector(RUNNING, state="detached")
    seconds = time.perf_counter() - start - 0.1
    context.close()
    return seconds


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--visits", type=int, default=3)
    args = parser.parse_args()
    log = Path(tempfile.gettempdir()) / "first_render.log"
    with running_app(log) as server, chromium() as browser:
        visit_home(browser, server.url)
        urls = {lesson.title: f"{server.url}/{url_path(lesson.path)}" for lesson in LESSONS}
        for url in urls.values():
            first_render_s(browser, url)  # warm-up: imports, caches
        slowest = 0.0
        for title, url in urls.items():
            times = [first_render_s(browser, url) for _ in range(args.visits)]
            slowest = max(slowest, *times)
            shown = ", ".join(f"{t:.2f}" for t in times)
            print(f"{title:28s} median {statistics.median(times):.2f} s  ({shown})", flush=True)
        print(f"slowest first render: {slowest:.2f} s")


if __name__ == "__main__":
    main()
