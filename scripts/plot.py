"""Draws the figures of one app's output folder: python scripts/plot.py out/NAME.

Reads DIR/summary.json, whose "app" names the plotter in scripts/plotting/
(one module per app: flexinv-optimal-inversion -> optimal_inversion.py with
a function plot(out_dir, summary)). Writes PNGs into DIR.
"""
import importlib
import json
import pathlib
import sys

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))

out = pathlib.Path(sys.argv[1])
summary = json.loads((out / "summary.json").read_text())
app = summary.get("app", "")
module = app.removeprefix("flexinv-").replace("-", "_")
try:
    plotter = importlib.import_module(f"plotting.{module}")
except ModuleNotFoundError:
    print(f"plot: no plotter for {app} yet")
    sys.exit(0)
import matplotlib

matplotlib.use("Agg")
plotter.plot(out, summary)
