"""How fast the DDPG page trains in a real browser, against headless over the same steps.

    PYTHONPATH=. python bench/page_speed.py               # 3 windows of 8 s
    PYTHONPATH=. python bench/page_speed.py --windows 5 --seconds 10

A steadier figure than ``browser_solve.py``'s time to solve, for comparing designs: it
leaves out the click, the last evaluation and the browser showing the message, and
measures only how much slower the trainer runs while its page is open and drawing.
A server of its own and a learner's browser (``bench/appserver.py``), warmed up by the
home page and one visit to /ddpg. Per window: a new tab on /ddpg presses Train, waits
for step 800 (past the warm-up steps), then reads the page's "Env steps" at the start
and the end of the window, and the CPU time of Chromium's processes and of the server (``/proc``).
Then, headless, a trainer with the page's settings is brought to the start's step count
and timed over the same steps. Prints, per window, the steps, both times, the in-page
slowdown (window / headless), and the cores Chromium and the server used.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from bench.appserver import cpu_s, learner_browser, running_app, visit_home
from bench.browser_solve import open_ddpg
from ddpg_core.agents import get_algo
from ddpg_core.trainer import Trainer, set_torch_threads

START_AFTER = 800  # env steps: past the 500 random warm-up steps and the first evaluation


def chromium_cpu_seconds() -> float:
    """CPU time of every Chromium process now running."""
    total = 0.0
    for entry in Path("/proc").iterdir():
        try:
            if entry.name.isdigit() and "chrom" in (entry / "comm").read_text():
                total += cpu_s(int(entry.name))
        except OSError:  # a process that ended meanwhile
            continue
    return total


def env_steps(page) -> int:
    return int(page.locator('[data-testid="stMetricValue"]').first.inner_text().replace(",", ""))


def headless_seconds(seed: int, start: int, end: int) -> float:
    """Seconds a trainer with the page's settings takes from step ``start`` to ``end``."""
    trainer = Trainer("ddpg", get_algo("ddpg").config("fast"), "Pendulum-v1", seed,
                      record_states=True)  # fmt: skip
    trainer.run(steps=start)
    began = time.perf_counter()
    trainer.run(steps=end - start)
    return time.perf_counter() - began


def window(browser, server, seconds: float) -> str:
    page = open_ddpg(browser, server.url, 0)
    page.get_by_role("button", name="Train", exact=True).click()
    while env_steps(page) < START_AFTER:
        page.wait_for_timeout(200)
    start, chromium, served, began = (
        env_steps(page), chromium_cpu_seconds(), cpu_s(server.pid), time.perf_counter()
    )  # fmt: skip
    page.wait_for_timeout(1_000 * seconds)
    end, wall = env_steps(page), time.perf_counter() - began
    chromium, served = chromium_cpu_seconds() - chromium, cpu_s(server.pid) - served
    page.close()
    head = headless_seconds(0, start, end)
    return (
        f"steps {start:,} -> {end:,}: {wall:.1f} s on the page, {head:.2f} s headless "
        f"(in-page slowdown {wall / head:.2f}x); Chromium {chromium / wall:.2f} cores, "
        f"server {served / wall:.2f} cores"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--windows", type=int, default=3)
    parser.add_argument("--seconds", type=float, default=8.0, help="length of a window")
    args = parser.parse_args()
    set_torch_threads(1)
    log = Path(tempfile.gettempdir()) / "page_speed.log"
    with running_app(log) as server, learner_browser() as browser:
        visit_home(browser, server.url)
        open_ddpg(browser, server.url, 0).close()
        for i in range(args.windows):
            print(f"window {i}: {window(browser, server, args.seconds)}", flush=True)


if __name__ == "__main__":
    main()
