"""Guided experiments on a lesson page: predict, run, see (``ddpg_core.experiments``).

``experiments_section(lesson)`` draws every experiment of a lesson, each in a bordered
block headed "Experiment: <question>"; once it has run, an experiment with seeds offers
"Run on new seeds" (``Experiment.new_seeds``), whose results are shown below the first
one's, so a learner sees how much a result moves. ``predictions_panel()`` shows on Home
the learner's score and links to the experiments not yet run. Predictions and results
are kept in the browser session (``st.session_state``) and nowhere else.
"""

from __future__ import annotations

from dataclasses import dataclass

import streamlit as st

from ddpg_core.course import by_key
from ddpg_core.experiments import NEW_BLOCKS, Experiment, Result, registry
from ddpg_core.serve.pool import WorkerGoneError
from ddpg_core.ui.links import keep

_DONE = "experiments.done"  # session state: experiment key -> Tried
_RESEEDED = "experiments.reseeded"  # session state: experiment key -> [(seeds, Result)]


@dataclass(frozen=True)
class Tried:
    """One run of an experiment in this session: the prediction made, what was measured."""

    prediction: int
    result: Result

    @property
    def right(self) -> bool:
        return self.prediction == self.result.outcome


def experiments_section(lesson: str) -> None:
    """A "Guided experiments" subheader and every experiment of the lesson keyed ``lesson``."""
    experiments = registry().get(lesson, ())
    if not experiments:
        return
    st.subheader("Guided experiments")
    st.markdown(
        "Each experiment asks a question. **Predict** the outcome first, then **run** it: "
        "it trains with the settings shown and reports what it measured."
    )
    for experiment in experiments:
        experiment_block(experiment)


def experiment_block(exp: Experiment) -> None:
    """Question, prediction radio, the run button (enabled once predicted), what happened."""
    with st.container(border=True):
        st.markdown(f"#### Experiment: {exp.question}")
        keep(f"{exp.key}.prediction")  # beside its result when the learner comes back
        prediction = st.radio(
            "Your prediction", range(len(exp.outcomes)), index=None,
            format_func=exp.outcomes.__getitem__, key=f"{exp.key}.prediction",
        )  # fmt: skip
        st.caption(f"What runs: {exp.settings}")
        run = st.button(
            "Run the experiment", key=f"{exp.key}.run", type="primary",
            disabled=prediction is None, icon=":material/science:",
            help=f"Choose a prediction first. A run takes about {exp.seconds:.0f} s here.",
        )  # fmt: skip
        if run and prediction is not None and (result := _run(exp)) is not None:
            st.session_state.setdefault(_DONE, {})[exp.key] = Tried(prediction, result)
        tried = st.session_state.get(_DONE, {}).get(exp.key)
        if tried is not None:
            _what_happened(exp, tried)
            if exp.seeds:
                _new_seeds(exp, tried.result)


def _run(exp: Experiment, seeds: tuple[int, ...] = ()) -> Result | None:
    """The experiment's result (on ``seeds``, if given), with a progress bar meanwhile; None,
    with the reason shown, if it stopped."""
    bar = st.progress(0.0, text="Starting...")

    def progress(fraction: float, text: str) -> None:
        bar.progress(min(fraction, 1.0), text=text)

    try:
        return exp.run(progress, seeds) if seeds else exp.run(progress)
    except WorkerGoneError as gone:
        how = "did not answer and was restarted" if gone.stuck else "ended"
        st.error(f"The experiment stopped: its worker process {how}. Run it again.")
    except (RuntimeError, TimeoutError) as err:  # a run failed, or its worker did not answer
        st.error(f"The experiment stopped: {err or 'a trainer process did not answer'}. Run it "
                 "again.")  # fmt: skip
    finally:
        bar.empty()
    return None


def _new_seeds(exp: Experiment, first: Result) -> None:
    """The results on new seeds so far, and the button for the next block."""
    done: list[tuple[tuple[int, ...], Result]] = (
        st.session_state.setdefault(_RESEEDED, {}).setdefault(exp.key, []))  # fmt: skip
    for seeds, result in done:
        _on_seeds(exp, seeds, result, first)
    if len(done) >= NEW_BLOCKS:
        st.caption(f"That is every block of new seeds this server offers ({NEW_BLOCKS}), the "
                   "same blocks for every learner.")  # fmt: skip
        return
    seeds = exp.new_seeds(len(done) + 1)
    pressed = st.button(
        f"Run on new seeds ({_span(seeds)})", key=f"{exp.key}.new_seeds",
        icon=":material/casino:", help=f"The same experiment on seeds you have not seen: "
        f"does the outcome of seeds {_span(exp.seeds)} hold? A run takes about "
        f"{exp.seconds:.0f} s here (less if another learner ran these seeds already).",
    )  # fmt: skip
    if pressed and (result := _run(exp, seeds)) is not None:
        done.append((seeds, result))
        st.rerun()  # drawn in order, with the next block's button


def _on_seeds(exp: Experiment, seeds: tuple[int, ...], result: Result, first: Result) -> None:
    st.markdown(f"**The same experiment on seeds {_span(seeds)}**")
    st.markdown(result.measured)
    same = result.outcome == first.outcome
    st.markdown(f"That is: **{exp.outcomes[result.outcome]}**, "
                + ("the same outcome as" if same else "not the outcome of")
                + f" seeds {_span(exp.seeds)}.")  # fmt: skip
    if result.rows:
        st.dataframe(list(result.rows), hide_index=True)


def _span(seeds: tuple[int, ...]) -> str:
    """(10, 11, ..., 19) -> '10–19'."""
    return f"{seeds[0]}–{seeds[-1]}"


def _what_happened(exp: Experiment, tried: Tried) -> None:
    result = tried.result
    st.markdown("**What happened**")
    st.markdown(result.measured)
    verdict = f"That is: **{exp.outcomes[result.outcome]}**"
    if tried.right:
        st.success(f"{verdict}. Your prediction matched.", icon=":material/check_circle:")
    else:
        st.warning(
            f"{verdict}. You predicted: *{exp.outcomes[tried.prediction]}*.",
            icon=":material/lightbulb:",
        )
    if result.outcome != exp.expected:
        st.info(
            f"This run did not give the outcome these settings usually give "
            f"(*{exp.outcomes[exp.expected]}*). The explanation below is of that usual outcome.",
            icon=":material/info:",
        )
    st.markdown(result.why)
    if result.rows:
        st.dataframe(list(result.rows), hide_index=True)


def predictions_summary() -> tuple[int, int, list[Experiment]]:
    """(predictions that matched, experiments run, experiments not yet run) in this session."""
    done: dict[str, Tried] = st.session_state.get(_DONE, {})
    everything = [e for lesson in registry().values() for e in lesson]
    right = sum(t.right for t in done.values())
    return right, len(done), [e for e in everything if e.key not in done]


def predictions_panel() -> None:
    """Home: "your predictions: k of n right", and a link to each experiment not yet run."""
    right, run, todo = predictions_summary()
    if run:
        st.markdown(f"Your predictions: **{right} of {run} right**.")
    else:
        st.markdown(
            "Every lesson ends with guided experiments: you predict what a change will do, "
            "run it, and see what it measured. Your score appears here."
        )
    if todo:
        st.caption("Not run yet:")
    for exp in todo:
        lesson = by_key(exp.lesson)
        st.page_link(
            lesson.path, label=f"{lesson.title}: {exp.question}", icon=":material/science:"
        )
