"""Locations of the project's shipped data (models/, diagrams/)."""

from pathlib import Path

REPOSITORY_ROOT = Path(__file__).resolve().parent.parent
MODELS_DIR = REPOSITORY_ROOT / "models"
DIAGRAMS_DIR = REPOSITORY_ROOT / "diagrams"
IDENTIFIED_MODELS_DIR = MODELS_DIR / "identified"
SCENARIOS_DIR = MODELS_DIR / "scenarios"
POLICIES_DIR = MODELS_DIR / "policies"
CASSIE_MODEL_FILE = MODELS_DIR / "cassie" / "cassie.urdf"
# The project's default walking policy: the main job, compare, navigation-margin,
# crosscheck and the exported diagrams use it (and its identified model).
DEFAULT_POLICY = POLICIES_DIR / "mlp_walking"
DEFAULT_POLICY_SPEC = f"policy:{DEFAULT_POLICY}"
DEFAULT_POLICY_MODEL_FILE = IDENTIFIED_MODELS_DIR / f"{DEFAULT_POLICY.name}.json"
