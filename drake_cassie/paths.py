"""Locations of the project's shipped data (models/, diagrams/)."""

from pathlib import Path

REPOSITORY_ROOT = Path(__file__).resolve().parent.parent
MODELS_DIR = REPOSITORY_ROOT / "models"
DIAGRAMS_DIR = REPOSITORY_ROOT / "diagrams"
IDENTIFIED_MODELS_DIR = MODELS_DIR / "identified"
SCENARIOS_DIR = MODELS_DIR / "scenarios"
POLICIES_DIR = MODELS_DIR / "policies"
CASSIE_MODEL_FILE = MODELS_DIR / "cassie" / "cassie.urdf"
