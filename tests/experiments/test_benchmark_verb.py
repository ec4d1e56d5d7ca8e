"""drake-cassie benchmark: runs benchmarks/benchmark_<name>.py with its own options."""

from drake_cassie import cli
from drake_cassie.experiments import benchmark


def test_every_checkout_benchmark_is_a_name():
    names = benchmark.available()
    assert {"campaign_engines", "leg_contact", "sysid"} <= set(names)


def test_a_script_gets_its_options_and_its_exit_code(tmp_path, capsys):
    (tmp_path / "benchmark_echo.py").write_text(
        "import sys\nprint('args', sys.argv[1:])\nsys.exit(3 if '--fail' in sys.argv else 0)\n")
    assert benchmark.main(["echo", "--tasks", "2"], directory=tmp_path) == 0
    assert "args ['--tasks', '2']" in capsys.readouterr().out
    assert benchmark.main(["echo", "--fail"], directory=tmp_path) == 3


def test_an_unknown_or_missing_name_lists_the_valid_ones(capsys):
    assert cli.main(["benchmark", "nope"]) == 2
    assert "unknown benchmark 'nope'. Valid names are: [" in capsys.readouterr().err
    assert cli.main(["benchmark"]) == 2
    assert "names: campaign_engines" in capsys.readouterr().out


def test_a_help_request_reaches_the_script(capsys):
    assert cli.main(["benchmark", "leg_contact", "--help"]) == 0
    assert "usage: benchmark_leg_contact.py" in capsys.readouterr().out
