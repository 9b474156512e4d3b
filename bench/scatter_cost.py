"""What one draw of the replay buffer's scatter costs the browser, by its number of points.

    PYTHONPATH=. python bench/scatter_cost.py

Loads plotly.js (the copy the plotly package ships) into a blank page of Debian's Chromium,
then for 250, 500 and 1,000 random points times ``Plotly.react`` of
``viz.buffer_scatter``'s figure (the latest minibatch's 128 rings included), 6 draws each,
and prints the last 5 in ms. Streamlit's own wrapper around the chart adds to this.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np
import plotly

from bench.appserver import chromium
from ddpg_core.viz.instruments import buffer_scatter

DRAW = """(spec) => { const f = JSON.parse(spec); const t0 = performance.now();
    return Plotly.react('c', f.data, f.layout).then(() => performance.now() - t0); }"""


def main() -> None:
    script = (Path(plotly.__path__[0]) / "package_data" / "plotly.min.js").read_text()
    rng = np.random.default_rng(0)
    with tempfile.TemporaryDirectory() as folder, chromium() as browser:
        page_file = Path(folder) / "plot.html"
        chart = "<div id=c style='width:900px;height:360px'></div>"
        page_file.write_text(
            f"<html><head><script>{script}</script></head><body>{chart}</body></html>"
        )
        page = browser.new_page()
        page.goto(page_file.as_uri())
        for n in (250, 500, 1_000):
            times = []
            for _ in range(6):
                x, y = rng.uniform(-3, 3, n), rng.uniform(-8, 8, n)
                figure = buffer_scatter(x, y, rng.uniform(0, 1_000, n), "age",
                                        (x[:128], y[:128]), ("x", "y"), "title")  # fmt: skip
                times.append(page.evaluate(DRAW, figure.to_json()))
            print(f"{n:>5} points: ms per draw {[round(t) for t in times[1:]]}")


if __name__ == "__main__":
    main()
