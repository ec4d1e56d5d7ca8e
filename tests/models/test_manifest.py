"""models/MANIFEST.json lists every shipped file with its true sha256."""

import json

from drake_cassie import manifest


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
