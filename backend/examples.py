"""Where the shipped example designs are."""

from pathlib import Path

EXAMPLES_DIR = Path(__file__).resolve().parents[1] / "examples"


def demo_design_path() -> Path:
    return EXAMPLES_DIR / "demo_turbocharger.json"
