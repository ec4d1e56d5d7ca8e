"""Behaviour cloning + DAgger: end to end on a toy budget, resuming, and a clone that stands."""

import dataclasses
import hashlib
import json
import shutil
import sys

import numpy as np
import pytest
import torch
from pydrake.systems.analysis import Simulator

from drake_cassie.diagrams import MakeCassieWalker
from drake_cassie.learning import train
from drake_cassie.learning.config import CommandBox, TrainingConfig, config_to_dict
from drake_cassie.learning.dagger import (RunDirectoryError, excitation_window,
                                          iteration_scheduler, load_run_config, rollout_tasks,
                                          run_training)
from drake_cassie.learning.dataset import Dataset
from drake_cassie.learning.rollout import run_rollout
from drake_cassie.policy.checkpoint import load_policy, make_policy
from drake_cassie.policy.walking_policy import policy_actor
from drake_cassie.robot.fall_detection import FallMonitor, pelvis_tilt

TOY = TrainingConfig(expert="standing", seed=7, dagger_iterations=0, expert_rollouts=2,
                     rollouts_per_iteration=2, rollout_duration=2.0, command_hold=2.0,
                     gradient_steps=100, batch_size=64, num_workers=2)


def _sha(path):
    return hashlib.sha256(path.read_bytes()).hexdigest()


@pytest.mark.slow
def test_one_dagger_iteration_runs_end_to_end_and_resumes(tmp_path):
    """BC, one DAgger iteration resumed (2 workers), an interrupted iteration redone identically."""
    run = tmp_path / "run"
    records = run_training(TOY, run, progress=False)
    assert [r.driver for r in records] == ["expert"]
    bc_checkpoint = run / records[0].checkpoint
    bc_sha = _sha(bc_checkpoint.with_suffix(".pt"))
    shutil.copy(run / "training_state_000.pt", tmp_path / "state_000.pt")

    more = dataclasses.replace(TOY, dagger_iterations=1)
    records = run_training(more, run, progress=False)
    assert [r.driver for r in records] == ["expert", "policy"]
    assert _sha(bc_checkpoint.with_suffix(".pt")) == bc_sha  # iteration 0 was not redone
    dagger = records[1]
    assert dagger.new_samples > 0 and dagger.on_policy_action_rms is not None
    assert dagger.total_samples == records[0].total_samples + dagger.new_samples
    assert dagger.checkpoint.endswith(f"samples_{dagger.total_samples:07d}")
    sidecar = json.loads((run / (dagger.checkpoint + ".json")).read_text())
    assert sidecar["training"]["samples"] == dagger.total_samples
    assert sidecar["training"]["expert_samples"] == records[0].total_samples
    latest, iteration_1 = load_policy(run / "policy"), load_policy(run / dagger.checkpoint)
    for name, tensor in latest.network.state_dict().items():
        torch.testing.assert_close(tensor, iteration_1.network.state_dict()[name], rtol=0, atol=0)
    dataset = Dataset.load(run / "dataset.npz")
    assert sorted({r.iteration for r in dataset.rollouts}) == [0, 1]
    assert dataset.num_samples == dagger.total_samples
    assert load_run_config(run) == more
    assert [p.name for p in run.glob("training_state_*.pt")] == ["training_state_001.pt"]

    # Interrupt iteration 1 after its data and weights were written, before its progress entry.
    first_arrays, first_sha = dataset.arrays(), _sha(run / (dagger.checkpoint + ".pt"))
    progress = json.loads((run / "progress.json").read_text())
    progress["completed_iterations"], progress["iterations"] = 1, progress["iterations"][:1]
    (run / "progress.json").write_text(json.dumps(progress))
    shutil.copy(tmp_path / "state_000.pt", run / "training_state_000.pt")  # not yet removed
    redone = run_training(more, run, progress=False)
    assert len(redone) == 2 and redone[1].total_samples == dagger.total_samples
    again = Dataset.load(run / "dataset.npz").arrays()
    for name in ("plant_states", "applied_targets", "expert_targets"):
        np.testing.assert_array_equal(again[name], first_arrays[name])
    assert _sha(run / (redone[1].checkpoint + ".pt")) == first_sha


def test_resuming_with_another_config_is_refused(tmp_path):
    """A run directory made with one config refuses another, naming the differing field."""
    run = tmp_path / "run"
    run.mkdir()
    (run / "config.json").write_text(json.dumps(config_to_dict(TOY)))
    with pytest.raises(RunDirectoryError, match="seed: run has 7, requested 8"):
        run_training(dataclasses.replace(TOY, seed=8), run, progress=False)


def _stand(model, duration=3.0):
    """Pelvis heights (m) and tilts (deg) every 0.1 s under ``model``, and the fall time or None."""
    walker = MakeCassieWalker(None, policy_actor(model))
    simulator = Simulator(walker.diagram)
    root = simulator.get_mutable_context()
    walker.diagram.GetInputPort("command").FixValue(root, [0.0, 0.0, 0.9, 0.0])
    monitor = FallMonitor(walker.diagram, walker.cassie)
    simulator.set_monitor(monitor)
    plant = walker.cassie.plant
    pelvis, plant_context = plant.GetBodyByName("pelvis"), plant.GetMyContextFromRoot(root)
    heights, tilts = [], []
    try:
        for t in np.arange(0.1, duration + 1e-9, 0.1):
            simulator.AdvanceTo(t)
            X_WP = plant.EvalBodyPoseInWorld(plant_context, pelvis)
            heights.append(X_WP.translation()[2])
            tilts.append(np.degrees(pelvis_tilt(X_WP.rotation().matrix())))
    except RuntimeError:
        if monitor.fall_time is None:
            raise
    return np.array(heights), np.array(tilts), monitor.fall_time


@pytest.mark.slow
def test_behaviour_cloned_standing_policy_stands(tmp_path):
    """A clone of 3 noisy 3 s standing demos stands 3 s (z > 0.8 m, tilt < 5 deg); untrained: falls."""
    # Also: on its own trajectory it tracks the expert within 0.01 rad RMS.
    config = dataclasses.replace(
        TOY, expert_rollouts=3, rollout_duration=3.0, command_hold=3.0,
        command_box=CommandBox([0, 0, 0.9, 0], [0, 0, 0.9, 0]), gradient_steps=500,
        batch_size=128, num_workers=1)
    records = run_training(config, tmp_path / "run", progress=False)
    assert records[0].falls == 0
    model = load_policy(tmp_path / "run" / "policy")
    heights, tilts, fell_at = _stand(model)
    assert fell_at is None
    assert heights.min() > 0.8 and abs(heights[-1] - 0.9) < 0.03 and tilts.max() < 5.0

    # On its own trajectory, relabelled by the expert in shadow (a DAgger collection).
    task = rollout_tasks(config, 1, tmp_path / "run" / "policy")[0]
    rollout = run_rollout(task)
    assert rollout.fell_at is None
    assert np.sqrt(np.mean((rollout.applied_targets - rollout.expert_targets) ** 2)) < 0.01

    untrained = make_policy(model.spec, seed=0)
    assert _stand(untrained)[2] is not None


def test_cli_overrides_a_config_file(tmp_path):
    """Flags override a --config JSON file; unspecified fields keep the file's or the defaults."""
    path = tmp_path / "training.json"
    path.write_text(json.dumps({"expert": "standing", "seed": 3, "cassie": {"time_step": 0.001},
                                "command_box": {"low": [0, 0, 0.9, 0], "high": [0, 0, 0.95, 0]}}))
    config, run_dir, progress = train.parse_config(
        ["--run-dir", str(tmp_path / "r"), "--config", str(path), "--seed", "5",
         "--architecture", "cnn", "--iterations", "2", "--learning-rate-schedule", "cosine",
         "--excitation-channels", "vx_desired", "z_desired", "--excitation-chirp-share", "0.8",
         "--quiet"])
    assert (config.seed, config.cassie.time_step, config.network.architecture) == (5, 0.001, "cnn")
    assert config.learning_rate_schedule == "cosine"
    assert config.excitation_channels == ["vx_desired", "z_desired"]
    assert config.excitation_chirp_share == 0.8
    assert config.dagger_iterations == 2 and config.command_box.high[2] == 0.95
    assert not progress and run_dir == tmp_path / "r"
    walking, _, _ = train.parse_config(["--run-dir", "r", "--expert", "walking"])
    assert walking.command_box.high[0] == 1.0  # the walking command box
    walking_module = pytest.importorskip("drake_cassie.control.walking")
    assert walking.cassie.pd_gains == walking_module.walking_pd_gains()  # its PD gains


def test_cli_reports_a_missing_walking_expert(tmp_path, monkeypatch, capsys):
    """`--expert walking` without drake_cassie.control.walking exits 2 with a clear message."""
    monkeypatch.setitem(sys.modules, "drake_cassie.control.walking", None)
    status = train.main(["--expert", "walking", "--run-dir", str(tmp_path / "w"),
                         "--workers", "1", "--quiet"])
    assert status == 2
    assert "WalkingController is not available" in capsys.readouterr().err


def test_edge_share_draws_box_edges_and_zero_keeps_the_uniform_draws():
    box = CommandBox([-0.5, -0.3, 0.8, -0.6], [1.0, 0.3, 1.0, 0.6])
    plain = box.sample(np.random.default_rng(4), 200)
    same = dataclasses.replace(box, edge_share=0.0).sample(np.random.default_rng(4), 200)
    np.testing.assert_array_equal(plain, same)  # old runs draw what they drew
    edges = dataclasses.replace(box, edge_share=1.0).sample(np.random.default_rng(4), 200)
    at_low, at_high = edges == np.array(box.low), edges == np.array(box.high)
    assert np.all(at_low | at_high) and 0.35 < at_low.mean() < 0.65
    half = dataclasses.replace(box, edge_share=0.5).sample(np.random.default_rng(4), 2000)
    share = np.mean((half == np.array(box.low)) | (half == np.array(box.high)))
    assert 0.45 < share < 0.55
    assert np.all((half >= np.array(box.low)) & (half <= np.array(box.high)))
    with pytest.raises(ValueError, match="edge_share"):
        dataclasses.replace(box, edge_share=1.5).validate()


def test_a_run_stored_before_a_new_config_field_still_resumes(tmp_path):
    """A config.json without a field added since (here edge_share) compares at its default."""
    config = dataclasses.replace(TOY, dagger_iterations=0, expert_rollouts=1,
                                 rollouts_per_iteration=1, rollout_duration=0.3, gradient_steps=5,
                                 num_workers=1)
    run = tmp_path / "run"
    run_training(config, run, progress=False)
    stored = json.loads((run / "config.json").read_text())
    del stored["command_box"]["edge_share"]
    (run / "config.json").write_text(json.dumps(stored))
    more = dataclasses.replace(config, dagger_iterations=1)
    assert len(run_training(more, run, progress=False)) == 2
    with pytest.raises(RunDirectoryError, match="command_box"):
        run_training(dataclasses.replace(
            more, command_box=dataclasses.replace(more.command_box, edge_share=0.5)), run,
            progress=False)


def test_cosine_schedule_decays_each_iteration_and_restarts_the_next():
    """Under "cosine" an iteration's steps end at 1 % of the rate; the next starts at it again."""
    config = dataclasses.replace(TOY, gradient_steps=40, learning_rate=2e-3,
                                 learning_rate_schedule="cosine")
    weight = torch.nn.Parameter(torch.zeros(3))
    optimizer = torch.optim.Adam([weight], lr=config.learning_rate)
    for _ in range(2):
        scheduler = iteration_scheduler(optimizer, config)
        assert optimizer.param_groups[0]["lr"] == pytest.approx(2e-3)
        rates = []
        for _ in range(config.gradient_steps):
            optimizer.step()
            scheduler.step()
            rates.append(optimizer.param_groups[0]["lr"])
        assert np.all(np.diff(rates) < 0) and rates[-1] == pytest.approx(2e-5)
    assert iteration_scheduler(optimizer, TOY) is None  # constant: the rate stays put
    assert optimizer.param_groups[0]["lr"] == TOY.learning_rate
    with pytest.raises(ValueError, match="learning_rate_schedule"):
        dataclasses.replace(TOY, learning_rate_schedule="step").validate()


def test_excitation_windows_cut_the_identification_composite_and_zero_keeps_the_box():
    """Windows last the rollout, excite one channel within its identification span about the
    nominal command, and half of them lie in the chirp; share 0 draws the box as before."""
    from drake_cassie.excitation_protocol import AMPLITUDE_RANGES, NOMINAL_COMMAND
    low = NOMINAL_COMMAND + np.array([a for a, _ in AMPLITUDE_RANGES]) - 1e-9
    high = NOMINAL_COMMAND + np.array([b for _, b in AMPLITUDE_RANGES]) + 1e-9
    sign_changes = []
    for seed in range(40):
        times, values = excitation_window(np.random.default_rng(seed), 30.0)
        assert times[0] == 0.0 and 29.9 < times[-1] < 30.0 and np.all(np.diff(times) > 0)
        assert np.all((values >= low) & (values <= high))
        moved = np.ptp(values, axis=0) > 0
        assert moved.sum() <= 1  # one channel excited, the others at nominal
        channel = int(np.argmax(np.ptp(values, axis=0)))
        centred = values[:, channel] - NOMINAL_COMMAND[channel]
        sign_changes.append(np.sum(np.diff(np.sign(centred)) != 0))
    assert 10 <= np.sum(np.array(sign_changes) >= 8) <= 30  # chirps cross nominal often
    box = dataclasses.replace(TOY, expert="walking", command_box=CommandBox(
        [-0.5, -0.3, 0.8, -0.6], [1.0, 0.3, 1.0, 0.6]))
    plain = rollout_tasks(box, 0, None)
    mixed = rollout_tasks(dataclasses.replace(box, excitation_share=1.0), 0, None)
    for a, b in zip(plain, mixed):
        np.testing.assert_array_equal(a.action_noise, b.action_noise)
        assert len(b.command_times) > 100 and len(a.command_times) == 1
    with pytest.raises(ValueError, match="excitation_share"):
        dataclasses.replace(TOY, excitation_share=-0.1).validate()


def test_excitation_windows_keep_to_the_chosen_channels_and_chirp_share():
    """Windows on vx only move vx; a chirp share of 1 puts every window in the chirp
    (crossing nominal often), 0 leaves most outside; unknown channels are refused."""
    from drake_cassie.excitation_protocol import NOMINAL_COMMAND
    for chirp_share, low, high in ((1.0, 20, 20), (0.0, 0, 12)):
        crossings = 0
        for seed in range(20):
            times, values = excitation_window(np.random.default_rng(seed), 30.0,
                                              channels=["vx_desired"], chirp_share=chirp_share)
            assert np.all(values[:, 1:] == NOMINAL_COMMAND[1:])
            assert np.ptp(values[:, 0]) > 0
            centred = values[:, 0] - NOMINAL_COMMAND[0]
            crossings += np.sum(np.diff(np.sign(centred)) != 0) >= 8
        assert low <= crossings <= high, (chirp_share, crossings)
    config = dataclasses.replace(TOY, expert="walking", excitation_share=1.0,
                                 excitation_channels=["yaw_rate_desired"])
    for task in rollout_tasks(config, 0, None):
        assert np.all(task.command_values[:, :3] == NOMINAL_COMMAND[:3])
    with pytest.raises(ValueError, match="excitation_channels"):
        dataclasses.replace(TOY, excitation_channels=["vx"]).validate()
    with pytest.raises(ValueError, match="excitation_chirp_share"):
        dataclasses.replace(TOY, excitation_chirp_share=1.5).validate()
