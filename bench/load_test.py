"""Many learners at once: N browser sessions train on the DDPG page together. Does every
session keep updating, does the server's memory stay bounded, and does it come back once
the tabs are closed?

    python bench/load_test.py                        # starts its own server on loopback
    python bench/load_test.py --sessions 4 --seconds 30
    python bench/load_test.py --url http://127.0.0.1:8501   # a running server (loopback only)

Phases: start ``streamlit run app.py`` on a free port of 127.0.0.1 (with
``server.disconnectedSessionTTL`` set to --ttl seconds, so closed tabs are released soon),
warm it up with one DDPG session that is then closed, measure the server's RSS
(``/proc/<pid>/status`` VmRSS), open --sessions Chromium contexts on /ddpg and press Train
in each, sample every session's "Env steps" metric and its plotly charts every 250 ms for
--seconds, close every tab, and sample RSS for --settle seconds more. Prints RSS before /
peak during / after, per session the refreshes seen and the Env steps reached, and every
exception or error box. Nothing leaves the machine: the URL must be a loopback address.

Why two late visitors open and close the home page after the TTL: Streamlit's store of
disconnected sessions drops expired ones only when it is next written to (when another
tab disconnects), and a dropped session's reference cycles wait for the garbage
collection Streamlit runs after a script run. On a class server both happen all the
time; an idle test server needs the visitors. RSS is reported before and after them.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import sys
import tempfile
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from urllib.parse import urlparse

from bench.appserver import (
    VIEWPORT,
    chromium,
    cpu_s,
    rss_mb,
    running_app,
    visit_home,
    wait_healthy,
)

LOOPBACK = {"127.0.0.1", "localhost", "::1"}
SAMPLE_S = 0.25
# One sample of a tab: the Env steps text, whether any plotly chart got new data since the
# last sample (Streamlit hands plotly a fresh figure object on every redraw), the number
# of exception boxes and the texts of error boxes.
PROBE = """() => {
  const metric = [...document.querySelectorAll('[data-testid="stMetric"]')].find(
    m => m.querySelector('[data-testid="stMetricLabel"]')?.innerText.trim() === 'Env steps');
  const plots = [...document.querySelectorAll('.js-plotly-plot')];
  window.__seen = window.__seen || new WeakSet();
  let redrawn = false;
  for (const p of plots) {
    if (p.data && !window.__seen.has(p.data)) { window.__seen.add(p.data); redrawn = true; }
  }
  return {
    steps: metric ? metric.querySelector('[data-testid="stMetricValue"]').innerText : null,
    redrawn: redrawn,
    exceptions: document.querySelectorAll('[data-testid="stException"]').length,
    errors: [...document.querySelectorAll('[data-testid="stAlertContentError"]')]
      .map(e => e.innerText.slice(0, 200)),
  };
}"""


# ------------------------------------------------------------------- server
def loopback_port(url: str) -> int:
    """The URL's port; exits unless the URL points at this machine's loopback."""
    parsed = urlparse(url)
    if parsed.hostname not in LOOPBACK or parsed.port is None:
        raise SystemExit(f"--url must be http://127.0.0.1:<port> (loopback only); got {url}")
    return parsed.port


def listening_pid(port: int) -> int:
    """The process listening on a loopback TCP port, found through /proc (no psutil)."""
    inodes = set()
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        with open(table) as f:
            for line in f.readlines()[1:]:
                fields = line.split()
                local, state, inode = fields[1], fields[3], fields[9]
                if state == "0A" and int(local.rsplit(":", 1)[1], 16) == port:  # 0A: LISTEN
                    inodes.add(f"socket:[{inode}]")
    for pid in filter(str.isdigit, os.listdir("/proc")):
        try:
            if inodes & {
                os.readlink(f"/proc/{pid}/fd/{fd}") for fd in os.listdir(f"/proc/{pid}/fd")
            }:
                return int(pid)
        except OSError:  # processes of other users, or gone meanwhile
            continue
    raise SystemExit(f"no process of this user listens on port {port}")


def machine_cpu_s() -> tuple[float, float]:
    """(busy, total) CPU seconds of the whole machine so far, all cores (/proc/stat)."""
    with open("/proc/stat") as f:
        ticks = [int(t) for t in f.readline().split()[1:]]
    idle = ticks[3] + ticks[4]  # idle + iowait
    return (sum(ticks) - idle) / os.sysconf("SC_CLK_TCK"), sum(ticks) / os.sysconf("SC_CLK_TCK")


@dataclass
class RssLog:
    """RSS of one process, sampled on a thread every half second, tagged with a phase."""

    pid: int
    phase: str = "before"
    samples: list[tuple[float, str, float]] = field(default_factory=list)
    _stop: threading.Event = field(default_factory=threading.Event)

    def start(self) -> None:
        threading.Thread(target=self._run, daemon=True).start()

    def stop(self) -> None:
        self._stop.set()

    def _run(self) -> None:
        while not self._stop.wait(0.5):
            self.samples.append((time.monotonic(), self.phase, rss_mb(self.pid)))

    def of(self, phase: str) -> list[float]:
        return [mb for _, p, mb in self.samples if p == phase]


# ----------------------------------------------------------------- sessions
@dataclass
class Session:
    context: object
    page: object
    refreshes: int = 0  # samples whose Env steps text differed from the one before
    redraws: int = 0  # samples in which some plotly chart had been redrawn
    steps: str = "0"
    exceptions: int = 0
    errors: set[str] = field(default_factory=set)


def open_sessions(browser, url: str, n: int) -> list[Session]:
    """n tabs on the DDPG page, loaded at the same time; returns once each has drawn."""
    sessions = []
    for _ in range(n):
        context = browser.new_context(viewport=VIEWPORT)
        page = context.new_page()
        page.set_default_timeout(120_000)
        page.goto(f"{url}/ddpg", wait_until="commit")
        sessions.append(Session(context, page))
    for s in sessions:
        s.page.get_by_role("button", name="Train", exact=True).wait_for()
        s.page.wait_for_selector('[data-testid="stStatusWidget"]', state="detached")
    return sessions


def late_visitors(browser, url: str) -> None:
    """Two visitors open and close the home page: the first one's disconnect makes Streamlit
    drop the disconnected sessions whose TTL is over, the second one's script run ends with
    the garbage collection that frees their reference cycles."""
    visit_home(browser, url)
    visit_home(browser, url)


def sample(session: Session) -> None:
    probe = session.page.evaluate(PROBE)
    if probe["steps"] is not None and probe["steps"] != session.steps:
        session.refreshes += 1
        session.steps = probe["steps"]
    session.redraws += probe["redrawn"]
    session.exceptions = max(session.exceptions, probe["exceptions"])
    session.errors.update(probe["errors"])


def train_together(sessions: list[Session], seconds: float) -> None:
    """Press Train in every tab, then sample every tab every SAMPLE_S for ``seconds``."""
    for s in sessions:
        s.page.get_by_role("button", name="Train", exact=True).click()
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        tick = time.monotonic()
        for s in sessions:
            sample(s)
        time.sleep(max(0.0, SAMPLE_S - (time.monotonic() - tick)))


def train_and_time(sessions: list[Session], pid: int, seconds: float) -> str:
    """train_together, and a line on the CPU the server and the whole machine used."""
    (busy, total), server, then = machine_cpu_s(), cpu_s(pid), time.monotonic()
    train_together(sessions, seconds)
    wall, (busy_now, total_now) = time.monotonic() - then, machine_cpu_s()
    return (
        f"while training the server used {(cpu_s(pid) - server) / wall:.2f} cores and the "
        f"whole machine {(busy_now - busy) / wall:.2f} of {(total_now - total) / wall:.0f} "
        "(the rest: Chromium, other users)"
    )


def measure(browser, url: str, pid: int, args: argparse.Namespace) -> tuple[RssLog, list, str]:
    """Warm up, train together, close every tab, let two late visitors pass; sample RSS.
    Returns the RSS log, the sessions and a line on time and CPU use."""
    visit_home(browser, url)  # app.py's navigation runs once (see ddpg_core/ui/entry.py)
    open_sessions(browser, url, 1)[0].context.close()  # every import made before "before"
    time.sleep(args.ttl + 1)
    late_visitors(browser, url)
    rss = RssLog(pid)
    rss.start()
    time.sleep(1.5)
    rss.phase, opened = "during", time.monotonic()
    sessions = open_sessions(browser, url, args.sessions)
    opening = f"opening the tabs took {time.monotonic() - opened:.0f} s"
    usage = train_and_time(sessions, pid, args.seconds)
    for s in sessions:
        s.context.close()
    rss.phase, closed_at = "closed", time.monotonic()
    time.sleep(args.ttl + 1)
    rss.phase = "after"
    late_visitors(browser, url)
    time.sleep(max(0.0, args.settle - (time.monotonic() - closed_at)))
    rss.stop()
    return rss, sessions, f"{opening}; {usage}"


# -------------------------------------------------------------------- main
def parse_args() -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--url", help="a running server on loopback (default: start one)")
    parser.add_argument("--sessions", type=int, default=8)
    parser.add_argument("--seconds", type=float, default=60, help="training time, together")
    parser.add_argument("--settle", type=float, default=20, help="RSS sampling after closing")
    parser.add_argument("--ttl", type=int, default=5, help="server.disconnectedSessionTTL (s)")
    return parser.parse_args()


def report(args: argparse.Namespace, rss: RssLog, sessions: list[Session], notes: str) -> int:
    """Print the figures; 1 if a session stalled or showed an error, else 0."""
    before, during, closed, after = (rss.of(p) for p in ("before", "during", "closed", "after"))
    print(f"\n{len(sessions)} sessions trained DDPG on Pendulum-v1 together, {args.seconds:.0f} s")
    print(notes)
    print(
        f"server RSS (MB): before {before[-1]:.0f}, peak during {max(during):.0f}, "
        f"tabs closed {closed[-1]:.0f}, {args.settle:.0f} s after closing {after[-1]:.0f}"
    )
    print("session  refreshes  chart redraws  Env steps  exceptions  errors")
    for i, s in enumerate(sessions):
        errors = "; ".join(sorted(s.errors)) or "-"
        print(
            f"{i:7d}  {s.refreshes:9d}  {s.redraws:13d}  {s.steps:>9}  {s.exceptions:10d}  {errors}"
        )
    stalled = [i for i, s in enumerate(sessions) if s.refreshes < 2]
    failed = [i for i, s in enumerate(sessions) if s.exceptions or s.errors]
    print(f"stalled sessions: {stalled or 'none'}; sessions with errors: {failed or 'none'}")
    return 1 if stalled or failed else 0


def main() -> int:
    args = parse_args()
    try:
        return run(args)
    except RuntimeError as err:  # the server would not start or answer
        raise SystemExit(str(err)) from None


def run(args: argparse.Namespace) -> int:
    with contextlib.ExitStack() as stack:
        if args.url:
            url, ttl = args.url.rstrip("/"), "the running server's own (default 120 s)"
            wait_healthy(url, None)
            pid = listening_pid(loopback_port(url))
        else:
            log = Path(tempfile.gettempdir()) / f"load_{os.getpid()}.log"
            server = stack.enter_context(
                running_app(log, "--server.disconnectedSessionTTL", str(args.ttl))
            )
            url, pid, ttl = server.url, server.pid, f"{args.ttl} s"
            print(f"server pid {pid} at {url}; its log: {log}")
        browser = stack.enter_context(chromium())
        rss, sessions, usage = measure(browser, url, pid, args)
    return report(args, rss, sessions, f"server.disconnectedSessionTTL {ttl}; {usage}")


if __name__ == "__main__":
    sys.exit(main())
