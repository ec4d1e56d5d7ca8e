"""The plant-step benchmark's verdict: a coarser step may replace the reference only if no
fit moves by more than MAX_FIT_CHANGE points and nothing falls that did not at the reference."""

import importlib.util

import pytest

from drake_cassie.paths import REPOSITORY_ROOT

SPEC = importlib.util.spec_from_file_location(
    "benchmark_plant_step", REPOSITORY_ROOT / "benchmarks" / "benchmark_plant_step.py")
plant_step = importlib.util.module_from_spec(SPEC)
SPEC.loader.exec_module(plant_step)


def row(fits, falls=(None, None, None, None), wall=100.0):
    channels = ("vx", "vy", "z", "yaw_rate")
    return {"fit_percent": dict(zip(channels, fits)), "fell_at_s": dict(zip(channels, falls)),
            "wall_s": wall}


@pytest.mark.parametrize("candidate, fit, change", [
    (row([50.9, 30.0, 70.0, 40.0], wall=50.0), True, 0.9),
    (row([50.0, 31.2, 70.0, 40.0], wall=50.0), False, 1.2),
    (row([50.0, 30.0, 70.0, 40.0], falls=(None, 12.0, None, None), wall=50.0), False, 0.0),
])
def test_verdict_against_the_reference(candidate, fit, change):
    rows = [row([50.0, 30.0, 70.0, 40.0]), candidate]
    plant_step.compare_to_reference(rows)
    assert rows[1]["fit_for_campaign"] is fit
    assert rows[1]["max_fit_change"] == pytest.approx(change)
    assert rows[1]["speed_up"] == pytest.approx(2.0)
    assert rows[0]["fit_for_campaign"] and rows[0]["max_fit_change"] == 0.0


def test_a_fall_also_at_the_reference_is_not_held_against_the_candidate():
    falls = (None, None, 400.0, None)
    rows = [row([50.0, 30.0, 70.0, 40.0], falls=falls), row([50.5, 30.0, 70.0, 40.0], falls=falls)]
    plant_step.compare_to_reference(rows)
    assert rows[1]["falls_not_at_reference"] == [] and rows[1]["fit_for_campaign"]
