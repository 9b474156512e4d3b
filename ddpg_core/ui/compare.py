"""The Compare lesson's live comparison: every variant x seed trained together in a worker
process (``compare.Comparison`` in ``ddpg_core.serve.pool``), drawn from the page's view.

    spec = ComparisonSpec("Pendulum-v1", ("ddpg", "no-replay"), seeds=5, steps=6_000)
    live_comparison(spec, band="min–max", per_seed=False)

Train, Pause and Reset work as on the other lessons (``live.button_row``); any change of
the spec starts a new comparison. The buttons' keys are ``compare.train``, ``.pause`` and
``.reset``.
"""

from __future__ import annotations

import json

import streamlit as st

from ddpg_core import compare, viz
from ddpg_core.compare import Comparison, ComparisonSpec, ComparisonView
from ddpg_core.evaluation import solve_threshold
from ddpg_core.serve.live_run import LiveRun, Mirror
from ddpg_core.serve.pool import Build
from ddpg_core.ui.live import (
    DRAW_S,
    Button,
    button_row,
    server_pace,
    session_owner,
    tab_connected,
    turn_line,
)

MAX_SEEDS = 10  # seeds per variant on this page (the slider's end)
IQM_NOTE = (
    "IQM, the interquartile mean: the mean of the middle half of the seeds' last greedy "
    "returns, which one odd seed moves less than the mean. In brackets, a 95 % bootstrap "
    "interval: how far the IQM, or the probability that a run of one variant ends above a "
    "run of the other, could move on other seeds (Agarwal et al., 2021). It is not the "
    "spread of the runs: the chart shows every seed. When the probability's interval holds "
    "1/2, these seeds cannot tell the two variants apart."
)


def _itself(build: Build) -> Build:
    return build  # a Comparison is its own job


def _view(build: Build, spec: ComparisonSpec) -> ComparisonView:
    return ComparisonView(spec)  # the data without the engines: nothing to build here


KEY = "compare"
COMPARISON = Mirror(_view, compare.mark, compare.apply, compare.snapshot, _itself)


def live_comparison(spec: ComparisonSpec, band: str, per_seed: bool) -> ComparisonView | None:
    """Buttons, progress, charts, table and download for ``spec``; returns the page's view."""
    run = _sync(spec)
    button_row(KEY, _buttons(run))
    ticking = run.running
    every = DRAW_S * server_pace() if ticking else None
    st.fragment(_progress, run_every=every)(ticking, band, per_seed)
    return run.view


def _sync(spec: ComparisonSpec) -> LiveRun:
    run: LiveRun | None = st.session_state.get(f"live_comparison.{KEY}")
    if run is None or run.config != spec:
        restarted = run is not None and run.view is not None and run.view.steps > 0
        if run is None:
            run = LiveRun(spec, mirror=COMPARISON, owner=session_owner())
            st.session_state[f"live_comparison.{KEY}"] = run
        run.config = spec
        run.rebuild(Comparison)
        if restarted:
            st.info("You changed what to compare: a new comparison starts from step 0.",
                    icon=":material/restart_alt:")  # fmt: skip
    return run


def _buttons(run: LiveRun) -> tuple[Button, ...]:
    done = run.view is None or run.view.finished or not run.alive
    return (
        Button("Train", "train", "play_arrow", "Train every agent at once, redrawing as it goes.",
               run.start, (tab_connected(),), disabled=done or run.running, kind="primary"),
        Button("Pause", "pause", "pause", "Stop after the current chunk; nothing is lost.",
               run.pause, disabled=not run.running),
        Button("Reset", "reset", "restart_alt",
               "Start again from step 0 (the same seeds, so the same numbers).",
               run.reset, (Comparison,)),
    )  # fmt: skip


def _progress(ticking: bool, band: str, per_seed: bool) -> None:
    run: LiveRun = st.session_state[f"live_comparison.{KEY}"]
    run.drawn(tab_connected())
    with run.turn() as comparison:
        if run.error:
            st.error(run.error)
        if comparison is not None:
            turn_line(run)
            _draw(comparison, band, per_seed)
    if ticking and not run.running:
        st.rerun()  # finished, paused or failed: a full rerun stops the timer, frees Train


def _draw(comparison: ComparisonView, band: str, per_seed: bool) -> None:
    spec, result = comparison.spec, comparison.result()
    agents = len(spec.variants) * spec.seeds
    cols = st.columns(3)
    cols[0].metric("Env steps per agent", f"{comparison.steps:,} of {spec.steps:,}")
    cols[1].metric("Agents training together", agents)
    cols[2].metric("Training time", f"{comparison.wall_s:.1f} s")
    threshold = solve_threshold(spec.env_id)
    variants = result["variants"]
    st.plotly_chart(viz.compare_returns_chart(variants, band, per_seed, threshold),
                    key="compare.returns")  # fmt: skip
    iqm_col, profile_col = st.columns(2)
    iqm_col.plotly_chart(viz.iqm_curve_chart(variants, threshold), key="compare.iqm")
    iqm_col.caption(
        "The interquartile mean of the seeds' greedy returns at each evaluation, and its 95 % "
        "bootstrap interval: how far the IQM could move on other seeds. The chart above "
        "shows how far the runs themselves spread; this one, how sure their middle is. With "
        "fewer than 4 seeds nothing is trimmed (the IQM is then the mean), and a seed that "
        "diverged is not evaluated again, so from then on the IQM counts the others (hover "
        "a point for how many)."
    )
    profile_col.plotly_chart(viz.performance_profile_chart(variants, threshold),
                             key="compare.profile")  # fmt: skip
    profile_col.caption(
        "For each return x, the share of seeds whose last evaluation reached at least x "
        "(Agarwal et al., 2021). A curve that lies above another reaches every return on "
        "more seeds; where two curves cross, neither dominates: which looks better depends "
        "on the return you ask for."
    )
    if threshold is not None:  # a task without a solve line has no steps to solve
        st.plotly_chart(viz.solve_steps_chart(result["variants"], comparison.steps),
                        key="compare.solve")  # fmt: skip
    st.dataframe(compare.summary_rows(result), hide_index=True, width="stretch")
    if comparison.finished:
        _what_it_shows(result)
    st.download_button(
        "Download the settings and results (JSON)", json.dumps(result, indent=1),
        file_name="compare.json", mime="application/json", key="compare.download",
        on_click="ignore", icon=":material/download:",
        help="The same file as `python -m ddpg_core compare --out compare.json`.",
    )  # fmt: skip


def _what_it_shows(result: dict) -> None:
    st.markdown("**What this run shows**")
    base = result["variants"][0]
    st.markdown("\n".join(f"- {compare.sentence(v, base, result)}" for v in result["variants"]))
    verdicts = [compare.verdict(entry, result["seeds"]) for entry in result["against_first"]]
    if verdicts:
        st.markdown("\n".join(f"- {text}" for text in verdicts))
    st.caption(IQM_NOTE)
    for a, b, why in compare.identical_pairs(result):
        st.caption(f"{a} and {b} gave identical greedy returns at every evaluation, seed for "
                   f"seed. {why}")  # fmt: skip
    _seed_planner(result)


def _seed_planner(result: dict) -> None:
    """How many seeds would tell each variant from the first by their IQMs' intervals, or
    narrow every interval as chosen (from the measured spread), and a button that sets them
    (up to this page's ``MAX_SEEDS``)."""
    seeds, variants = result["seeds"], result["variants"]
    first = variants[0]
    st.markdown("**How many seeds?** An interval narrows about as 1/√seeds: half as wide "
                "takes four times the seeds.")  # fmt: skip
    lines = [_apart_line(v, first, seeds) for v in variants[1:]]
    st.markdown("\n".join(f"- {line}" for line in lines if line))
    narrower = st.select_slider(
        "Every interval narrower by", [1, 2, 3, 4], value=2, key="compare.narrower",
        format_func=lambda k: {1: "as now", 2: "half", 3: "a third", 4: "a quarter"}[k],
    )  # fmt: skip
    wanted = seeds * narrower**2
    if wanted <= MAX_SEEDS:
        label, why = f"Use {wanted} seeds per variant", "Sets the seeds above; Train runs them."
        if st.button(label, key="compare.plan", on_click=_set_seeds, args=(wanted,), help=why):
            st.rerun()  # the whole page: the slider above is outside this fragment
    else:
        st.caption(f"{wanted} seeds per variant is more than this page's {MAX_SEEDS}: "
                   f"`python -m ddpg_core compare --seeds {wanted}` runs them.")  # fmt: skip


def _apart_line(v: dict, first: dict, seeds: int) -> str | None:
    """'**b** and **a**: their IQM intervals are apart on 5 seeds.', or how many seeds each
    would keep them apart; None without intervals or with equal IQMs."""
    n = compare.seeds_to_separate(v["final_return_iqm"], first["final_return_iqm"], seeds)
    pair = f"**{v['name']}** and **{first['name']}**"
    if v["config"] == first["config"]:  # A vs A
        return (f"{pair} have the same settings: the gap between them is the seeds' alone, "
                "and more seeds shrink it rather than tell them apart.")  # fmt: skip
    if n is None:
        return None
    if n == seeds:
        return f"{pair}: their IQM intervals are apart on {seeds} seeds."
    return (f"{pair}: if the gap between their IQMs is real, about {n:,} seeds each would keep "
            "their intervals apart.")  # fmt: skip


def a_vs_a_button(name: str | None, text: str | None, seeds: int) -> None:
    """Henderson et al.'s test: the first variant (``name`` in the list, ``text`` as it
    trains) beside itself on the next seeds (``text@seeds``, the custom variant)."""
    twin = f"{text}@{seeds}"
    st.button(
        "A vs A: the first variant against itself on other seeds", key="compare.a_vs_a",
        disabled=name is None, on_click=_a_vs_a, args=(name, twin), icon=":material/compare:",
        help=f"The variants become {text} and {twin}: the same settings, seeds "
        f"0–{seeds - 1} against {seeds}–{2 * seeds - 1}." if name else "Pick a variant first.",
    )  # fmt: skip


def _a_vs_a(name: str, twin: str) -> None:
    st.session_state["compare.variants"] = [name]
    st.session_state["compare.custom"] = twin


def _set_seeds(seeds: int) -> None:
    st.session_state["compare.seeds"] = seeds
