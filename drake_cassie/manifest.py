"""``models/MANIFEST.json``: every shipped file under ``models/`` with its sha256.

Each entry names the file (relative to ``models/``), its sha256, the
command or recipe that made it, and its key figures (for identified
models: fit % per channel, read from the file itself; for policy weights:
the walking evaluations of exactly those weights, read from
``diagrams/walking/evaluations.json`` by checksum; figures kept from the
previous manifest only while the file's sha256 is unchanged). A test checks
the manifest against the files.

    python -m drake_cassie.manifest            # rewrite sha256s and model figures
    python -m drake_cassie.manifest --check    # exit 1 if a file or checksum disagrees
"""

import argparse
import hashlib
import json
import sys
from fnmatch import fnmatch
from pathlib import Path

from drake_cassie.experiments import walking_report
from drake_cassie.paths import MODELS_DIR

MANIFEST_FILE = MODELS_DIR / "MANIFEST.json"

# What made each shipped file, by glob relative to models/ (first match wins).
MADE_BY = (
    ("cassie/cassie.urdf", "python -m drake_cassie.robot.write_model"),
    ("identified/paper_cnn_policy.json", "the paper's published transfer functions (Li et al., "
                                         "RSS 2022, eqs. 1-4)"),
    ("identified/*.json", "drake-cassie identify --actor <the walker it names>"),
    ("policies/mlp_walking_excitation*", "DAgger from the walking expert on a 2 ms plant with "
                                         "half its windows the identification excitation "
                                         "(seed 23) + two warm refits; its _training.json "
                                         "holds the run"),
    ("policies/stages/mlp_walking_ppo_*", "a PPO stage checkpoint of drake-cassie finetune "
                                          "models/recipes/mlp_walking_ppo.yaml (a training "
                                          "stage for cross-policy identification)"),
    ("policies/stages/*", "a DAgger iteration or refit checkpoint of drake-cassie train "
                          "models/recipes/mlp_walking.yaml (a training stage for cross-policy "
                          "identification)"),
    ("policies/mlp_walking_ppo*", "drake-cassie finetune models/recipes/mlp_walking_ppo.yaml "
                                  "(its final actor, float16; the sidecar holds the run)"),
    ("policies/mlp_walking*", "drake-cassie train models/recipes/mlp_walking.yaml; its "
                              "_training.json holds the run"),
    ("policies/cnn_walking*", "CNN refit + DAgger from the walking expert; its _training.json "
                              "holds the run"),
    ("recipes/*_ppo.yaml", "hand-written PPO fine-tuning recipe (drake-cassie finetune <file>)"),
    ("recipes/*.yaml", "hand-written training recipe (drake-cassie train <file>)"),
    ("campaigns/*.yaml", "hand-written identification campaign (drake-cassie campaign "
                         "--config <file>)"),
    ("scenarios/*.yaml", "hand-written navigation scenario"),
)


def shipped_files(models_dir: Path = MODELS_DIR) -> list[Path]:
    """Every file under ``models/`` except the manifest itself, sorted."""
    return sorted(p for p in models_dir.rglob("*")
                  if p.is_file() and p != models_dir / MANIFEST_FILE.name
                  and "__pycache__" not in p.parts)


def sha256(path: Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def made_by(relative: str) -> str:
    matches = [text for pattern, text in MADE_BY if fnmatch(relative, pattern)]
    if not matches:
        raise ValueError(f"models/{relative} has no entry in manifest.MADE_BY; add one")
    return matches[0]


def model_figures(path: Path) -> dict | None:
    """Fit % per channel and stability of an identified model file, else None."""
    if path.parent.name != "identified" or path.suffix != ".json":
        return None
    data = json.loads(path.read_text())
    return {c["output_name"]: {"fit_percent": round(c["fit_percent"], 2),
                               "stable": c.get("summary", {}).get("is_stable"),
                               "minimum_phase": c.get("summary", {}).get("is_minimum_phase")}
            for c in data["channels"] if c.get("fit_percent") is not None} or None


def policy_figures(checksum: str, evaluations: list[dict]):
    """Falls and RMSE per evaluation seed of the weights with this sha256, else None."""
    mine = [e for e in evaluations if e.get("actor_sha256") == checksum]
    return {f"seed {e['seed']}, leg contact {e.get('leg_contact') or 'actor default'}": {
        "episodes": e.get("episodes"), "falls": e.get("falls"),
        "rmse": {k: round(v, 4) for k, v in e.get("rmse", {}).items()}}
        for e in mine} or None


def build_manifest(models_dir: Path = MODELS_DIR, previous: dict | None = None,
                   evaluations_file: Path = walking_report.RECORD_FILE) -> dict:
    """The manifest for the files now in ``models_dir``; figures from the files and records,
    else kept from ``previous`` where the file is unchanged."""
    kept = {e["sha256"]: e["figures"] for e in (previous or {}).get("files", [])
            if e.get("figures")}
    evaluations = walking_report.load_evaluations(evaluations_file)
    files = []
    for path in shipped_files(models_dir):
        relative = path.relative_to(models_dir).as_posix()
        checksum = sha256(path)
        entry = {"path": relative, "sha256": checksum, "made_by": made_by(relative)}
        figures = (model_figures(path)
                   or (policy_figures(checksum, evaluations) if path.suffix == ".pt"
                       else None)
                   or kept.get(checksum))
        if figures:
            entry["figures"] = figures
        files.append(entry)
    return {"format": "drake_cassie.models_manifest", "version": 1, "files": files}


def check_manifest(manifest: dict, models_dir: Path = MODELS_DIR) -> list[str]:
    """Disagreements between the manifest and the files (empty when they agree)."""
    problems = []
    listed = {e["path"]: e for e in manifest["files"]}
    present = {p.relative_to(models_dir).as_posix(): p for p in shipped_files(models_dir)}
    problems += [f"models/{p} is not in the manifest" for p in sorted(set(present) - set(listed))]
    problems += [f"models/{p} is listed but missing" for p in sorted(set(listed) - set(present))]
    for relative in sorted(set(listed) & set(present)):
        if listed[relative]["sha256"] != sha256(present[relative]):
            problems.append(f"models/{relative}: sha256 differs from the manifest's")
    return problems


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="drake-cassie manifest", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--check", action="store_true", help="only check, write nothing")
    args = parser.parse_args(argv)
    previous = json.loads(MANIFEST_FILE.read_text()) if MANIFEST_FILE.exists() else None
    if args.check:
        problems = check_manifest(previous or {"files": []})
        for problem in problems:
            print(problem, file=sys.stderr)
        return 1 if problems else 0
    manifest = build_manifest(previous=previous)
    MANIFEST_FILE.write_text(json.dumps(manifest, indent=1) + "\n")
    print(f"wrote {MANIFEST_FILE} ({len(manifest['files'])} files)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
