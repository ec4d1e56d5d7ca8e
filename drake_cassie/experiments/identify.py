"""Identify the closed loop "Cassie + walking actor" as four transfer functions.

    python -m drake_cassie.experiments.identify [--actor expert] [--duration 500]
        [--workers 2] [--results results/identify] [--output models/identified/expert.json]

For each command channel in turn (vx, vy, z, yaw rate) the actor is driven
by the paper's composite excitation on that channel (random steps for 40 %
of the record, random ramps for 40 %, a 0 -> 1 Hz linear chirp for the last
20 %; 500 s by default, as in the paper) while the other channels stay at
their nominal values, after a lead-in at nominal. The measured output of
the same channel (logged at 200 Hz) is fitted with continuous-time
transfer functions of 1..5 poles and 0..poles-1 zeros; the simplest
structure within 0.5 fit-% points of the best is chosen (the paper's
rule). A run that falls is fitted on its data up to 2 s before the fall.
Printed per channel: the order-selection table (fit %, Hankel
singular values), the chosen model's poles, zeros, DC gain, stability,
minimum phase, free-run fit %, fit % after a 5 Hz low-pass of the measured
output, and the linearity cutoff estimated on the chirp. The four models
are saved as one block-diagonal MIMO model (JSON) and plotted to
``diagrams/identification/``. Each channel's run is saved as it ends; a
rerun skips finished runs (and only refits).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import sys
from pathlib import Path

import numpy as np

from drake_cassie import names, records
from drake_cassie.excitation_protocol import (AMPLITUDE_RANGES, LEAD_IN, NOMINAL_COMMAND,
                                              excitation_commands)
from drake_cassie.experiments.walking_runs import WalkingRun, run_walking
from drake_cassie.parallel import parallel_map
from drake_cassie.paths import DIAGRAMS_DIR, IDENTIFIED_MODELS_DIR
from drake_cassie.sysid import analysis, metrics, plots
from drake_cassie.sysid.model import IdentifiedMimoModel
from drake_cassie.sysid.order_selection import select_order

LOG_PERIOD = 0.005  # s
FIT_START = 3.0  # s: the fit starts here, once walking has settled
FALL_MARGIN = 2.0  # s before a fall left out of the fit


def chirp_window(chirp) -> float:
    """Window (s) for fit-versus-frequency: 10 s on the paper's 100 s chirp (0.1 Hz)."""
    return min(10.0, chirp.duration / 5.0)


def _run_channel(args) -> str:
    actor, channel, duration, seed, results_dir, time_step = args
    stem = Path(results_dir) / f"{names.OUTPUT_CHANNELS[channel]}"
    if not records.run_finished(stem):
        times, commands, _ = excitation_commands(channel, duration, seed)
        config = {"experiment": "identification composite",
                  "channel": names.COMMAND_CHANNELS[channel],
                  "duration": duration, "log_period": LOG_PERIOD}
        if time_step is not None:
            config["plant_time_step"] = time_step
        run_walking(actor, times, commands, log_period=LOG_PERIOD, time_step=time_step).save(
            stem, seed=seed, config=config)
    return str(stem)


@dataclasses.dataclass
class ChannelIdentification:
    channel: str
    fell_at: float | None
    selection_table: str
    summary: str
    fit_percent: float
    fit_percent_lowpassed: float
    cutoff_hz: float
    model: object
    record: tuple  # (time, input, output) used for the fit


def identify_channel(run: WalkingRun, channel: int, duration: float, seed: int,
                     *, max_poles: int = 5, nominal=NOMINAL_COMMAND,
                     amplitude_ranges=AMPLITUDE_RANGES,
                     log_period: float = LOG_PERIOD) -> ChannelIdentification:
    """Order selection and fit figures of one channel's composite run (see the module
    docstring); ``nominal`` and ``amplitude_ranges`` are those the run was excited with."""
    _, _, chirp = excitation_commands(channel, duration, seed, nominal=nominal,
                                      amplitude_ranges=amplitude_ranges)
    # A fall's last seconds are not walking: leave them out of the fit.
    end = run.fell_at - FALL_MARGIN if run.fell_at is not None else run.time[-1]
    mask = (run.time >= FIT_START) & (run.time <= end)
    t = run.time[mask] - run.time[mask][0]
    u = run.command[mask, channel]
    y = run.measured_outputs[mask, channel]
    selection = select_order(
        t, u, y, max_poles=max_poles,
        input_name=names.COMMAND_CHANNELS[channel], output_name=names.OUTPUT_CHANNELS[channel],
        provenance={"actor": run.actor, "excitation": "composite steps/ramps/chirp",
                    "duration_s": duration, "seed": seed, "log_rate_hz": 1.0 / log_period,
                    "nominal_command": np.asarray(nominal, dtype=float).tolist(),
                    "amplitude_range": list(amplitude_ranges[channel]),
                    "fell_at": run.fell_at})
    model = selection.chosen.model
    offset = model.provenance.get("output_offset", 0.0)
    fit, _ = metrics.compare(model, t, u, y, output_offset=offset)
    fit_lp, _ = metrics.compare(model, t, u, y, output_offset=offset, lowpass_cutoff_hz=5.0)
    # The chirp's place in the cropped record.
    shift = LEAD_IN - FIT_START
    chirp_in_record = dataclasses.replace(chirp, start_time=chirp.start_time + shift)
    cutoff = float("nan")
    if t[-1] > chirp_in_record.end_time - 1.0:
        curve = analysis.fit_versus_frequency(model, t, u, y, chirp_in_record,
                                              window_duration=chirp_window(chirp_in_record),
                                              output_offset=offset, lowpass_cutoff_hz=5.0)
        cutoff = analysis.estimate_cutoff_frequency(curve)
    return ChannelIdentification(names.OUTPUT_CHANNELS[channel], run.fell_at, selection.table(),
                                 analysis.summarize_model(model).format(), fit, fit_lp, cutoff,
                                 model, (t, u, y, offset, chirp_in_record))


def run_identification(actor: str, duration: float, seed: int, workers: int,
                       results_dir: Path, time_step: float | None = None) -> list[WalkingRun]:
    """The composite run of every channel (records in ``results_dir``, reused if finished);
    ``time_step`` (s) overrides the actor's plant step."""
    results_dir.mkdir(parents=True, exist_ok=True)
    jobs = [(actor, c, duration, seed, str(results_dir), time_step) for c in range(4)]
    stems = parallel_map(_run_channel, jobs, workers)
    return [WalkingRun.load(s) for s in stems]


def write_plots(identified: list[ChannelIdentification], stem: str, directory: Path) -> None:
    directory.mkdir(parents=True, exist_ok=True)
    models = [c.model for c in identified]
    plots.plot_pole_zero_map(models, directory / f"{stem}_pole_zero.png",
                             labels=[c.channel for c in identified],
                             title=f"Identified closed loop ({stem}): poles and zeros")
    plots.plot_bode(models, directory / f"{stem}_bode.png",
                    labels=[c.channel for c in identified], title=f"Identified closed loop ({stem})")
    curves, labels, cutoffs = [], [], []
    for c in identified:
        t, u, y, offset, chirp = c.record
        predicted = metrics.simulate(c.model, t, u, output_offset=offset)
        plots.plot_measured_vs_predicted(t, y, predicted, directory / f"{stem}_{c.channel}.png",
                                         title=f"{c.channel}: measured vs free-run model",
                                         fit_percent=c.fit_percent, output_label=c.channel)
        if t[-1] > chirp.end_time - 1.0:
            curves.append(analysis.fit_versus_frequency(c.model, t, u, y, chirp,
                                                        window_duration=chirp_window(chirp),
                                                        output_offset=offset,
                                                        lowpass_cutoff_hz=5.0,
                                                        predicted=predicted))
            labels.append(c.channel)
            cutoffs.append(c.cutoff_hz)
    if curves:
        plots.plot_fit_versus_frequency(curves, directory / f"{stem}_fit_vs_frequency.png",
                                        labels=labels, cutoffs_hz=cutoffs,
                                        reference_cutoff_hz=0.6)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="drake-cassie identify", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--actor", default="expert")
    parser.add_argument("--duration", type=float, default=500.0,
                        help="excitation length per channel (s); the paper's is 500")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--max-poles", type=int, default=5)
    parser.add_argument("--results", type=Path, default=Path("results/identify"))
    parser.add_argument("--output", type=Path, default=None,
                        help="model JSON (default models/identified/<actor>.json)")
    parser.add_argument("--plots", type=Path, default=DIAGRAMS_DIR / "identification")
    args = parser.parse_args(argv)
    from drake_cassie import walkers
    if not (math.isfinite(args.duration) and args.duration >= 50.0):
        parser.error(f"--duration must be a finite number of seconds >= 50 (the composite's "
                     f"20 % chirp needs 10 s); received {args.duration}")
    if args.workers < 1:
        parser.error(f"--workers must be >= 1; received {args.workers}")
    if not 1 <= args.max_poles <= 8:
        parser.error(f"--max-poles must lie in [1, 8]; received {args.max_poles}")
    try:
        walkers.make_actor_factory(args.actor)
    except walkers.WalkerSpecError as error:
        parser.error(f"--actor: {error}")
    from drake_cassie.policy.checkpoint import checkpoint_stem  # torch only when identifying
    tag = args.actor.split(":", 1)[0] if args.actor.startswith("expert") else \
        checkpoint_stem(args.actor.split(":", 1)[-1]).name
    results_dir = args.results / f"{tag}_{int(args.duration)}s_seed{args.seed}"
    runs = run_identification(args.actor, args.duration, args.seed, args.workers, results_dir)
    identified = [identify_channel(run, c, args.duration, args.seed, max_poles=args.max_poles)
                  for c, run in enumerate(runs)]
    for c, run in zip(identified, runs):
        fell = "no fall" if c.fell_at is None else f"FELL at {c.fell_at:.1f} s (fit on data before)"
        print(f"\n=== {c.channel} ({fell}; simulated {run.time[-1]:.0f} s, "
              f"real-time factor {run.real_time_factor:.2f})")
        print(c.selection_table)
        print(c.summary)
        print(f"free-run fit {c.fit_percent:.2f} %, after 5 Hz low-pass {c.fit_percent_lowpassed:.2f} %"
              f", linearity cutoff on the chirp {c.cutoff_hz:.2f} Hz")
    print(f"\n{'channel':>9} {'poles':>5} {'zeros':>5} {'fit %':>7} {'LP fit %':>8} "
          f"{'stable':>6} {'min-ph':>6} {'DC gain':>8} {'cutoff Hz':>9}")
    for c in identified:
        m = c.model
        print(f"{c.channel:>9} {m.num_poles:>5} {m.num_zeros:>5} {c.fit_percent:7.2f} "
              f"{c.fit_percent_lowpassed:8.2f} {str(m.is_stable):>6} {str(m.is_minimum_phase):>6} "
              f"{m.dc_gain:8.3f} {c.cutoff_hz:9.2f}")
    output = args.output or IDENTIFIED_MODELS_DIR / f"{tag}.json"
    mimo = IdentifiedMimoModel([c.model for c in identified])
    mimo.save_json(output)
    print(f"\nwrote {output}")
    write_plots(identified, tag, args.plots)
    (results_dir / "summary.json").write_text(json.dumps(
        [{"channel": c.channel, "fit_percent": c.fit_percent,
          "fit_percent_lowpassed": c.fit_percent_lowpassed, "cutoff_hz": c.cutoff_hz,
          "fell_at": c.fell_at} for c in identified], indent=2))
    return 0 if all(c.fell_at is None for c in identified) else 1


if __name__ == "__main__":
    sys.exit(main())
