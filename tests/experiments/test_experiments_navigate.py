"""drake-cassie navigate: bad arguments, records, resumed runs, Cassie in the loop."""

import json

import numpy as np
import pytest

from drake_cassie.experiments import navigate
from drake_cassie.paths import IDENTIFIED_MODELS_DIR, POLICIES_DIR

SURROGATE = f"surrogate:{IDENTIFIED_MODELS_DIR / 'mlp_walking.json'}"
POLICY = f"policy:{POLICIES_DIR / 'mlp_walking'}"


@pytest.mark.parametrize("arguments, message", [
    (["--runs", "0"], "--runs must be >= 1; received 0"),
    (["--max-time", "-1"], "--max-time must be a positive finite number of seconds; "
                           "received -1.0"),
    (["--max-time", "nan"], "--max-time must be a positive finite number of seconds; "
                            "received nan"),
    (["--walker", "teleport"], "Unknown walker kind 'teleport'"),
    (["--walker", "policy:models/policies/no_such_policy"], "no_such_policy"),
    (["--model", "no_such_model.json"], "identified model 'no_such_model.json' does not exist"),
], ids=["runs-0", "negative-max-time", "nan-max-time", "unknown-walker", "missing-checkpoint",
        "missing-model"])
def test_bad_arguments_get_a_one_line_error_naming_the_value(arguments, message, capsys):
    """Each bad argument returns 2 with one stderr line naming it, before any simulation."""
    assert navigate.main(arguments) == 2
    error = capsys.readouterr().err
    assert error.count("\n") == 1, error
    assert message in error


def test_scenario_without_goal_is_a_one_line_error(tmp_path, capsys):
    """A scenario file with no goal is refused by the CLI, not navigated to [0, 0]."""
    from drake_cassie.paths import SCENARIOS_DIR
    text = (SCENARIOS_DIR / "paper_arch.yaml").read_text()
    start, end = text.index("goal:"), text.index("obstacles:")
    scenario = tmp_path / "no_goal.yaml"
    scenario.write_text(text[:start] + text[end:])
    assert navigate.main(["--scenario", str(scenario)]) == 2
    assert "has no goal" in capsys.readouterr().err


def _arguments(tmp_path, walker, max_time):
    return ["--walker", walker, "--runs", "1", "--max-time", str(max_time),
            "--results-dir", str(tmp_path / "results"), "--records", str(tmp_path / "runs.json"),
            "--plot", str(tmp_path / "runs.png")]


def test_records_are_written_and_finished_runs_are_skipped(tmp_path, capsys):
    """A short surrogate run writes the issue-28 record; the rerun loads it instead of running."""
    arguments = _arguments(tmp_path, SURROGATE, 1.0)
    assert navigate.main(arguments) == 0
    assert "run 0: ran" in capsys.readouterr().out
    records = json.loads((tmp_path / "runs.json").read_text())
    assert records["scenario"] == "paper_arch"
    (run,) = records["runs"]
    for field in ("walker", "planner_model", "seed", "margin", "margin_m", "reached_goal",
                  "completion_time_s", "fell_at_s", "min_clearance_m",
                  "max_pelvis_height_under_arch_m", "arch_limit_m", "mpc_ms_median",
                  "mpc_ms_max", "fallbacks", "wall_s", "sim_s"):
        assert field in run, field
    assert run["walker"] == "surrogate:models/identified/mlp_walking.json"
    assert run["planner_model"] == "models/identified/mlp_walking.json"
    assert run["sim_s"] == pytest.approx(1.0)
    assert (tmp_path / "runs.png").is_file()
    assert navigate.main(arguments) == 0
    assert "run 0: loaded" in capsys.readouterr().out
    assert len(json.loads((tmp_path / "runs.json").read_text())["runs"]) == 1


def test_planner_limits_are_the_walkers_command_box():
    """The navigation config of a Cassie walker plans inside its box, without added noise."""
    from drake_cassie import walkers
    setup = navigate.RunSetup(walkers.parse_walker_spec(POLICY),
                              IDENTIFIED_MODELS_DIR / "mlp_walking.json", "clarabel", 0.15, 5.0)
    config = navigate.navigation_config(setup)
    box = walkers.walker_command_box(setup.walker)
    np.testing.assert_array_equal(config.mpc.input_lower, box[:, 0])
    np.testing.assert_array_equal(config.mpc.input_upper, box[:, 1])
    assert config.measurement_noise_std is None


def _cassie_run(tmp_path, max_time):
    assert navigate.main(_arguments(tmp_path, POLICY, max_time)) == 0
    (run,) = json.loads((tmp_path / "runs.json").read_text())["runs"]
    return run


def test_short_navigation_with_cassie_in_the_loop(tmp_path):
    """2 s of paper_arch on Cassie + mlp_walking: upright, walking, planner on its own model."""
    run = _cassie_run(tmp_path, 2.0)
    assert run["walker"] == "policy:models/policies/mlp_walking"
    assert run["planner_model"] == "models/identified/mlp_walking.json"
    assert run["fell_at_s"] is None
    assert run["sim_s"] == pytest.approx(2.0)
    with np.load(tmp_path / "results" / "paper_arch" / "mlp_walking" / "clarabel" / "seed0_run0.npz") as logs:
        pose, outputs = logs["pose_world"], logs["measured_outputs"]
    assert np.all(np.isfinite(outputs)) and np.all(outputs[:, 2] > 0.85)
    assert np.linalg.norm(pose[-1, :2] - pose[0, :2]) > 0.3  # it walks


@pytest.mark.slow
def test_cassie_navigates_paper_arch_to_the_goal(tmp_path):
    """A 35 s full-Cassie run reaches the goal without collision or fall, under the arch limit."""
    run = _cassie_run(tmp_path, 35.0)
    assert run["reached_goal"], run
    assert run["fell_at_s"] is None
    assert run["min_clearance_m"] > 0.0
    assert run["max_pelvis_height_under_arch_m"] <= run["arch_limit_m"]


def test_identified_command_limits_narrow_speeds_and_yaw_rate_to_the_identified_range():
    """--command-limits identified: vx [0, 0.6], vy +-0.2, yaw rate +-0.4 (the excitation of
    models/identified/mlp_walking.json); the height keeps the box's [0.80, 1.00] m."""
    from drake_cassie import walkers
    model_file = IDENTIFIED_MODELS_DIR / "mlp_walking.json"
    setup = navigate.RunSetup(walkers.parse_walker_spec(POLICY), model_file, "clarabel", 0.15,
                              5.0, command_limits="identified")
    config = navigate.navigation_config(setup)
    np.testing.assert_allclose(config.mpc.input_lower, [0.0, -0.2, 0.80, -0.4], atol=1e-12)
    np.testing.assert_allclose(config.mpc.input_upper, [0.6, 0.2, 1.00, 0.4], atol=1e-12)
    assert config.mpc.cruise_speed == pytest.approx(0.6)
    paper = navigate.RunSetup(setup.walker, IDENTIFIED_MODELS_DIR / "paper_cnn_policy.json",
                              "clarabel", 0.15, 5.0, command_limits="identified")
    with pytest.raises(ValueError, match="records no identification range"):
        navigate.navigation_config(paper)
