"""The MuJoCo cross-check: model mapping, actor ticking, contact counting, end to end, bad input."""

import json
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("mujoco")

from pydrake.systems.framework import DiagramBuilder  # noqa: E402

from drake_cassie import names  # noqa: E402
from drake_cassie.crosscheck.mujoco_cassie import (MAPPING_TOLERANCE, CrosscheckError,  # noqa: E402
                                                   MujocoCassie, MujocoNotInstalled,
                                                   check_mapping, import_mujoco, load_mjcf)
from drake_cassie.experiments.crosscheck_runs import ActorTicker, command_sequence  # noqa: E402
from drake_cassie.experiments import crosscheck  # noqa: E402
from drake_cassie.experiments.walking_runs import (build_walking_simulation,  # noqa: E402
                                                   make_actor_factory)
from drake_cassie.paths import POLICIES_DIR  # noqa: E402
from drake_cassie.policy.checkpoint import read_spec  # noqa: E402
from drake_cassie.robot.cassie_plant import AddCassie  # noqa: E402
from drake_cassie.robot.fixed_point import SolveStandingFixedPoint  # noqa: E402

MJCF = Path(__file__).parents[2].parent / "shared/reference/cassie/cassie.xml"
POLICY = POLICIES_DIR / "mlp_walking"
ACTOR = f"policy:{POLICY}"

needs_mjcf = pytest.mark.skipif(not MJCF.is_file(), reason=f"{MJCF} (Agility's MJCF) is absent")


@pytest.fixture(scope="module")
def drake_cassie():
    """The plant the default policy acts through, and its standing fixed point at 0.9 m."""
    _, config = make_actor_factory(ACTOR)
    builder = DiagramBuilder()
    handles = AddCassie(builder, config)
    handles.diagram = builder.Build()
    return handles, SolveStandingFixedPoint(handles.plant, 0.9)


def _mujoco_cassie(plant, leg_contact=True):
    return MujocoCassie(load_mjcf(MJCF, leg_contact=leg_contact), plant, source=str(MJCF))


@needs_mjcf
def test_body_poses_agree_at_the_standing_fixed_point(drake_cassie):
    """Every shared body sits where the other model puts it (1e-6 m); rods closed, at length."""
    handles, fixed_point = drake_cassie
    cassie = _mujoco_cassie(handles.plant)
    check = check_mapping(cassie, fixed_point.positions)
    assert check.bodies == len(names.LEG_BODIES) * 2 + 1  # pelvis and both legs
    assert check.passed and check.position <= MAPPING_TOLERANCE
    assert check.orientation < 1e-6 and check.velocity < 1e-6
    assert check.loop_closure < 1e-8
    assert check.motor_limits < 1e-9  # MuJoCo ctrlrange x gear = Drake effort limits
    cassie.set_drake_state(np.concatenate([fixed_point.positions,
                                           np.zeros(handles.plant.num_velocities())]))
    np.testing.assert_allclose(cassie.rod_stretch(), 0.0, atol=1e-8)
    assert sorted({round(r.length, 5) for r in cassie.rods}) == [0.35012, 0.5012]
    assert cassie.feet_on_floor() > 0 and cassie.fall_reason() is None
    tau = np.linspace(-40.0, 40.0, len(names.MOTOR_JOINTS))  # joint side, N*m
    cassie.apply_joint_torques(tau)
    import_mujoco().mj_forward(cassie.model, cassie.data)
    np.testing.assert_allclose(cassie.data.qfrc_actuator[cassie._motor_dof], tau, atol=1e-9)


@needs_mjcf
def test_observation_from_the_mujoco_state_equals_drakes(drake_cassie):
    """Drake state -> MuJoCo -> Drake state is exact, so the policy's observation is too."""
    handles, fixed_point = drake_cassie
    check = check_mapping(_mujoco_cassie(handles.plant), fixed_point.positions,
                          spec=read_spec(POLICY))
    assert check.observation_size == read_spec(POLICY).observation.observation_size
    assert check.state_round_trip < 1e-12 and check.observation < 1e-12


def test_the_ticked_actor_reproduces_the_closed_loops_targets():
    """Fed the closed loop's plant states, ActorTicker gives the closed loop's targets each tick."""
    times, commands = command_sequence(0, 0, 0.2)
    loop = build_walking_simulation(ACTOR, times, commands)
    plant = loop.actuated.cassie.plant
    plant_context = plant.GetMyContextFromRoot(loop.simulator.get_context())
    actor_context = loop.actuated.actor.GetMyContextFromRoot(loop.simulator.get_context())
    targets_port = loop.actuated.actor.GetOutputPort("motor_position_targets")
    h = plant.time_step()
    states, targets = [plant.GetPositionsAndVelocities(plant_context).copy()], []
    for n in range(1, 200):
        loop.simulator.AdvanceTo(n * h)
        states.append(plant.GetPositionsAndVelocities(plant_context).copy())
        targets.append(targets_port.Eval(actor_context).copy())
    make_actor, _ = make_actor_factory(ACTOR)
    ticker = ActorTicker(make_actor, plant, h)
    assert ticker.steps_per_tick == 60  # 33 Hz policy_period on the 0.5 ms step
    ticker.initialize(states[0], loop.schedule.value(0.0).ravel())
    for k in range(4):
        n = k * ticker.steps_per_tick + 1  # the tick at t_k sees the state after step n
        t_k = k * ticker.period
        got = ticker.tick(t_k, states[n], loop.schedule.value(t_k).ravel())
        np.testing.assert_allclose(got, targets[n - 1], atol=1e-12, err_msg=f"tick {k}")
        assert not np.allclose(got, targets[n - 2])  # it is the tick's new output


@needs_mjcf
def test_crossed_legs_touch_with_leg_contact_on_only(drake_cassie):
    """Legs crossed at the hips give leg-leg contacts with leg contact on, none off.

    The pelvis is in the air; standing, the feet meet the floor either way.
    """
    handles, fixed_point = drake_cassie
    plant = handles.plant
    q = fixed_point.positions.copy()
    q[plant.GetBodyByName(names.PELVIS_BODY).floating_positions_start() + 6] = 1.5
    for side, roll in (("left", -0.26), ("right", 0.26)):  # hip roll inward, to its limit
        q[plant.GetJointByName(names.leg_name(side, "hip_roll")).position_start()] = roll
    crossed = np.concatenate([q, np.zeros(plant.num_velocities())])
    standing = np.concatenate([fixed_point.positions, np.zeros(plant.num_velocities())])
    found = {}
    for leg_contact in (True, False):
        cassie = _mujoco_cassie(plant, leg_contact)
        cassie.set_drake_state(crossed)
        found[leg_contact] = cassie.leg_contact_pairs()
        cassie.set_drake_state(standing)
        assert cassie.feet_on_floor() > 0 and cassie.non_foot_body_on_floor() is None
    assert len(found[True]) > 0 and found[False] == set()
    bodies = {cassie.model.body(cassie.model.geom_bodyid[g]).name for pair in found[True]
              for g in pair}
    assert {b.split("-")[0] for b in bodies} == {"left", "right"}


@needs_mjcf
def test_a_short_crosscheck_reports_both_simulators_upright(tmp_path, capsys):
    """2 sequences x 2 s in both simulators: no fall, figures in range; a rerun skips them."""
    argv = ["--mjcf", str(MJCF), "--actor", ACTOR, "--sequences", "2", "--duration", "2",
            "--workers", "1", "--results", str(tmp_path)]
    assert crosscheck.main(argv) == 0
    printed = capsys.readouterr().out
    assert "MuJoCo (Agility MJCF)" in printed and "Drake (project model)" in printed
    assert "RMSE vx (m/s)" in printed and "mapping check" in printed
    directory, = tmp_path.glob("*/seed_0_2s_leg_contact_on")
    summary = json.loads((directory / "summary.json").read_text())
    assert summary["mapping_check"]["passed"]
    for simulator in ("mujoco", "drake"):
        figures = summary["summaries"][simulator]
        assert figures["sequences"] == 2 and figures["falls"] == []
        assert 0.75 < figures["pelvis_height_mean"] < 1.05
        assert all(np.isfinite(v) and v < 0.5 for v in figures["rmse"].values())
        assert figures["leg_contact_events"]["max"] >= 0
    assert 0 < max(summary["summaries"]["mujoco"]["rod_stretch_max"].values()) < 0.02
    records = sorted(directory.glob("sequence_*.json"))
    assert len(records) == 2
    stamps = [r.stat().st_mtime_ns for r in records]
    assert crosscheck.main(argv) == 0  # rerun: both sequences already recorded
    assert "2 already recorded" in capsys.readouterr().out
    assert [r.stat().st_mtime_ns for r in records] == stamps


def _run_cli(argv, capsys):
    from drake_cassie.cli import main
    code = main(["crosscheck", *argv])
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def test_a_path_that_is_not_an_mjcf_gets_one_line(tmp_path, capsys):
    """A missing file, a non-XML file, an XML that is not MJCF: one error line naming the path."""
    text = tmp_path / "notes.txt"
    text.write_text("not xml at all\n")
    urdf = tmp_path / "robot.urdf"
    urdf.write_text("<robot name='r'><link name='a'/></robot>")
    for path, reason in ((tmp_path / "missing.xml", "no such MJCF file"),
                         (text, "is not an MJCF file"), (urdf, "root element is <robot>")):
        code, out, err = _run_cli(["--mjcf", str(path)], capsys)
        assert code == 2 and out == ""
        assert err.count("\n") == 1 and str(path) in err and reason in err


def test_joints_that_do_not_map_are_listed(tmp_path, capsys):
    """An MJCF that is not Cassie: the error lists its unmapped joints and Drake's missing ones."""
    arm = tmp_path / "arm.xml"
    arm.write_text("""<mujoco model="arm"><worldbody><body name="base" pos="0 0 1"><freejoint/>
      <geom type="box" size="0.1 0.1 0.1"/>
      <body name="upper-arm" pos="0 0 0.1"><joint name="shoulder" axis="0 1 0"/>
        <geom type="capsule" fromto="0 0 0 0 0 0.3" size="0.03"/>
        <body name="forearm" pos="0 0 0.3"><joint name="elbow" axis="0 1 0"/>
          <geom type="capsule" fromto="0 0 0 0 0 0.3" size="0.03"/></body></body>
      </body></worldbody></mujoco>""")
    code, out, err = _run_cli(["--mjcf", str(arm)], capsys)
    assert code == 2 and out == "" and err.count("\n") == 1
    assert "['shoulder', 'elbow']" in err and "left_hip_roll" in err and str(arm) in err
    _, config = make_actor_factory(ACTOR)
    builder = DiagramBuilder()
    plant = AddCassie(builder, config).plant
    with pytest.raises(CrosscheckError, match="MuJoCo joints with no Drake joint: .*elbow"):
        MujocoCassie(load_mjcf(arm), plant, source=str(arm))


def test_missing_mujoco_says_how_to_install_it(monkeypatch, capsys):
    """Without mujoco the verb prints one line with the install command."""
    monkeypatch.setitem(sys.modules, "mujoco", None)
    with pytest.raises(MujocoNotInstalled, match=r'pip install -e "\.\[crosscheck\]"'):
        import_mujoco()
    code, out, err = _run_cli(["--mjcf", str(MJCF)], capsys)
    assert code == 2 and out == "" and err.count("\n") == 1
    assert 'pip install -e ".[crosscheck]"' in err


@needs_mjcf
def test_mujoco_falls_by_the_fall_detection_criteria(drake_cassie):
    """A tilted pelvis, a low pelvis and a shin on the floor are falls, named as FallMonitor does."""
    handles, fixed_point = drake_cassie
    plant = handles.plant
    cassie = _mujoco_cassie(plant)
    base = plant.GetBodyByName(names.PELVIS_BODY).floating_positions_start()
    tilted = fixed_point.positions.copy()
    tilted[base:base + 4] = [np.cos(0.4), np.sin(0.4), 0.0, 0.0]  # 0.8 rad of roll
    low = fixed_point.positions.copy()
    low[base + 6] = 0.5
    for q, reason in ((tilted, "pelvis tilt"), (low, "pelvis height")):
        cassie.set_drake_state(np.concatenate([q, np.zeros(plant.num_velocities())]))
        assert reason in cassie.fall_reason()
    kneeling = fixed_point.positions.copy()
    kneeling[base + 6] = 0.62  # the shins reach below the floor, the pelvis stays above 0.55 m
    cassie.set_drake_state(np.concatenate([kneeling, np.zeros(plant.num_velocities())]))
    assert cassie.fall_reason().endswith("touched the ground")


def test_drake_leg_contacts_are_the_left_right_pairs_scene_graph_finds():
    """DrakeLegContacts finds exactly the left-right geometry pairs in contact (none if none)."""
    from pydrake.systems.analysis import Simulator
    from drake_cassie.experiments.crosscheck_runs import DrakeLegContacts
    from drake_cassie.crosscheck.mujoco_cassie import body_side
    builder = DiagramBuilder()
    handles = AddCassie(builder, make_actor_factory(ACTOR)[1])
    diagram = builder.Build()
    plant, scene_graph = handles.plant, handles.scene_graph
    simulator = Simulator(diagram)
    context = plant.GetMyContextFromRoot(simulator.get_mutable_context())
    q = plant.GetPositions(context).copy()
    q[plant.GetBodyByName(names.PELVIS_BODY).floating_positions_start() + 6] = 1.5
    for side, roll in (("left", -0.26), ("right", 0.26)):
        q[plant.GetJointByName(names.leg_name(side, "hip_roll")).position_start()] = roll
    plant.SetPositions(context, q)
    query = scene_graph.get_query_output_port().Eval(
        scene_graph.GetMyContextFromRoot(simulator.get_context()))
    side_of = {g: body_side(plant.get_body(b).name()) for b in plant.GetBodyIndices(
        handles.model_instance) for g in plant.GetCollisionGeometriesForBody(plant.get_body(b))}
    expected = {tuple(sorted((p.id_A.get_value(), p.id_B.get_value())))
                for p in query.ComputePointPairPenetration()
                if {side_of.get(p.id_A), side_of.get(p.id_B)} == set(names.SIDES)}
    # The plant's contact results are sampled in its step (from the configuration it starts at).
    simulator.AdvanceTo(plant.time_step())
    found = DrakeLegContacts(plant, handles.model_instance).pairs(
        plant.get_contact_results_output_port().Eval(context))
    assert found == expected
