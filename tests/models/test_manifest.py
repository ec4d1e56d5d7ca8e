"""models/MANIFEST.json lists every shipped file with its true sha256."""

import json

from drake_cassie import manifest
from drake_cassie.experiments import walking_report


def test_manifest_matches_the_shipped_files():
    """Every file under models/ is listed, nothing listed is missing, every checksum agrees."""
    stored = json.loads(manifest.MANIFEST_FILE.read_text())
    assert manifest.check_manifest(stored) == []


def test_check_names_an_unlisted_a_missing_and_a_changed_file(tmp_path):
    """The check reports each kind of disagreement with the file's path."""
    (tmp_path / "recipes").mkdir()
    kept = tmp_path / "recipes" / "a.yaml"
    kept.write_text("x: 1\n")
    stored = manifest.build_manifest(tmp_path)
    kept.write_text("x: 2\n")
    (tmp_path / "recipes" / "new.yaml").write_text("y: 1\n")
    stored["files"].append({"path": "recipes/gone.yaml", "sha256": "0" * 64, "made_by": "-"})
    problems = manifest.check_manifest(stored, tmp_path)
    assert problems == ["models/recipes/new.yaml is not in the manifest",
                        "models/recipes/gone.yaml is listed but missing",
                        "models/recipes/a.yaml: sha256 differs from the manifest's"]


def test_policy_figures_follow_the_weights_not_the_name(tmp_path):
    """A policy's figures are the evaluations of exactly its weights (by sha256); new weights
    under the same name drop the old figures."""
    (tmp_path / "models" / "policies").mkdir(parents=True)
    weights = tmp_path / "models" / "policies" / "mlp_walking.pt"
    weights.write_bytes(b"first")
    evaluations = tmp_path / "evaluations.json"
    entry = {"actor": "policy:models/policies/mlp_walking",
             "actor_sha256": manifest.sha256(weights),
             "seed": 0, "leg_contact": None, "episodes": 20, "falls": 1,
             "rmse": {"vx": 0.09812, "vy": 0.0832}}
    evaluations.write_text(json.dumps({"format": walking_report.RECORD_FORMAT, "version": 1,
                                       "evaluations": [entry]}))
    first = manifest.build_manifest(tmp_path / "models", evaluations_file=evaluations)
    figures = first["files"][0]["figures"]
    assert figures == {"seed 0, leg contact actor default": {
        "episodes": 20, "falls": 1, "rmse": {"vx": 0.0981, "vy": 0.0832}}}
    weights.write_bytes(b"second")
    second = manifest.build_manifest(tmp_path / "models", previous=first,
                                     evaluations_file=evaluations)
    assert "figures" not in second["files"][0]
