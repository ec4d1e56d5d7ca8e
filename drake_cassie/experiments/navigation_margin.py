"""Measure the planner model's drift from a walker and derive the DCBF margin (issue 28, sec. 4).

    python -m drake_cassie.experiments.navigation_margin \
        [--walker policy:models/policies/mlp_walking] [--exclude-scenario paper_arch]

Pools the logged navigation runs of ``--walker`` (``drake-cassie navigate``'s
``.npz`` logs under ``--results-dir``, every scenario except the excluded
ones, so the scenario the margin is then evaluated on is not the one it was
measured on), rolls the planner's prediction model (``--model``, default the
walker's identified model) out over the MPC horizon from every planner
update, and measures the distance between predicted and walked positions at
each step (:mod:`drake_cassie.navigation.margin`). Prints mean, 95th, 99th
percentile and max per step; writes the margin (the ``--percentile`` per
step, non-decreasing; ``--shape one_step``: the one-step-ahead percentile
at every step) with the statistics to ``--output`` (default
``diagrams/navigation/<walker>_margin.json``) and a picture beside it.
With heights logged it also writes the arch height margin: the
``--percentile`` of the walked pelvis height above the predicted one, at the
worst horizon step. ``drake-cassie navigate --margin measured`` plans with
both.
"""

import argparse
import sys
from pathlib import Path

import numpy as np

from drake_cassie import paths, walkers
from drake_cassie.experiments.navigate import DEFAULT_RESULTS_DIR, default_margin_file
from drake_cassie.figures import save_figure_png
from drake_cassie.navigation.command_filter import PAPER_COMMAND_CUTOFF_FREQUENCY_HZ
from drake_cassie.navigation.margin import (MARGIN_SHAPES, drift_statistics,
                                           measured_height_margin, save_margin)
from drake_cassie.navigation.mpc_dcbf import MpcDcbfConfig, PredictionModel

DEFAULT_WALKER = paths.DEFAULT_POLICY_SPEC


def plot_drift(statistics, margin, filename: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    horizon = (np.arange(statistics.horizon_steps) + 1) * statistics.time_step
    figure, (ax_steps, ax_hist) = plt.subplots(1, 2, figsize=(11, 4))
    ax_steps.plot(horizon, statistics.drifts.mean(axis=0), label="mean")
    ax_steps.plot(horizon, statistics.percentile(95), label="95th percentile")
    ax_steps.plot(horizon, statistics.percentile(99), label="99th percentile")
    ax_steps.plot(horizon, statistics.drifts.max(axis=0), ":", label="max")
    ax_steps.plot(horizon, margin, "k--", linewidth=2, label="margin")
    ax_steps.set(xlabel="prediction horizon (s)", ylabel="drift |p_predicted - p_walked| (m)",
                 title=f"{statistics.drifts.shape[0]} windows")
    ax_steps.legend(fontsize=8)
    ax_hist.hist(statistics.drifts[:, -1], bins=40)
    ax_hist.set(xlabel=f"drift at {horizon[-1]:.1f} s (m)", ylabel="windows")
    figure.tight_layout()
    save_figure_png(figure, filename, dpi=110)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--walker", default=DEFAULT_WALKER)
    parser.add_argument("--model", type=Path, default=None,
                        help="planner model (default: the walker's identified model)")
    parser.add_argument("--results-dir", type=Path, default=DEFAULT_RESULTS_DIR)
    parser.add_argument("--exclude-scenario", nargs="*", default=["paper_arch"],
                        help="scenarios whose runs are left out (default: paper_arch)")
    parser.add_argument("--solver", default="clarabel")
    parser.add_argument("--percentile", type=float, default=99.0)
    parser.add_argument("--shape", choices=MARGIN_SHAPES, default="growing",
                        help="growing: the percentile at each horizon step; one_step: the "
                             "one-step-ahead percentile at every step")
    parser.add_argument("--output", type=Path, default=None)
    args = parser.parse_args(argv)
    try:
        walker = walkers.parse_walker_spec(args.walker)
        model_file = args.model or walkers.identified_model_file(walker)
        model = walkers.load_walker_model(model_file)
        if not 0.0 < args.percentile <= 100.0:
            raise ValueError(f"--percentile must be in (0, 100]; received {args.percentile}")
    except ValueError as error:
        print(f"{parser.prog}: error: {error}", file=sys.stderr)
        return 2
    name = walkers.walker_name(walker)
    log_files = sorted(f for f in args.results_dir.glob(f"*/{name}/{args.solver}/*.npz")
                       if f.parts[-4] not in args.exclude_scenario)
    if not log_files:
        print(f"{parser.prog}: error: no navigation logs of '{name}' under {args.results_dir} "
              f"outside {args.exclude_scenario}; run drake-cassie navigate --walker "
              f"{args.walker} on other scenarios first", file=sys.stderr)
        return 1
    mpc = MpcDcbfConfig()
    prediction = PredictionModel(model, mpc.time_step, PAPER_COMMAND_CUTOFF_FREQUENCY_HZ)
    try:
        statistics = drift_statistics(prediction, log_files, horizon_steps=mpc.horizon_steps)
    except KeyError as error:
        print(f"{parser.prog}: error: {error} (rerun those navigations with --overwrite)",
              file=sys.stderr)
        return 1
    output = args.output or default_margin_file(walker)
    margin = save_margin(output, statistics, args.percentile, {
        "walker": walkers.walker_spec(walker), "planner_model": str(model_file),
        "excluded_scenarios": args.exclude_scenario,
        "command": "python -m drake_cassie.experiments.navigation_margin " + " ".join(
            argv if argv is not None else sys.argv[1:])}, shape=args.shape)
    summary = statistics.summary()
    print(f"{statistics.drifts.shape[0]} windows from {len(log_files)} runs of {name} "
          f"(scenarios excluded: {args.exclude_scenario}), planner model {model_file}")
    print("| horizon (s) | mean (m) | p95 (m) | p99 (m) | max (m) | margin (m) |")
    print("|---|---|---|---|---|---|")
    for k in range(statistics.horizon_steps):
        if k % 2 == 1 or k == 0:
            print(f"| {summary['horizon_s'][k]:.1f} | {summary['mean_m'][k]:.3f} | "
                  f"{summary['p95_m'][k]:.3f} | {summary['p99_m'][k]:.3f} | "
                  f"{summary['max_m'][k]:.3f} | {margin[k]:.3f} |")
    if statistics.height_excess is not None:
        print(f"arch height margin (pelvis height above the prediction, p{args.percentile:g} "
              f"at the worst step): {measured_height_margin(statistics.height_excess, args.percentile):.3f} m")
    plot_drift(statistics, margin, output.with_suffix(".png"))
    print(f"margin: {output}\npicture: {output.with_suffix('.png')}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
