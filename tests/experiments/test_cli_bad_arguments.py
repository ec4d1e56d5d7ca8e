"""Each verb refuses bad arguments with one line naming the value and the rule."""

import pytest

from drake_cassie import cli


@pytest.mark.parametrize("argv, message", [
    (["stand", "--heights", "5.0"], "--heights must lie in the standing range"),
    (["stand", "--duration", "-1"], "--duration must be a positive"),
    (["evaluate-walking", "--episodes", "-1"], "--episodes must be >= 1"),
    (["evaluate-walking", "--duration", "nan"], "--duration must be a positive"),
    (["evaluate-walking", "--push-forces", "-5", "--episodes", "0"], "--push-forces must be"),
    (["train", "no_such_recipe.yaml"], "does not exist"),
    (["crosscheck", "--mjcf", "no_such_file.xml"], "no_such_file.xml"),
    (["identify", "--duration", "-3"], "--duration must be"),
    (["identify", "--actor", "nonsense"], "Unknown walker kind 'nonsense'"),
    (["replay", "--actor", "policy:no/such/checkpoint"], "no/such/checkpoint"),
    (["replay", "--duration", "0"], "--duration must be a positive"),
    (["navigate", "--max-time", "-5"], "--max-time must be a positive"),
    (["navigate", "--runs", "0"], "--runs must be >= 1"),
    (["navigate", "--scenario", "no_such_scenario.yaml"], "does not exist"),
    (["campaign", "--engine", "spark", "--actor", "expert"], "Unknown engine 'spark'"),
    (["campaign", "--actor", "expert", "--nominal", "moon"], "--nominal 'moon'"),
    (["finetune", "no_such_recipe.yaml"], "does not exist"),
    (["footstep-accuracy", "--height", "5"], "--height must lie in the walking box"),
    (["footstep-accuracy", "--settle", "20"], "--settle must be >= 0 s and below --duration"),
    (["refit", "--run-dir", "no/such/run"], "no/such/run"),
    (["ship", "--run-dir", "no/such/run", "--name", "x"], "--run-dir no/such/run is not"),
    (["benchmark", "no_such_benchmark"], "unknown benchmark 'no_such_benchmark'"),
    (["benchmark", "plant_step", "--time-steps", "0.001"], "--time-steps: give at least two"),
    (["benchmark", "plant_step", "--time-steps", "0.0005", "-1"], "received [0.0005, -1.0]"),
    (["collect", "--run-dir", "no/such/run", "--drivers", "no/such/ckpt", "--chunks", "1",
      "--expert", "walking"], "collect needs 'expert' among the drivers"),
    (["pool", "--run-dir", "no/such/pool", "--sources", "no/such/run"],
     "source run no/such/run has no config.json"),
    (["relabel", "--run-dir", "no/such/run", "--out-dir", "no/such/out"], "no/such/run"),
], ids=lambda value: "_".join(value) if isinstance(value, list) else None)
def test_bad_arguments_get_one_line(argv, message, capsys):
    """The verb exits non-zero and its error line names the value."""
    try:
        status = cli.main(argv)
    except SystemExit as stop:  # argparse's parser.error
        status = stop.code
    assert status not in (0, None)
    error = capsys.readouterr().err.strip().splitlines()
    assert error and message in error[-1]
    assert "Traceback" not in "\n".join(error)


def test_verb_help_is_the_verbs_own(capsys):
    """drake-cassie <verb> --help prints that verb's options, not the verb list."""
    with pytest.raises(SystemExit):
        cli.main(["evaluate-walking", "--help"])
    assert "--episodes" in capsys.readouterr().out
