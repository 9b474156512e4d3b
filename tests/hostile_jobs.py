"""Jobs that misbehave, for tests/test_hostile.py. They run in a worker process, which
imports them as ``tests.hostile_jobs`` (the repository root is on its path)."""

from __future__ import annotations

import time


class Sleeper:
    """A job whose every chunk takes ``seconds``: its worker stops answering meanwhile."""

    def __init__(self, seconds: float) -> None:
        self.seconds = seconds

    def run(self, budget_s: float) -> int:
        time.sleep(self.seconds)
        return 1

    def pause(self) -> None:
        pass


def nothing(job: object, since: object) -> dict:
    return {}


class _Unreadable:
    """Pickles in the worker; unpickling it raises (in the page's process)."""

    def __reduce__(self):
        return (_explode, ())


def _explode() -> None:
    raise RuntimeError("this answer cannot be read")


def unreadable(job: object) -> _Unreadable:
    """An ``apply`` whose answer the page's reader thread cannot unpickle."""
    return _Unreadable()
