"""Train a walking policy by behaviour cloning + DAgger from an expert actor.

    python -m drake_cassie.learning.train --expert standing|walking \\
        --architecture mlp|cnn --run-dir runs/standing_mlp --iterations 4 \\
        [--expert-rollouts 8] [--rollouts-per-iteration 4] [--rollout-duration 4] \\
        [--command-hold 2] [--command-low VX VY Z YAW] [--command-high VX VY Z YAW] \\
        [--command-edge-share 0] [--excitation-share 0] \\
        [--excitation-channels vx_desired ...] [--excitation-chirp-share 0.5] \\
        [--action-noise 0.005] [--initial-velocity-noise 0.01] \\
        [--expert-share-start 0.5] [--expert-share-iterations 10] \\
        [--gradient-steps 2000] [--batch-size 256] [--learning-rate 1e-3] \\
        [--learning-rate-schedule constant|cosine] \\
        [--workers 2] [--seed 0] [--policy-period 0.03] [--time-step 0.0005] \\
        [--initial-dataset runs/other/dataset.npz] [--initial-policy CHECKPOINT]
        [--config training.json] [--quiet]

Iteration 0 clones the noisy expert; each of the ``--iterations`` DAgger
iterations after it rolls out the latest network with the expert in
shadow, relabels, aggregates and retrains. After every iteration the run
directory holds the dataset, the optimizer state and a checkpoint
``checkpoints/iteration_<i>_samples_<n>.{pt,json}`` (``policy.{pt,json}`` is
the latest). Running the same command again resumes an interrupted run
where it stopped; a larger ``--iterations`` continues a finished one.

``--config`` reads a JSON TrainingConfig (any subset of its fields, e.g.
``{"cassie": {"pd_gains": {...}}}``); flags given on the command line
override it. The command box defaults to heights 0.85-1.0 m at rest for
``standing`` and to the walking prototype's range for ``walking``; the
plant's PD gains to its defaults for ``standing`` and to the walking
controller's ``walking_pd_gains()`` for ``walking``.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from drake_cassie import names
from drake_cassie.learning.config import (EXPERTS, LEARNING_RATE_SCHEDULES, TrainingConfig,
                                          config_from_dict, default_command_box)
from drake_cassie.learning.experts import ExpertError, expert_pd_gains
from drake_cassie.policy.networks import ARCHITECTURES

# flag -> TrainingConfig attribute path
FLAG_FIELDS = {
    "expert": "expert", "architecture": "network.architecture", "iterations": "dagger_iterations",
    "expert_rollouts": "expert_rollouts", "rollouts_per_iteration": "rollouts_per_iteration",
    "rollout_duration": "rollout_duration", "command_hold": "command_hold",
    "command_low": "command_box.low", "command_high": "command_box.high",
    "command_edge_share": "command_box.edge_share", "excitation_share": "excitation_share",
    "excitation_channels": "excitation_channels",
    "excitation_chirp_share": "excitation_chirp_share",
    "action_noise": "action_noise_std", "initial_velocity_noise": "initial_pelvis_velocity_std",
    "expert_share_start": "expert_share_start",
    "expert_share_iterations": "expert_share_iterations",
    "gradient_steps": "gradient_steps", "batch_size": "batch_size",
    "learning_rate": "learning_rate", "learning_rate_schedule": "learning_rate_schedule",
    "workers": "num_workers", "seed": "seed",
    "policy_period": "policy_period", "time_step": "cassie.time_step",
    "initial_dataset": "initial_dataset", "initial_policy": "initial_policy",
    "mirror": "mirror_images", "training_threads": "training_threads",
}


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    d = TrainingConfig()
    parser.add_argument("--run-dir", type=Path, required=True)
    parser.add_argument("--config", type=Path, default=None,
                        help="JSON file with (part of) a TrainingConfig")
    parser.add_argument("--expert", choices=EXPERTS, help="required unless --config sets it")
    parser.add_argument("--architecture", choices=ARCHITECTURES,
                        help=f"default {d.network.architecture}")
    parser.add_argument("--iterations", type=int,
                        help=f"DAgger iterations after behaviour cloning (default "
                             f"{d.dagger_iterations})")
    for flag, kind, default, units in (
            ("expert-rollouts", int, d.expert_rollouts, ""),
            ("rollouts-per-iteration", int, d.rollouts_per_iteration, ""),
            ("rollout-duration", float, d.rollout_duration, " s"),
            ("command-hold", float, d.command_hold, " s"),
            ("action-noise", float, d.action_noise_std, " rad (std on the expert's targets)"),
            ("initial-velocity-noise", float, d.initial_pelvis_velocity_std, " m/s"),
            ("expert-share-start", float, d.expert_share_start,
             " (DAgger beta at iteration 1: the expert's share of the applied targets)"),
            ("expert-share-iterations", int, d.expert_share_iterations,
             " (DAgger iterations over which beta falls linearly to 0)"),
            ("gradient-steps", int, d.gradient_steps, " per iteration"),
            ("batch-size", int, d.batch_size, ""),
            ("learning-rate", float, d.learning_rate, ""),
            ("workers", int, d.num_workers, " rollout processes"),
            ("seed", int, d.seed, ""),
            ("training-threads", int, d.training_threads, " torch threads of the training steps"),
            ("policy-period", float, d.policy_period, " s"),
            ("time-step", float, d.cassie.time_step, " s, plant")):
        parser.add_argument(f"--{flag}", type=kind, help=f"default {default}{units}")
    parser.add_argument("--learning-rate-schedule", choices=LEARNING_RATE_SCHEDULES,
                        help="per iteration: constant (default) or cosine (decays to 1 %% of "
                             "--learning-rate over each iteration's gradient steps)")
    parser.add_argument("--initial-dataset", type=str, default=None,
                        help="another run's dataset.npz: its rollouts join iteration 0's data")
    parser.add_argument("--initial-policy", type=str, default=None,
                        help="a checkpoint iteration 0 fine-tunes instead of a fresh network")
    parser.add_argument("--command-low", type=float, nargs=4, metavar=("VX", "VY", "Z", "YAW"))
    parser.add_argument("--command-high", type=float, nargs=4, metavar=("VX", "VY", "Z", "YAW"))
    parser.add_argument("--command-edge-share", type=float,
                        help="probability a command channel is drawn at a box edge (default 0)")
    parser.add_argument("--excitation-share", type=float,
                        help="probability a rollout's commands are a window of the "
                             "identification excitation (default 0)")
    parser.add_argument("--excitation-channels", nargs="+", choices=names.COMMAND_CHANNELS,
                        help="channels an excitation window may excite (default all four)")
    parser.add_argument("--excitation-chirp-share", type=float,
                        help="probability an excitation window lies in the closing chirp "
                             "(default 0.5)")
    parser.add_argument("--mirror", action="store_true", default=None,
                        help="also train on each rollout's left-right mirror image")
    parser.add_argument("--quiet", action="store_true",
                        help="no progress bars (a summary is printed at the end)")
    return parser


def parse_config(argv=None, parser: argparse.ArgumentParser | None = None,
                 ) -> tuple[TrainingConfig, Path, bool]:
    """The TrainingConfig, run directory and progress flag from the command line
    (``parser``: :func:`_parser` with more flags, which the caller reads again)."""
    parser = parser or _parser()
    args = parser.parse_args(argv)
    data = json.loads(args.config.read_text()) if args.config is not None else {}
    config = config_from_dict(TrainingConfig, data)
    if args.expert is None and "expert" not in data:
        parser.error("--expert is required (or set 'expert' in --config)")
    for flag, path in FLAG_FIELDS.items():
        value = getattr(args, flag)
        if value is None:
            continue
        *parents, leaf = path.split(".")
        target = config
        for parent in parents:
            target = getattr(target, parent)
        setattr(target, leaf, list(value) if isinstance(value, list) else value)
    if "pd_gains" not in data.get("cassie", {}):
        gains = expert_pd_gains(config.expert)
        if gains is not None:
            config.cassie.pd_gains = gains
    if "command_box" not in data:
        box = default_command_box(config.expert)
        config.command_box.low = args.command_low or box.low
        config.command_box.high = args.command_high or box.high
    return config, args.run_dir, not args.quiet


def main(argv=None) -> int:
    config, run_dir, progress = parse_config(argv)
    from drake_cassie.learning.dagger import format_record, run_training
    try:
        records = run_training(config, run_dir, progress=progress)
    except (ExpertError, ValueError) as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    if not progress:  # otherwise each iteration printed its line as it ended
        for record in records:
            print(format_record(record))
    if records:
        print(f"{run_dir}: {len(records)} iterations done, {records[-1].total_samples} samples; "
              f"latest policy {run_dir / 'policy.json'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
