"""One walker vocabulary: typed configs, spec strings, and MakeWalker's contract ports."""

import json
import math

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from drake_cassie import names, walkers
from drake_cassie.paths import IDENTIFIED_MODELS_DIR, POLICIES_DIR

POLICY = f"policy:{POLICIES_DIR / 'mlp_walking'}"
SURROGATE = f"surrogate:{IDENTIFIED_MODELS_DIR / 'mlp_walking.json'}"
SPECS = ["expert", POLICY, SURROGATE]


@pytest.mark.parametrize("spec, kind", [
    ("expert", walkers.ExpertWalkerConfig),
    ('expert:{"sagittal_feedback_scale": 0.6}', walkers.ExpertWalkerConfig),
    (POLICY, walkers.PolicyWalkerConfig),
    (SURROGATE, walkers.SurrogateWalkerConfig),
], ids=["expert", "expert-overrides", "policy", "surrogate"])
def test_spec_strings_parse_into_typed_configs_and_back(spec, kind):
    """Each spec kind parses into its dataclass, and walker_spec gives the spec back."""
    config = walkers.parse_walker_spec(spec)
    assert isinstance(config, kind)
    assert walkers.parse_walker_spec(walkers.walker_spec(config)) == config


@pytest.mark.parametrize("spec", SPECS, ids=["expert", "policy", "surrogate"])
def test_make_walker_exports_the_contract_ports(spec):
    """MakeWalker returns a Diagram with command (4) -> measured_outputs (4), pose_world (3)."""
    walker = walkers.MakeWalker(spec)
    assert walker.GetInputPort("command").size() == 4
    assert walker.GetOutputPort("measured_outputs").size() == 4
    assert walker.GetOutputPort("pose_world").size() == 3
    assert hasattr(walker, "SetInitialConditions")
    assert hasattr(walker, "FallReason") == walkers.is_cassie_walker(spec)


@pytest.mark.parametrize("spec", [POLICY, SURROGATE], ids=["policy", "surrogate"])
def test_walker_starts_at_the_pose_it_is_given_and_stands(spec):
    """SetInitialConditions puts the walker at [x, y, yaw]; 0.2 s later it is still there."""
    walker = walkers.MakeWalker(spec)
    simulator = Simulator(walker)
    context = simulator.get_mutable_context()
    command = [0.0, 0.0, 0.98, 0.0]
    walker.GetInputPort("command").FixValue(context, command)
    walker.SetInitialConditions(context, [1.5, -2.0, 0.7], command)
    np.testing.assert_allclose(walker.GetOutputPort("pose_world").Eval(context),
                               [1.5, -2.0, 0.7], atol=1e-9)
    simulator.Initialize()
    simulator.AdvanceTo(0.2)
    pose = walker.GetOutputPort("pose_world").Eval(context)
    np.testing.assert_allclose(pose, [1.5, -2.0, 0.7], atol=0.05)
    outputs = walker.GetOutputPort("measured_outputs").Eval(context)
    assert np.all(np.isfinite(outputs)) and 0.9 < outputs[2] < 1.05
    if walkers.is_cassie_walker(spec):
        assert walker.FallReason(context) is None


def test_unknown_kind_lists_the_valid_kinds():
    """An unknown spec kind is a WalkerSpecError listing expert, policy and surrogate."""
    with pytest.raises(walkers.WalkerSpecError,
                       match=r"Unknown walker kind 'mpc'.*\['expert', 'policy', 'surrogate'\]"):
        walkers.parse_walker_spec("mpc:fast")


def test_missing_checkpoint_and_model_files_are_named(tmp_path):
    """A checkpoint or model file that does not exist is named in the error."""
    with pytest.raises(walkers.WalkerSpecError, match="no_such_policy"):
        walkers.parse_walker_spec(f"policy:{tmp_path / 'no_such_policy'}")
    with pytest.raises(walkers.WalkerSpecError, match="no_such_model.json' does not exist"):
        walkers.parse_walker_spec(f"surrogate:{tmp_path / 'no_such_model.json'}")
    with pytest.raises(walkers.WalkerSpecError, match="names no file"):
        walkers.parse_walker_spec("policy:")


def test_model_file_that_does_not_parse_or_has_other_channels_is_named(tmp_path):
    """Malformed JSON, and a model whose channels are not [vx, vy, z, yaw_rate], are refused."""
    broken = tmp_path / "broken.json"
    broken.write_text("{not json")
    with pytest.raises(walkers.WalkerSpecError, match="broken.json' does not parse"):
        walkers.parse_walker_spec(f"surrogate:{broken}")
    data = json.loads((IDENTIFIED_MODELS_DIR / "mlp_walking.json").read_text())
    data["channels"] = data["channels"][:2]
    two = tmp_path / "two_channels.json"
    two.write_text(json.dumps(data))
    with pytest.raises(walkers.WalkerSpecError,
                       match=r"channels \['vx', 'vy'\] \(2 inputs\) do not match"):
        walkers.load_walker_model(two)


def test_bad_expert_overrides_are_refused():
    """Expert overrides that are not JSON, or not WalkingControllerConfig fields, are errors."""
    with pytest.raises(walkers.WalkerSpecError, match="not valid JSON"):
        walkers.parse_walker_spec("expert:{bad")
    with pytest.raises(walkers.WalkerSpecError, match=r"\['no_such_gain'\] are not "
                                                      "WalkingControllerConfig fields"):
        walkers.parse_walker_spec('expert:{"no_such_gain": 1}')


def test_walking_runs_actor_parser_is_the_walker_parser():
    """experiments.walking_runs.make_actor_factory raises the walker vocabulary's errors."""
    from drake_cassie.experiments.walking_runs import make_actor_factory
    with pytest.raises(walkers.WalkerSpecError, match="Valid kinds are"):
        make_actor_factory("bogus")
    with pytest.raises(walkers.WalkerSpecError, match="not a Cassie walker"):
        make_actor_factory(SURROGATE)
    _, config = make_actor_factory(POLICY)
    assert config.time_step == pytest.approx(0.0005)


def test_planner_model_and_command_box_defaults():
    """A Cassie walker's model is models/identified/<name>.json; the box is the walking box."""
    assert walkers.identified_model_file(POLICY) == IDENTIFIED_MODELS_DIR / "mlp_walking.json"
    assert walkers.identified_model_file("expert") == IDENTIFIED_MODELS_DIR / "expert.json"
    box = np.array(names.WALKING_COMMAND_BOX)
    for spec in SPECS:
        np.testing.assert_array_equal(walkers.walker_command_box(spec), box)
    assert math.isclose(box[2, 0], 0.80) and math.isclose(box[2, 1], 1.00)


def test_side_by_side_diagram_feeds_both_walkers_the_same_command():
    """One command source drives Cassie and its surrogate; both logs carry that command."""
    from pydrake.systems.primitives import ConstantVectorSource
    command = [0.3, 0.0, 0.95, 0.1]
    diagram = walkers.MakeSideBySideDiagram(POLICY, command_source=ConstantVectorSource(command))
    for name in ("closed_loop_outputs", "surrogate_outputs", "closed_loop_pose_world",
                 "surrogate_pose_world", "command"):
        assert diagram.HasOutputPort(name)
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    walkers.SetSideBySideInitialConditions(diagram, context, [0.0, 0.0, 0.0],
                                           [0.0, 0.0, 0.95, 0.0])
    simulator.Initialize()
    simulator.AdvanceTo(0.3)
    for name in ("closed_loop", "surrogate"):
        walker = diagram.GetSubsystemByName(name)
        np.testing.assert_array_equal(
            walker.GetInputPort("command").Eval(walker.GetMyContextFromRoot(context)), command)
    log = diagram.GetSubsystemByName("command_logger").FindLog(context)
    np.testing.assert_array_equal(log.data()[:, -1], command)
    for name in ("closed_loop_outputs", "surrogate_outputs"):
        assert np.all(np.isfinite(diagram.GetOutputPort(name).Eval(context)))
    with pytest.raises(walkers.WalkerSpecError, match="must be a Cassie walker"):
        walkers.MakeSideBySideDiagram(SURROGATE)
