"""The system-identification campaign, driven by a fast fake closed loop with known dynamics.

The fake (:func:`fake_run_walking`, ``run_walking``'s signature) answers each
command channel through a known transfer function, adds a 1.25 Hz stepping
sway on vy, white noise, a coupling from commanded vx into yaw rate, and
"falls" whenever the commanded height exceeds FAKE_FALL_HEIGHT (so the
paper's nominal z = 0.98 m falls at once and the z chirp falls early).
"""

import dataclasses
import hashlib
import importlib.util
import json
import os
import sys
from pathlib import Path

import numpy as np
import pytest

from drake_cassie import cli, names, records
from drake_cassie.experiments import campaign, campaign_report
from drake_cassie.experiments.campaign import (CampaignConfig, CampaignError, ChirpStudy,
                                               DecouplingStudy, IdentificationStudy,
                                               NominalCommand, ValidationStudy)
from drake_cassie.experiments.walking_runs import WalkingRun
from drake_cassie.sysid import metrics
from drake_cassie.sysid.model import IdentifiedTransferFunction

# ----- the fake closed loop ---------------------------------------------------------

FAKE_PLANTS = {  # (numerator, denominator) per output channel, s-domain
    "vx": ([1.5], [1.0, 1.5]),                 # pole -1.5 rad/s
    "vy": ([2.0], [1.0, 2.0]),                 # pole -2 rad/s
    "z": ([4.0], [1.0, 4.0]),                  # pole -4 rad/s
    "yaw_rate": ([6.0], [1.0, 3.0, 6.0]),      # poles -1.5 +- 1.94j rad/s
}
FAST_ACTOR = 'expert:{"sagittal_feedback_scale": 0.6}'
FAST_VX_POLE = 3.0  # rad/s: the vx pole of FAST_ACTOR
SWAY_FREQUENCY_HZ = 1.25
SWAY_AMPLITUDE = 0.05  # m/s on vy
SWAY_PHASE = 1.0  # rad at t = 0: stride bins do not start at the sway's extremes
NOISE_STD = 0.003
COUPLING_GAIN = 0.6  # rad/s of yaw rate per m/s of commanded vx (through the vx dynamics)
FAKE_FALL_HEIGHT = 0.975  # m
CALLS_ENV = "CAMPAIGN_FAKE_CALLS"


def fake_plant(actor_spec: str, channel: str) -> IdentifiedTransferFunction:
    numerator, denominator = FAKE_PLANTS[channel]
    if channel == "vx" and "sagittal_feedback_scale" in actor_spec:
        numerator, denominator = [FAST_VX_POLE], [1.0, FAST_VX_POLE]
    return IdentifiedTransferFunction(numerator, denominator, f"{channel}_desired", channel)


def fake_run_walking(actor_spec, times, commands, *, log_period=0.01, **unused) -> WalkingRun:
    """A WalkingRun of the known linear closed loop under the zero-order-hold commands."""
    if os.environ.get(CALLS_ENV):
        with open(os.environ[CALLS_ENV], "a") as calls:
            calls.write(f"{actor_spec}\n")
    times, commands = np.asarray(times, float), np.asarray(commands, float)
    t = np.arange(log_period, times[-1] + 1e-9, log_period)
    u = commands[np.searchsorted(times, t, side="right") - 1]
    rng = np.random.default_rng(np.frombuffer(hashlib.sha1(u.tobytes()).digest()[:8], np.uint32))
    y = np.column_stack([metrics.simulate(fake_plant(actor_spec, c), t, u[:, i])
                         for i, c in enumerate(names.OUTPUT_CHANNELS)])
    y[:, 1] += SWAY_AMPLITUDE * np.sin(2 * np.pi * SWAY_FREQUENCY_HZ * t + SWAY_PHASE)
    vx_response = metrics.simulate(fake_plant(actor_spec, "vx"), t, u[:, 0])
    y[:, 3] += COUPLING_GAIN * (vx_response - vx_response[0])
    y += NOISE_STD * rng.standard_normal(y.shape)
    fell_at, reason = None, None
    too_high = np.flatnonzero(u[:, 2] > FAKE_FALL_HEIGHT)
    if too_high.size:
        fell_at, reason = float(t[too_high[0]] + 0.3), "fake: commanded z too high"
        keep = t <= fell_at
        t, u, y = t[keep], u[keep], y[keep]
    return WalkingRun(actor_spec, t, u, y, np.zeros((t.size, 3)), float(times[-1]), fell_at,
                      reason, wall_time=1.0)


def ci_config() -> CampaignConfig:
    """The paper's protocol, shortened for CI (short records, max 2 poles, 100 Hz logs)."""
    return CampaignConfig(
        nominals=[NominalCommand("project", [0.3, 0.0, 0.92, 0.0]),
                  NominalCommand("paper", [0.0, 0.0, 0.98, 0.0])],
        amplitude_ranges=[[-0.3, 0.3], [-0.2, 0.2], [-0.05, 0.05], [-0.4, 0.4]],
        log_period=0.01, stride_period=0.4,
        identification=IdentificationStudy(duration=40.0, seed=0, max_poles=2),
        validation=ValidationStudy(seeds=[10], duration=20.0),
        chirps=ChirpStudy(duration=20.0, amplitudes=[0.3, 0.2, 0.06, 0.4], seeds=[20, 21, 22],
                          window_duration=4.0),
        decoupling=DecouplingStudy(cutoff_hz=0.6))


ACTORS = ["expert", FAST_ACTOR]


@pytest.fixture(scope="module")
def campaign_run(tmp_path_factory):
    """Both actors, local engine with two workers; calls counted in a file."""
    root = tmp_path_factory.mktemp("campaign")
    calls = root / "calls.txt"
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv(CALLS_ENV, str(calls))
        outcome = campaign.run_campaign(ACTORS, ci_config(), results=root / "results",
                                        engine="local", workers=2, simulate=fake_run_walking,
                                        report=root / "report.md", log=lambda line: None)
    analyses = [json.loads(p.read_text()) for p in outcome.analysis_files]
    return {"root": root, "results": root / "results", "calls": calls, "outcome": outcome,
            "analyses": analyses}


def _nominal(analysis: dict, name: str = "project") -> dict:
    return next(n for n in analysis["nominals"] if n["name"] == name)


def _channel(analysis: dict, channel: str, nominal: str = "project") -> dict:
    return _nominal(analysis, nominal)["channels"][names.OUTPUT_CHANNELS.index(channel)]


def _poles(identification: dict) -> np.ndarray:
    return np.array([complex(*p) for p in identification["structure"]["poles"]])


# ----- identification, validation, chirps, decoupling ------------------------------

def test_identification_recovers_the_known_poles(campaign_run):
    """The chosen models' poles are the fake's within 5 % (vx per actor, yaw-rate pair)."""
    expert, fast = campaign_run["analyses"]
    assert campaign_run["outcome"].failed == {}
    for analysis, pole in ((expert, -1.5), (fast, -FAST_VX_POLE)):
        identified = _channel(analysis, "vx")["identification"]
        assert identified["status"] == "ok"
        np.testing.assert_allclose(_poles(identified), [pole], rtol=0.05)
    yaw = _channel(expert, "yaw_rate")["identification"]
    true_pair = np.roots(FAKE_PLANTS["yaw_rate"][1])
    np.testing.assert_allclose(np.sort_complex(_poles(yaw)), np.sort_complex(true_pair),
                               rtol=0.05)
    assert yaw["structure"]["is_stable"] and yaw["structure"]["is_minimum_phase"]
    np.testing.assert_allclose(yaw["structure"]["dc_gain"], 1.0, rtol=0.05)


def test_validation_is_high_on_fresh_seeds(campaign_run):
    """On never-fitted records the linear fake scores > 90 % after the 5 Hz low-pass (free
    run), > 80 % raw and > 75 % five steps ahead (white noise is what is left)."""
    config = ci_config()
    for channel in ("vx", "z", "yaw_rate"):
        for kind in ("steps", "ramps"):
            records = _channel(campaign_run["analyses"][0], channel)["validation"][kind]["records"]
            assert [r["seed"] for r in records] == config.validation.seeds
            for record in records:
                assert record["status"] == "ok", record
                assert record["fit_percent"]["lowpassed"] > 90.0
                assert record["fit_percent"]["raw"] > 80.0
                assert record["k_step_fit_percent"] > 75.0
    assert not set(config.validation.seeds) & config.fitting_seeds


def test_validation_seeds_must_be_fresh():
    """A validation seed that is also a fitting seed is refused, naming it."""
    config = ci_config()
    config.validation.seeds = [config.chirps.seeds[1]]
    with pytest.raises(CampaignError, match=r"validation.seeds \[21\] are also fitting seeds"):
        config.validate()


def test_stride_averaged_fit_exceeds_raw_on_the_swaying_channel(campaign_run):
    """vy sways at 1.25 Hz: averaging over 0.4 s steps scores the model higher than raw."""
    fits = _channel(campaign_run["analyses"][0], "vy")["identification"]["fit_percent"]
    assert fits["stride_averaged"] > fits["raw"] + 2.0
    assert fits["lowpassed"] == pytest.approx(fits["raw"], abs=3.0)  # the sway is below 5 Hz


def test_stride_averages_of_a_sinusoid():
    """Averaging over one period cancels a 1.25 Hz sway; over half a period it does not."""
    t = np.arange(0.0, 16.0, 0.01)
    sway = np.sin(2 * np.pi * SWAY_FREQUENCY_HZ * t)
    assert np.abs(campaign.stride_averages(t, sway, 0.8)).max() < 1e-9
    assert np.abs(campaign.stride_averages(t, sway, 0.4)).max() == pytest.approx(2 / np.pi,
                                                                                 rel=0.02)
    assert campaign.stride_averages(t, t, 0.4).size == 40


def test_chirps_give_mean_and_spread_over_seeds(campaign_run):
    """Three chirp seeds per channel; vy's fit drops with frequency (sway vs a falling gain)."""
    vy = _channel(campaign_run["analyses"][0], "vy")["chirps"]
    assert [r["seed"] for r in vy["per_seed"]] == [20, 21, 22]
    assert all(r["status"] == "ok" for r in vy["per_seed"])
    starts = {r["chirp_start_s"] for r in vy["per_seed"]}
    assert len(starts) == 3  # each seed starts the sweep at another gait phase
    summary = vy["summary"]
    assert summary["seeds_scored"] == 3 and len(summary["fit_percent_std"]) == 5
    assert summary["fit_percent_mean"][0] > summary["fit_percent_mean"][-1] + 10.0
    z = _channel(campaign_run["analyses"][0], "z")["chirps"]
    assert z["summary"]["status"] == campaign.NOT_COMPUTED
    assert "fell at" in z["per_seed"][0]["reason"]


def test_decoupling_shows_the_injected_coupling(campaign_run):
    """Diagonal high; vx chirp into yaw rate (the coupling) scores lower; yaw into vx does not."""
    table = _nominal(campaign_run["analyses"][0])["decoupling"]
    fit = np.array([[np.nan if v is None else v for v in row] for row in table["fit_percent"]])
    vx, vy, z, yaw = range(4)
    assert fit[vx, vx] > 90.0 and fit[yaw, yaw] > 90.0
    assert fit[yaw, vx] < fit[yaw, yaw] - 10.0
    assert fit[vx, yaw] > fit[vx, vx] - 2.0
    assert np.isnan(fit[z, z]) and np.isnan(fit[vx, z])  # the z chirp falls
    assert "fell at" in table["not_computed"]["0,2"]
    before = np.array(table["fit_percent_before_cutoff"], dtype=float)
    assert before[yaw, vx] < before[yaw, yaw] - 10.0


def test_an_unstable_chirp_fit_falls_back_to_the_chirps_own_structure(campaign_run):
    """When the composite's structure fits the yaw-rate chirp unstably, the chirp gets its own
    structure (chosen by the same rule) and the diagonal is still scored."""
    real_fit = campaign.fit_transfer_function

    def unstable_on_the_yaw_chirp(t, u, y, num_poles, num_zeros, **kwargs):
        model, info = real_fit(t, u, y, num_poles, num_zeros, **kwargs)
        if kwargs.get("output_name") == "yaw_rate" and "only" in str(kwargs.get("provenance")):
            model = IdentifiedTransferFunction([1.0], [1.0, -0.5], model.input_name,
                                               model.output_name)  # pole +0.5 rad/s
        return model, info

    tasks = campaign.campaign_tasks("expert", ci_config(), np.array(names.WALKING_COMMAND_BOX))
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(campaign, "fit_transfer_function", unstable_on_the_yaw_chirp)
        analysis = campaign.analyze_actor(campaign_run["results"], "expert", ci_config(), tasks)
    table = _nominal(analysis)["decoupling"]
    yaw = names.OUTPUT_CHANNELS.index("yaw_rate")
    chirp_model = table["chirp_models"][yaw]
    assert "selected on the chirp" in chirp_model["provenance"]["structure"]
    assert np.all(np.roots(chirp_model["denominator"]).real < 0)
    assert table["fit_percent"][yaw][yaw] > 90.0
    vx = names.OUTPUT_CHANNELS.index("vx")  # a channel whose fit was left alone keeps it
    assert "structure" not in table["chirp_models"][vx]["provenance"]


def test_a_campaign_on_vy_alone_studies_only_vy(campaign_run, tmp_path):
    """The cross-policy study's shape: one channel, its identification, validation and chirps;
    the others reported as outside the campaign, and the report still renders."""
    config = dataclasses.replace(ci_config(), channels=["vy"],
                                 nominals=ci_config().nominals[:1])
    tasks = campaign.campaign_tasks("expert", config, np.array(names.WALKING_COMMAND_BOX))
    assert {t.channels for t in tasks} == {(1,)} and len(tasks) == 1 + 2 + 3
    outcome = campaign.run_campaign(["expert"], config, results=tmp_path / "results",
                                    engine="local", workers=1, simulate=fake_run_walking,
                                    report=tmp_path / "report.md", log=lambda line: None)
    analysis = json.loads(outcome.analysis_files[0].read_text())
    vy, vx = _channel(analysis, "vy"), _channel(analysis, "vx")
    assert vy["identification"]["status"] == "ok"
    full = _channel(campaign_run["analyses"][0], "vy")  # the same records in the full campaign
    assert vy["identification"]["fit_percent"] == full["identification"]["fit_percent"]
    assert vy["chirps"]["summary"]["cutoff_hz_mean"] == full["chirps"]["summary"][
        "cutoff_hz_mean"]
    assert vy["chirps"]["summary"]["status"] == "ok"
    assert "not among this campaign's channels" in vx["identification"]["reason"]
    table = _nominal(analysis)["decoupling"]
    full_table = _nominal(campaign_run["analyses"][0])["decoupling"]
    assert table["fit_percent"][1][1] == full_table["fit_percent"][1][1]
    assert table["fit_percent"][1][0] is None and table["fit_percent"][0][0] is None
    report = (tmp_path / "report.md").read_text()
    across = report.split("## Across actors")[1].split("\n## ")[0]
    assert "| vy | expert |" in across and "| vx |" not in across  # studied channels only
    with pytest.raises(CampaignError, match="channels must be distinct names"):
        dataclasses.replace(config, channels=["vy", "pitch"]).validate()


def test_a_fall_at_the_paper_nominal_is_recorded_not_raised(campaign_run):
    """The fake falls at z = 0.98 m: every figure there reads 'not computed' with the fall."""
    for channel in names.OUTPUT_CHANNELS:
        identified = _channel(campaign_run["analyses"][0], channel, "paper")["identification"]
        assert identified["status"] == campaign.NOT_COMPUTED
        assert "fell at 0.31 s" in identified["reason"]


# ----- tasks, engines, resume -------------------------------------------------------

def test_task_ids_are_stable_and_track_the_config():
    """Same config, same ids; a longer chirp renames the chirp tasks only."""
    config = ci_config()
    box = np.array(names.WALKING_COMMAND_BOX)
    first = campaign.campaign_tasks("expert", config, box)
    assert [t.id for t in first] == [t.id for t in campaign.campaign_tasks("expert", config, box)]
    assert len({t.id for t in first}) == len(first) == 2 * (4 + 8 + 12 + 6)
    longer = dataclasses.replace(config, chirps=dataclasses.replace(config.chirps, duration=30.0))
    second = campaign.campaign_tasks("expert", longer, box)
    changed = {a.kind for a, b in zip(first, second) if a.id != b.id}
    assert changed == {"chirp"}


def _records(directory: Path) -> dict:
    stored = {}
    for stem in sorted(p.with_suffix("") for p in directory.glob("*.npz")):
        arrays, summary = records.read_run(stem)
        summary.pop("wall_time"), summary.pop("real_time_factor")
        stored[stem.name] = (arrays, summary)
    return stored


def _assert_same_records(left: Path, right: Path, *, subset: bool = False) -> None:
    """``left``'s records equal ``right``'s (with ``subset``: those ``right`` has of them)."""
    a, b = _records(left), _records(right)
    if subset:
        b = {key: b[key] for key in a if key in b}
    assert a.keys() == b.keys() and a
    for key in a:
        assert a[key][1] == b[key][1]
        for name, array in a[key][0].items():
            np.testing.assert_array_equal(array, b[key][0][name])


def test_local_engine_one_worker_matches_two(campaign_run, tmp_path):
    """workers=1 (this process) writes exactly the records workers=2 (spawned) wrote."""
    tasks = campaign.campaign_tasks("expert", ci_config(), np.array(names.WALKING_COMMAND_BOX))
    summary = campaign.run_tasks(tasks, tmp_path, engine="local", workers=1,
                                 simulate=fake_run_walking)
    assert len(summary.ran) == len(tasks) and not summary.failed
    _assert_same_records(tmp_path / "expert", campaign_run["results"] / "expert")


@pytest.mark.skipif(importlib.util.find_spec("ray") is None, reason="ray is not installed")
def test_the_analysis_counts_the_simulation_cost_of_each_part(campaign_run):
    """Per part, the records' simulated and wall seconds (the fake run takes 1 s of wall)."""
    parts = campaign_run["analyses"][0]["simulations"]["parts"]
    config = ci_config()
    nominals, channels = len(config.nominals), len(config.channel_indices)
    assert parts["identification"]["runs"] == nominals * channels
    assert parts["validation"]["runs"] == nominals * channels * len(config.validation.kinds)
    assert parts["chirps"]["runs"] == nominals * channels * len(config.chirps.seeds)
    assert parts["chirp pairs"]["runs"] == nominals * channels * (channels - 1) // 2
    for part in parts.values():
        assert part["wall_s"] == pytest.approx(1.0 * part["runs"])
    # The paper's nominal falls at once (fake): its identification records end early.
    assert 0 < parts["identification"]["simulated_s"] < nominals * channels * (
        config.identification.duration + 10.0)
    report = (campaign_run["root"] / "report.md").read_text()
    assert "**Simulation cost** per part" in report and "| chirp pairs |" in report


def test_ray_engine_matches_local(campaign_run, tmp_path):
    """The ray engine (a local Ray, workers writing the records) matches the local engine,
    on one task of each kind (every task would only repeat the same path)."""
    import ray
    tasks = campaign.campaign_tasks("expert", ci_config(), np.array(names.WALKING_COMMAND_BOX))
    tasks = list({task.kind: task for task in tasks}.values())
    ray.init(num_cpus=2, log_to_driver=False, include_dashboard=False,
             runtime_env={"env_vars": {"PYTHONPATH": os.pathsep.join(sys.path)}})
    try:
        summary = campaign.run_tasks(tasks, tmp_path, engine="ray", simulate=fake_run_walking)
    finally:
        ray.shutdown()
    assert len(summary.ran) == len(tasks) and not summary.failed
    _assert_same_records(tmp_path / "expert", campaign_run["results"] / "expert", subset=True)


def test_rerun_simulates_nothing_and_resumes_a_lost_record(campaign_run):
    """A second pass reuses every record; with one record deleted it simulates just that one."""
    calls = campaign_run["calls"]
    first_pass = len(calls.read_text().splitlines())
    tasks = [t for actor in ACTORS for t in campaign.campaign_tasks(
        actor, ci_config(), np.array(names.WALKING_COMMAND_BOX))]
    assert first_pass == len(tasks)
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv(CALLS_ENV, str(calls))
        again = campaign.run_tasks(tasks, campaign_run["results"], workers=2,
                                   simulate=fake_run_walking)
        assert again.ran == [] and len(again.skipped) == len(tasks)
        assert len(calls.read_text().splitlines()) == first_pass
        lost = campaign.record_stem(campaign_run["results"], tasks[5])
        lost.with_name(lost.name + ".json").unlink()
        resumed = campaign.run_tasks(tasks, campaign_run["results"], workers=2,
                                     simulate=fake_run_walking)
    assert resumed.ran == [tasks[5].id]
    assert len(calls.read_text().splitlines()) == first_pass + 1


def test_a_failing_simulation_costs_only_itself(tmp_path):
    """A simulation that raises is reported; the others' records are written."""
    tasks = campaign.campaign_tasks("expert", ci_config(), np.array(names.WALKING_COMMAND_BOX))
    summary = campaign.run_tasks(tasks[:3], tmp_path, workers=1, simulate=_failing_on_vy)
    assert list(summary.failed) == [tasks[1].id] and "vy broke" in summary.failed[tasks[1].id]
    assert len(summary.ran) == 2 and campaign.record_exists(tmp_path, tasks[2])


def _failing_on_vy(actor_spec, times, commands, *, log_period=0.01):
    if np.ptp(commands[:, 1]) > 0:
        raise RuntimeError("vy broke")
    return fake_run_walking(actor_spec, times, commands, log_period=log_period)


# ----- bad input ---------------------------------------------------------------------

def test_a_bad_engine_is_one_line_error(tmp_path):
    """An unknown engine names itself and the valid ones, before anything runs."""
    with pytest.raises(CampaignError) as error:
        campaign.run_campaign(["expert"], ci_config(), results=tmp_path, engine="warp",
                              simulate=fake_run_walking)
    message = str(error.value)
    assert "'warp'" in message and "['local', 'ray']" in message and "\n" not in message
    assert not any(tmp_path.iterdir())


@pytest.mark.parametrize("argv, message", [
    (["--engine", "warp", "--actor", "expert"], "Unknown engine 'warp'"),
    (["--actor", "nonsense"], "Unknown walker kind 'nonsense'"),
    (["--actor", "expert", "--config", "no_such_campaign.yaml"],
     "no_such_campaign.yaml does not exist"),
    ([], "give at least one --actor"),
], ids=["engine", "actor", "config", "no_actor"])
def test_cli_bad_arguments_get_one_line(argv, message, capsys, tmp_path):
    """drake-cassie campaign exits 2 with one error line naming the value."""
    status = cli.main(["campaign", *argv, "--results", str(tmp_path / "results")])
    error = capsys.readouterr().err.strip().splitlines()
    assert status == 2 and len(error) == 1 and message in error[0]
    assert not (tmp_path / "results").exists()


def test_the_paper_config_file_holds_the_defaults():
    """models/campaigns/paper.yaml loads to CampaignConfig() (the paper's protocol)."""
    config = campaign.load_config(campaign.DEFAULT_CONFIG_FILE)
    assert config == CampaignConfig()
    assert config.identification.duration == 500.0 and config.chirps.duration == 100.0
    assert (config.chirps.start_frequency_hz, config.chirps.end_frequency_hz) == (0.0, 1.0)
    assert config.nominals[1].command == [0.0, 0.0, 0.98, 0.0]


# ----- the report --------------------------------------------------------------------

def test_report_prints_the_figures_of_analysis_json(campaign_run):
    """Each actor's measured fits appear as stored; the cross-actor table lists both actors."""
    report = (campaign_run["root"] / "report.md").read_text()
    assert report == campaign_report.format_report(
        campaign_run["analyses"], [str(p) for p in campaign_run["outcome"].analysis_files])
    across = report.split("## Across actors")[1].split("\n## ")[0]
    for analysis in campaign_run["analyses"]:
        fits = _channel(analysis, "vx")["identification"]["fit_percent"]
        row = (f"| vx | {analysis['actor_name']} | {fits['raw']:.2f} | {fits['lowpassed']:.2f} "
               f"| {fits['stride_averaged']:.2f} |")
        assert row in across
        assert f"## {analysis['actor_name']}" in report
    validation = _channel(campaign_run["analyses"][0], "z")["validation"]["steps"]["records"][0]
    assert f"| z | steps | 10 | {validation['fit_percent']['raw']:.2f} |" in report
    assert "fell at 0.31 s" in report and "n/c" in report


def test_report_json_holds_each_actors_figures_beside_the_papers(campaign_run):
    """report.json (beside report.md) carries per channel the transfer function and the
    fits as analysed, the decoupling tables, and the paper's figures; the Markdown puts the
    paper's rows and its Table I next to ours."""
    data = json.loads((campaign_run["root"] / "report.json").read_text())
    assert [a["actor_name"] for a in data["actors"]] == [
        a["actor_name"] for a in campaign_run["analyses"]]
    for actor, analysis in zip(data["actors"], campaign_run["analyses"]):
        for nominal, analysed in zip(actor["nominals"], analysis["nominals"]):
            vx = next(c for c in nominal["channels"] if c["channel"] == "vx")
            identified = analysed["channels"][0]["identification"]
            if identified["status"] == "ok":
                assert vx["numerator"] == identified["model"]["numerator"]
                assert vx["fit_percent_lp5"] == identified["fit_percent"]["lowpassed"]
                assert vx["stable"] == identified["structure"]["is_stable"]
            assert nominal["decoupling"] == analysed["decoupling"]["fit_percent"]
            assert len(nominal["decoupling_before_cutoff"]) == 4
    cnn = data["paper"]["policies"][0]
    assert cnn["channels"]["vy"]["fit_percent"] == 55.87
    assert data["paper"]["decoupling"]["fit_percent"][0][3] == 57.98
    report = (campaign_run["root"] / "report.md").read_text()
    assert "| vy | *paper CNN policy* | 55.87 | 83.03 |" in report
    assert "| 57.98 (67.88*) |" in report


def test_the_stage_table_orders_actors_by_training_samples(campaign_run, tmp_path):
    """With training samples on the actors, the report gains the linearity-by-stage table
    (fewest samples first) and its plot; the chirp split is the summary's own windows."""
    later, earlier = (dict(a, training={"samples": n, "algorithm": "dagger", "refit": False,
                                        "iteration": 1, "excitation_share": 0.0})
                      for a, n in zip(campaign_run["analyses"], (900_000, 90_000)))
    report = campaign_report.format_report([later, earlier])
    stages = report.split("## Linearity by training stage")[1].split("\n## ")[0]
    vy_rows = [line for line in stages.splitlines() if line.startswith("| vy |")]
    assert [row.split("|")[4].strip() for row in vy_rows] == ["90,000", "900,000"]
    summary = _channel(earlier, "vy")["chirps"]["summary"]
    frequency = np.array(summary["frequency_hz"])
    fit = np.array(summary["fit_percent_mean"], dtype=float)
    below, above = campaign_report.chirp_fit_split(_channel(earlier, "vy"), 0.6)
    assert below == pytest.approx(np.nanmean(fit[frequency < 0.6]))
    assert above == pytest.approx(np.nanmean(fit[frequency >= 0.6]))
    assert f"| {below:.2f} | {above:.2f} |" in vy_rows[0]
    assert campaign_report.plot_stages([later, earlier], tmp_path / "stages.png").stat().st_size
    assert "Linearity by training stage" not in campaign_report.format_report(
        campaign_run["analyses"])  # no actor carries samples
    # A PPO stage (its samples are fine-tuning samples) follows the DAgger stages.
    ppo = dict(earlier, training=dict(earlier["training"], samples=300_000,
                                      algorithm="PPO (stable-baselines3)"))
    rows = campaign_report.stage_rows([ppo, later, earlier], "project")
    assert [(r["samples"], r["training"]["algorithm"]) for r in rows if r["channel"] == "vy"] \
        == [(90_000, "dagger"), (900_000, "dagger"), (300_000, "PPO (stable-baselines3)")]
    assert campaign_report.plot_stages([ppo, later, earlier], tmp_path / "both.png").stat().st_size


def test_the_training_stages_config_studies_vy_in_five_runs():
    config = campaign.load_config(Path(__file__).parents[2] / "models" / "campaigns"
                                  / "training_stages.yaml")
    tasks = campaign.campaign_tasks("expert", config, np.array(names.WALKING_COMMAND_BOX))
    assert config.channels == ["vy"] and {t.channels for t in tasks} == {(1,)}
    assert sorted(t.kind for t in tasks) == ["chirp"] * 3 + ["identification", "steps"]
