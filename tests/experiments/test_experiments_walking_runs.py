"""The walking closed loop's plant overrides (leg contact, plant step)."""

import pytest

from drake_cassie.experiments.walking_runs import build_walking_simulation

TIMES = [0.0, 0.2]
COMMANDS = [[0.0, 0.0, 0.9, 0.0]] * 2


def test_time_step_override_sets_the_plant_step_and_the_loop_walks():
    loop = build_walking_simulation("expert", TIMES, COMMANDS, time_step=0.001)
    assert loop.actuated.cassie.plant.time_step() == pytest.approx(0.001)
    loop.simulator.AdvanceTo(0.2)
    assert loop.monitor.fall_time is None


@pytest.mark.parametrize("time_step", [0.0, -0.001, float("nan")])
def test_bad_time_step_is_refused_naming_the_value(time_step):
    with pytest.raises(ValueError, match=f"time_step must be .*received {time_step}"):
        build_walking_simulation("expert", TIMES, COMMANDS, time_step=time_step)
