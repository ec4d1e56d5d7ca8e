"""Cross-check a walking actor in two simulators: MuJoCo on Agility Robotics' own Cassie
model and Drake on the project's.

    drake-cassie crosscheck --mjcf <path to cassie.xml> --actor policy:models/policies/mlp_walking
        [--sequences 20] [--duration 20] [--seed 0] [--no-drake]
        [--leg-contact on|off] [--workers 2] [--results results/crosscheck]

The MJCF (MuJoCo menagerie ``agility_cassie/cassie.xml``) is read from the
path given and edited in memory (visual meshes dropped, a floor added, the
0.5 ms step set, leg-leg contact on or off; see
:mod:`drake_cassie.crosscheck.mujoco_cassie`). Before any run the two
models are compared at the Drake standing fixed point (z = 0.9 m) mapped
into MuJoCo: every shared body's position (must agree to 1e-6 m),
orientation and spatial velocity, and the policy observation built from
each simulator's state.

Each sequence holds random commands, uniform over the walking command box
(vx [-0.5, 1.0] m/s, vy [-0.3, 0.3] m/s, z [0.80, 1.00] m, yaw rate
[-0.6, 0.6] rad/s), for 4 s each (rng seeded [seed, sequence]), from the
Drake runs' own start (``run_walking``'s: the home keyframe for a policy,
the standing fixed point for the expert). Both simulators run the
project's actor system at its own period with the same joint PD gains and
effort limits (:mod:`drake_cassie.experiments.crosscheck_runs`). Printed side by
side: falls (fall_detection's criteria), time to fall, tracking RMSE per
channel (1 s averages after 1 s of settling following each command change,
as evaluate-walking), leg-leg contacts per sequence (contact events: a
pair counted once while it stays in contact; and steps in contact), mean
pelvis height, and MuJoCo's largest rod stretch (achilles vs 0.5012 m,
plantar vs 0.35012 m). Each sequence's record is written atomically as it
ends to ``<results>/<actor>/seed_<seed>_<duration>s_leg_contact_<on|off>/``;
a rerun skips the sequences already recorded, and ``summary.json`` there
holds the table's figures. ``--workers`` (default 2) spreads the sequences
over spawned processes (``drake_cassie.parallel``).

Exit status: 0 once the comparison has run (falls are findings here, not
failures), 2 with a one-line message for bad input (a path that is not an
MJCF, joints that do not map, an unknown actor, ``mujoco`` not installed)
or a failed mapping check.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from drake_cassie.records import write_json_atomic

from drake_cassie import names, paths

SIMULATORS = ("mujoco", "drake")
SIMULATOR_TITLES = {"mujoco": "MuJoCo (Agility MJCF)", "drake": "Drake (project model)"}
MAPPING_CHECK_HEIGHT = 0.9  # m, pelvis height of the standing fixed point compared


def run_mapping_check(mjcf: str, actor: str, leg_contact: bool):
    """The mapping check of :func:`~drake_cassie.crosscheck.mujoco_cassie.check_mapping` on the
    actor's Drake plant at the standing fixed point, and how the actor drives MuJoCo (its tick
    period, the time step, per leg motor [kp, kd, effort limit]); raises CrosscheckError on bad
    input."""
    from pydrake.systems.framework import DiagramBuilder

    from drake_cassie.crosscheck.mujoco_cassie import (CrosscheckError, MujocoCassie,
                                                       check_mapping, load_mjcf,
                                                       motor_effort_limits)
    from drake_cassie.experiments.walking_runs import make_actor_factory
    from drake_cassie.policy.checkpoint import CheckpointError, plant_pd_gains
    from drake_cassie.robot.cassie_plant import AddCassie
    from drake_cassie.robot.fixed_point import SolveStandingFixedPoint
    try:
        _, cassie_config = make_actor_factory(actor)
    except ValueError as error:  # an unknown actor kind (CheckpointError passes through)
        if isinstance(error, CheckpointError):
            raise
        raise CrosscheckError(str(error)) from None
    builder = DiagramBuilder()
    handles = AddCassie(builder, cassie_config)
    builder.Build()
    cassie = MujocoCassie(load_mjcf(mjcf, leg_contact=leg_contact,
                                    time_step=handles.plant.time_step()),
                          handles.plant, source=mjcf)
    spec = None
    if actor.startswith("policy:"):
        from drake_cassie.policy.checkpoint import read_spec
        spec = read_spec(actor.partition(":")[2])
    fixed_point = SolveStandingFixedPoint(handles.plant, MAPPING_CHECK_HEIGHT)
    check = check_mapping(cassie, fixed_point.positions, spec=spec,
                          command=(0.0, 0.0, MAPPING_CHECK_HEIGHT, 0.0))
    make_actor, _ = make_actor_factory(actor)
    tick = make_actor(handles.plant).GetUniquePeriodicDiscreteUpdateAttribute()
    gains = plant_pd_gains(handles.plant)
    limits = motor_effort_limits(handles.plant)
    actuation = {
        "tick_period": None if tick is None else tick.period_sec(),
        "time_step": cassie.time_step,
        "pd_gains_and_limits": {j: gains[names.leg_name(names.SIDES[0], j)] + [float(limit)]
                                for j, limit in zip(names.LEG_MOTOR_JOINTS, limits)}}
    return check, actuation


def summarize(records: list[dict], simulator: str) -> dict | None:
    """Table figures of one simulator over the sequences' records (None if it did not run)."""
    from drake_cassie.experiments.crosscheck_runs import SequenceFigures
    pairs = [(r["settings"]["index"], SequenceFigures.from_dict(r[simulator]))
             for r in records if r.get(simulator)]
    if not pairs:
        return None
    figures = [f for _, f in pairs]
    errors = np.concatenate([f.errors for f in figures])
    rmse = np.sqrt(np.mean(errors ** 2, axis=0)) if len(errors) else np.full(4, np.nan)
    events = np.array([f.leg_contact_events for f in figures])
    steps = np.array([f.leg_contact_steps for f in figures])
    samples = np.array([f.pelvis_height_samples for f in figures])
    heights = np.where(samples > 0, [f.pelvis_height_mean for f in figures], 0.0)
    stretch = {}
    for f in figures:
        for rod, value in (f.rod_stretch_max or {}).items():
            kind = rod.partition("_")[2]  # achilles_rod / plantar_rod, either side
            stretch[kind] = max(stretch.get(kind, 0.0), value)
    return {
        "sequences": len(figures),
        "falls": [{"sequence": i, "fell_at": f.fell_at, "reason": f.fall_reason}
                  for i, f in pairs if f.fell_at is not None],
        "windows": int(len(errors)),
        "rmse": dict(zip(names.OUTPUT_CHANNELS, map(float, rmse))),
        "leg_contact_events": {"mean": float(events.mean()), "max": int(events.max())},
        "leg_contact_steps": {"mean": float(steps.mean()), "max": int(steps.max())},
        "pelvis_height_mean": float(np.sum(heights * samples) / max(samples.sum(), 1)),
        "rod_stretch_max": stretch or None,
        "real_time_factor": float(np.mean([f.real_time_factor for f in figures])),
        "wall_time": float(sum(f.wall_time for f in figures)),
    }


def table_lines(summaries: dict) -> list[str]:
    """The side-by-side table of per-simulator summaries (a simulator that did not run: "-")."""
    columns = [s for s in SIMULATORS if summaries.get(s)]
    width = 26
    rows = [("", [SIMULATOR_TITLES[s] for s in columns])]

    def row(label, function):
        rows.append((label, [function(summaries[s]) for s in columns]))

    row("falls", lambda s: f"{len(s['falls'])} / {s['sequences']}")
    row("time to fall (s), min / median / max", lambda s: " / ".join(
        f"{t:.2f}" for t in np.percentile([f["fell_at"] for f in s["falls"]], [0, 50, 100]))
        if s["falls"] else "-")
    for channel, unit in zip(names.OUTPUT_CHANNELS, names.OUTPUT_UNITS):
        row(f"RMSE {channel} ({unit})", lambda s, c=channel: f"{s['rmse'][c]:.4f}")
    row("settled 1 s windows", lambda s: f"{s['windows']}")
    row("leg contacts / seq, events mean / max",
        lambda s: f"{s['leg_contact_events']['mean']:.1f} / {s['leg_contact_events']['max']}")
    row("leg contact steps / seq, mean / max",
        lambda s: f"{s['leg_contact_steps']['mean']:.0f} / {s['leg_contact_steps']['max']}")
    row("pelvis height mean (m)", lambda s: f"{s['pelvis_height_mean']:.4f}")
    row("rod stretch max, achilles / plantar (mm)", lambda s: (
        f"{1e3 * s['rod_stretch_max'].get('achilles_rod', float('nan')):.2f} / "
        f"{1e3 * s['rod_stretch_max'].get('plantar_rod', float('nan')):.2f}"
        if s["rod_stretch_max"] else "- (rigid constraints)"))
    row("real-time factor, mean", lambda s: f"{s['real_time_factor']:.2f}")
    if len(columns) == 2:
        rows.append(("RMSE ratio MuJoCo / Drake", [" / ".join(
            f"{summaries['mujoco']['rmse'][c] / summaries['drake']['rmse'][c]:.2f}"
            for c in names.OUTPUT_CHANNELS), "(target <= 1.5 each)"]))
    label_width = max(len(label) for label, _ in rows) + 2
    return [f"{label:<{label_width}}" + "".join(f"{value:<{width}}" for value in values).rstrip()
            for label, values in rows]


def crosscheck(mjcf: str, actor: str, sequences: int, duration: float, seed: int, drake: bool,
               leg_contact: bool, workers: int, results: Path,
               report: Path | None = None) -> dict:
    """Mapping check, then the sequences; prints everything and returns the summary record.

    ``report``: also write the mapping check and the table there (Markdown).
    """
    from drake_cassie.crosscheck.mujoco_cassie import CrosscheckError
    from drake_cassie.experiments.crosscheck_runs import (LEG_CONTACT_COUNTING, SequenceJob,
                                                          run_sequence, stored_record)
    from drake_cassie.experiments.evaluate_walking import results_name
    from drake_cassie.parallel import parallel_map
    mjcf = str(Path(mjcf).resolve()) if Path(mjcf).exists() else str(mjcf)
    contact = "on" if leg_contact else "off"
    # Bad input fails here, before anything is printed.
    check, actuation = run_mapping_check(mjcf, actor, leg_contact)
    print(f"cross-check of {actor}: MuJoCo on {mjcf} (leg-leg contact {contact}) "
          f"{'and Drake on the project model' if drake else '(Drake skipped: --no-drake)'}")
    print(f"actor tick {actuation['tick_period']} s, MuJoCo and Drake step "
          f"{actuation['time_step']} s; joint PD in MuJoCo every step, per leg motor "
          f"[kp N*m/rad, kd N*m*s/rad, joint-side limit N*m]: " + ", ".join(
              f"{j} {[round(v, 3) for v in g]}"
              for j, g in actuation["pd_gains_and_limits"].items()))
    print(f"mapping check (Drake standing fixed point at z = {MAPPING_CHECK_HEIGHT} m, mapped "
          f"into MuJoCo):")
    print("\n".join(check.lines()))
    if not check.passed:
        raise CrosscheckError(f"mapping check failed: body positions differ by "
                              f"{check.position:.2e} m (> 1e-6 m); not running")
    directory = results / results_name(actor) / (
        f"seed_{seed}_{duration:g}s_leg_contact_{contact}")
    directory.mkdir(parents=True, exist_ok=True)
    jobs = [SequenceJob(actor, mjcf, i, seed, duration, leg_contact, drake,
                        str(directory / f"sequence_{i:03d}.json")) for i in range(sequences)]
    records = [stored_record(job) for job in jobs]
    pending = [job for job, record in zip(jobs, records) if record is None]
    workers = max(1, min(workers, len(pending)))
    print(f"{sequences} sequences x {duration:g} s, commands held 4 s (seed {seed}); "
          f"{sequences - len(pending)} already recorded in {directory}; {len(pending)} to run "
          f"on {workers} worker(s)")
    start = time.perf_counter()
    ran = iter(parallel_map(run_sequence, pending, workers) if pending else [])
    records = [record if record is not None else next(ran) for record in records]
    wall = time.perf_counter() - start
    summaries = {s: summarize(records, s) for s in SIMULATORS}
    print(f"\nstart: the Drake runs' own start state (run_walking's default); leg contacts "
          f"counted as {LEG_CONTACT_COUNTING}")
    print("\n".join(table_lines(summaries)))
    for simulator in SIMULATORS:
        for fall in (summaries[simulator] or {}).get("falls", []):
            print(f"  {simulator} sequence {fall['sequence']}: fell at {fall['fell_at']:.2f} s "
                  f"({fall['reason']})")
    print(f"wall time {wall:.1f} s")
    summary = {"actor": actor, "mjcf": mjcf, "sequences": sequences, "duration": duration,
               "seed": seed, "leg_contact": leg_contact, "drake": drake,
               "mapping_check": check.__dict__ | {"passed": check.passed},
               "actuation": actuation,
               "leg_contact_counting": LEG_CONTACT_COUNTING, "summaries": summaries,
               "records": [Path(j.record_path).name for j in jobs], "wall_time": wall}
    write_json_atomic(directory / "summary.json", summary)
    if report is not None:
        report.parent.mkdir(parents=True, exist_ok=True)
        report.write_text("\n".join([
            f"# Cross-check of `{actor}`, leg-leg contact {contact}", "",
            f"Generated by `drake-cassie crosscheck --actor {actor} --leg-contact {contact} "
            f"--sequences {sequences} --duration {duration:g} --seed {seed}` from its run "
            f"records; MuJoCo on Agility's `cassie.xml` "
            f"(sha256 {records[0]['settings']['mjcf_sha256'][:12]}...) beside Drake on the "
            f"project's plant. Leg contacts are {LEG_CONTACT_COUNTING}.", "",
            "Mapping check:", "", "```", *check.lines(), "```", "", "```",
            *table_lines(summaries), "```", ""]))
        print(f"wrote {report}")
    return summary


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--mjcf", required=True,
                        help="Agility's Cassie MJCF (menagerie agility_cassie/cassie.xml), read "
                             "in place")
    parser.add_argument("--actor", default=paths.DEFAULT_POLICY_SPEC,
                        help="'policy:<checkpoint>' or 'expert[:{json}]'")
    parser.add_argument("--sequences", type=int, default=20)
    parser.add_argument("--duration", type=float, default=20.0, help="s per sequence")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--no-drake", action="store_true", help="run MuJoCo only")
    parser.add_argument("--leg-contact", choices=("on", "off"), default="on",
                        help="leg-leg collisions in both simulators: Agility's capsule classes "
                             "in MuJoCo, CassieConfig.leg_contact in Drake (off: the legs meet "
                             "the floor only)")
    parser.add_argument("--workers", type=int, default=2, help="worker processes")
    parser.add_argument("--results", type=Path, default=Path("results/crosscheck"))
    parser.add_argument("--report", type=Path, default=None,
                        help="also write the table as Markdown here, e.g. "
                             "diagrams/crosscheck/mlp_walking_leg_contact_on.md")
    args = parser.parse_args(argv)
    from drake_cassie.crosscheck.mujoco_cassie import (CrosscheckError, MujocoNotInstalled,
                                                       import_mujoco)
    from drake_cassie.policy.checkpoint import CheckpointError
    try:
        import_mujoco()
        if args.sequences < 0 or not args.duration > 0:
            raise CrosscheckError(f"--sequences must be >= 0 and --duration > 0; got "
                                  f"{args.sequences} and {args.duration}")
        summary = crosscheck(args.mjcf, args.actor, args.sequences, args.duration, args.seed,
                             not args.no_drake, args.leg_contact == "on", args.workers,
                             args.results, report=args.report)
    except (CrosscheckError, MujocoNotInstalled, CheckpointError) as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    del summary  # a finished comparison exits 0 whatever fell: falls are findings here
    return 0


if __name__ == "__main__":
    sys.exit(main())
