"""How long a live knob takes to reach the page's view while its trainer trains.

    PYTHONPATH=. python bench/knob_latency.py                 # 40 moves of τ, 2 workers busy
    PYTHONPATH=. python bench/knob_latency.py --moves 100 --busy 0

What the τ slider costs the page's script between the rerun and the redraw that shows the
new τ: ``LiveRun.set_config`` (the messages it sends to the worker and waits for) and the
``turn()`` the drawing takes after it (a sync, if one is due). One DDPG run of the DDPG
lesson's recipe trains in the default pool; ``--busy`` other runs train beside it, so its
worker answers between chunks as in a class. Prints the median and 90th percentile of the
page's wait, the messages per move (counted on the run's pipe), how many redraws
still showed the old τ, and the hops of one move in the page's process: the functions of
``ddpg_core`` that its set_config and turn called, and the modules they are in (a
profiler, ``sys.setprofile``, on one more move after the timed ones).
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import sys
import time

from ddpg_core.agents import get_algo
from ddpg_core.serve.live_run import LiveRun
from ddpg_core.trainer import recipe

BUILD = recipe("ddpg", "Pendulum-v1", seed=0)


def _training_run(config) -> LiveRun:
    run = LiveRun(config)
    run.rebuild(BUILD)
    run.start()
    while run.view.steps < 300:  # past the warm-up: every chunk learns
        time.sleep(0.05)
        run.sync()
    return run


def _move(run: LiveRun, tau: float) -> tuple[float, bool]:
    """One move of the slider: the page's wait until it draws, and whether its view
    showed ``tau`` in that drawing."""
    started = time.perf_counter()
    run.set_config(dataclasses.replace(run.config, tau=tau))
    with run.turn() as view:
        shown = view.config.tau == tau
    return time.perf_counter() - started, shown


def _hops(run: LiveRun) -> tuple[int, int]:
    """The distinct ``ddpg_core`` functions one move calls in the page's process, and
    their modules."""
    called: set[tuple[str, str]] = set()

    def profile(frame, event, _arg) -> None:
        module = frame.f_globals.get("__name__", "")
        if event == "call" and module.startswith("ddpg_core"):
            called.add((module, frame.f_code.co_qualname))

    sys.setprofile(profile)
    try:
        _move(run, 0.02)
    finally:
        sys.setprofile(None)
    return len(called), len({module for module, _ in called})


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--moves", type=int, default=40)
    parser.add_argument("--busy", type=int, default=2, help="other runs training meanwhile")
    args = parser.parse_args()
    config = get_algo("ddpg").config()
    others = [_training_run(config) for _ in range(args.busy)]
    run = _training_run(config)
    calls: list[str] = []
    real = run._remote._call
    run._remote._call = lambda op, *a: calls.append(op) or real(op, *a)  # count the messages
    moves = []
    for i in range(args.moves):
        time.sleep(0.3)  # a learner drags the slider: a move every few tenths of a second
        for other in others:
            other.sync()  # their pages are looking, so they keep training
        moves.append(_move(run, 0.01 + 0.01 * (i % 2)))
    functions, modules = _hops(run)
    waits_ms = sorted(1_000 * wait for wait, _ in moves)
    stale = sum(not shown for _, shown in moves)
    p90 = waits_ms[int(0.9 * (len(waits_ms) - 1))]
    print(f"{args.moves} moves of τ, {args.busy} other runs training: page waits median "
          f"{statistics.median(waits_ms):.1f} ms, p90 {p90:.1f} ms; messages per move "
          f"{len(calls) / args.moves:.2f} ({', '.join(sorted(set(calls)))}); the redraw showed "
          f"the old τ {stale} times; one move calls {functions} functions of ddpg_core in "
          f"{modules} modules here")  # fmt: skip
    for each in (run, *others):
        each.pause()


if __name__ == "__main__":
    main()
