"""Render Plotly figures to PNG in a real Chromium, for the write-ups in docs/ (GitHub shows
PNG, not Plotly JSON; kaleido is not installed).

    .venv/bin/python examples/studies/render_figures.py --run runs_out/demo --prefix demo_
    .venv/bin/python examples/studies/render_figures.py --log-y docs/figures/study_*.json

``--run DIR``: the figures ``ringwhirl run`` puts in DIR/report.html (the dashboard's
figures, ``backend.figures.runup.build_all`` on DIR/summary.json and DIR/arrays.npz), one PNG
each as ``<prefix><name>.png``. Positional files: Plotly figure JSON ({data, layout}), each to
``<stem>.png``. Output goes to ``--out`` (default docs/figures/png). Needs Debian's chromium
(``make apt-test``) and the dashboard's plotly.js (``make npm``).
"""

from __future__ import annotations

import argparse
import base64
import json
import sys
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))
PLOTLY_JS = ROOT / "frontend" / "node_modules" / "plotly.js-dist-min" / "plotly.min.js"
CHROMIUM = "/usr/bin/chromium"


def run_figures(run_dir: Path) -> dict[str, dict[str, Any]]:
    """The report's figures of a ``ringwhirl run`` results folder, by name."""
    from backend.db.repo import unpack_arrays
    from backend.figures.runup import build_all

    summary = json.loads((run_dir / "summary.json").read_text())
    return build_all(summary, unpack_arrays((run_dir / "arrays.npz").read_bytes()))


def _titles(layout: dict[str, Any]) -> dict[str, Any]:
    """Plotly.js 3+ takes titles as {text: ...} only; older figure JSON gives plain strings."""
    out = dict(layout)
    for key, val in layout.items():
        if key == "title" and isinstance(val, str):
            out[key] = {"text": val}
        elif key.startswith(("xaxis", "yaxis")) and isinstance(val, dict):
            out[key] = _titles(val)
    return out


def render(figures: dict[str, dict[str, Any]], out: Path, width: int, height: int,
           log_y: bool = False) -> list[Path]:
    """Each figure to ``out/<name>.png`` through plotly.js's ``toImage`` in headless Chromium
    (``log_y``: logarithmic y axes, for spectra whose lines differ by decades)."""
    from playwright.sync_api import sync_playwright

    out.mkdir(parents=True, exist_ok=True)
    written = []
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=["--no-sandbox"])
        page = browser.new_page()
        page.set_content("<html><body><div id='fig'></div></body></html>")
        page.add_script_tag(path=str(PLOTLY_JS))
        for name, fig in figures.items():
            layout = _titles(fig.get("layout", {}))
            if log_y:
                layout["yaxis"] = {**layout.get("yaxis", {}), "type": "log"}
            url = page.evaluate(
                "async ([d, l, w, h]) => { await Plotly.newPlot('fig', d, l); "
                "return await Plotly.toImage('fig', {format: 'png', width: w, height: h}); }",
                [fig["data"], layout, width, height])
            path = out / f"{name}.png"
            path.write_bytes(base64.b64decode(url.split(",", 1)[1]))
            written.append(path)
            print(f"wrote {path.relative_to(ROOT) if path.is_relative_to(ROOT) else path}")
        browser.close()
    return written


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("files", nargs="*", type=Path, help="Plotly figure JSON files")
    ap.add_argument("--run", type=Path, help="a `ringwhirl run` results folder")
    ap.add_argument("--prefix", default="", help="file-name prefix of a run's figures")
    ap.add_argument("--only", nargs="*", help="a run's figure names to render (default all)")
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "figures" / "png")
    ap.add_argument("--width", type=int, default=900)
    ap.add_argument("--height", type=int, default=520)
    ap.add_argument("--log-y", action="store_true", help="logarithmic y axes")
    a = ap.parse_args()
    figures: dict[str, dict[str, Any]] = {}
    if a.run is not None:
        for name, fig in run_figures(a.run).items():
            if not a.only or name in a.only:
                figures[a.prefix + name] = fig
    for f in a.files:
        figures[f.stem] = json.loads(f.read_text())
    if not figures:
        ap.error("nothing to render: give figure JSON files or --run DIR")
    render(figures, a.out, a.width, a.height, a.log_y)


if __name__ == "__main__":
    main()
