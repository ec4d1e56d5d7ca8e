"""Navigation faults: a walker that falls or breaks ends its episode, bad limits are refused."""

import numpy as np
import pytest

from drake_cassie.navigation.diagram import NavigationConfig
from drake_cassie.navigation.scenario import load_scenario
from drake_cassie.navigation.simulation import simulate_navigation
from drake_cassie.surrogate.walker import SurrogateWalker
from drake_cassie.sysid.model import load_paper_cnn_model

MODEL = load_paper_cnn_model()


class FallingSurrogate(SurrogateWalker):
    """The surrogate, reporting a fall from ``fall_time`` on (as a Cassie walker would)."""

    def __init__(self, fall_time):
        super().__init__(MODEL)
        self._fall_time = fall_time

    def FallReason(self, root_context):
        return "pelvis height 0.4 m" if root_context.get_time() >= self._fall_time else None


def _factory(walker):
    return lambda builder: builder.AddNamedSystem("walker", walker)


def test_a_fall_ends_the_episode_with_its_time():
    """A walker that falls at 0.3 s ends the run there: fell_at, reason, 'fell at t' outcome."""
    run = simulate_navigation(load_scenario(), MODEL, NavigationConfig(measurement_noise_std=None),
                              max_time=2.0, walker_factory=_factory(FallingSurrogate(0.3)))
    assert run.fell_at == pytest.approx(0.3, abs=0.011)
    assert run.final_time < 0.35
    assert not run.reached_goal
    assert run.outcome.startswith("fell at t = 0.3") and "pelvis height" in run.outcome


def test_a_simulation_error_of_a_cassie_like_walker_ends_only_that_episode(monkeypatch):
    """A RuntimeError from the simulator in a walker with FallReason is recorded, not raised."""
    from pydrake.systems.analysis import Simulator
    original = Simulator.AdvanceTo

    def advance_then_fail(self, time):
        original(self, 0.25)
        raise RuntimeError("contact solver failed to converge\nmore detail")

    monkeypatch.setattr(Simulator, "AdvanceTo", advance_then_fail)
    run = simulate_navigation(load_scenario(), MODEL, NavigationConfig(measurement_noise_std=None),
                              max_time=2.0, walker_factory=_factory(FallingSurrogate(np.inf)))
    assert run.fell_at == pytest.approx(0.25)
    assert run.fall_reason == "simulation failed: contact solver failed to converge"


@pytest.mark.parametrize("max_time", [-1.0, 0.0, float("nan"), float("inf")],
                         ids=["negative", "zero", "nan", "inf"])
def test_bad_max_time_is_refused_before_simulating(max_time):
    """simulate_navigation refuses a max_time that is not a positive finite number, naming it."""
    with pytest.raises(ValueError, match=f"max_time must be a positive finite.*{max_time}"):
        simulate_navigation(load_scenario(), MODEL, max_time=max_time,
                            generator=np.random.default_rng(0))


def test_goal_inside_an_obstacle_is_refused_before_simulating():
    """A goal overlapping a pillar is a ScenarioError at load time."""
    from drake_cassie.navigation.scenario import ScenarioError, load_scenario_from_string
    from drake_cassie.paths import SCENARIOS_DIR
    text = (SCENARIOS_DIR / "paper_arch.yaml").read_text()
    with pytest.raises(ScenarioError, match="goal .* is inside obstacle 'right_pillar'"):
        load_scenario_from_string(text.replace("position: [10.0, -1.2]", "position: [5.0, -0.2]"))
