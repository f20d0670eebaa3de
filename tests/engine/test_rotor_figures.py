"""Figure builders return JSON-serializable Plotly dicts that plotly accepts."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import plotly.graph_objects as go

from worker.engine.linear import campbell
from worker.engine.rotor.spec import rotor_model_from_spec
from worker.engine.structure_figures import campbell_figure, mode_shape_figure

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "rotor_only.json"


def test_campbell_and_mode_shapes_are_valid_plotly() -> None:
    """Plotly's own validator (go.Figure) is the reference for the schema."""
    model = rotor_model_from_spec(json.loads(EXAMPLE.read_text())["rotor"])
    res = campbell(model, np.linspace(0, 200_000, 5), n_modes=6)
    for fig in (campbell_figure(res), mode_shape_figure(res, 2)):
        json.dumps(fig)
        go.Figure(fig)
    names = [t.get("name") for t in campbell_figure(res)["data"]]
    assert "1X" in names and "forward whirl" in names and "backward whirl" in names
