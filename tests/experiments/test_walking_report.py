"""The walking evaluations' record: entries merged by key, the report regenerated from it."""

import json

import numpy as np
import pytest

from drake_cassie import walkers
from drake_cassie.experiments import evaluate_walking, walking_report


def _summary(falls=0, rmse=(0.09, 0.07, 0.01, 0.08)):
    return {"falls": falls, "fall_times": [12.5] * falls, "windows": 300,
            "rmse": np.array(rmse), "real_time_factor": 0.61}


def _entry(seed, **summary):
    return walking_report.evaluation_entry("expert", seed=seed, episodes=20, duration=30.0,
                                           leg_contact=None, summary=_summary(**summary))


def test_entries_merge_by_key_and_the_report_follows(tmp_path):
    record = tmp_path / "walking" / "evaluations.json"
    walking_report.add_evaluation(_entry(0), record)
    walking_report.add_evaluation(_entry(1, falls=2), record)
    entries = walking_report.add_evaluation(_entry(0, rmse=(0.2, 0.07, 0.01, 0.08)), record)
    assert [(e["seed"], e["falls"]) for e in entries] == [(0, 0), (1, 2)]
    assert entries[0]["rmse"]["vx"] == 0.2
    stored = json.loads(record.read_text())
    assert stored["format"] == walking_report.RECORD_FORMAT and len(stored["evaluations"]) == 2
    report = (tmp_path / "walking" / "report.md").read_text().splitlines()
    rows = [line for line in report if line.startswith("| `expert`")]
    assert len(rows) == 2
    assert "| 0.200 |" in rows[0] and rows[0].split("|")[11].strip() == "no"  # vx misses
    assert rows[1].split("|")[6].strip() == "2" and "| current |" in rows[1]


def test_pushes_join_the_episodes_entry_and_older_weights_are_marked(tmp_path):
    record = tmp_path / "evaluations.json"
    walking_report.add_evaluation(_entry(0), record)
    pushes = walking_report.evaluation_entry("expert", seed=0, episodes=20, duration=30.0,
                                             leg_contact=None, summary=None,
                                             pushes={60.0: 10}, push_trials=10)
    entries = walking_report.add_evaluation(pushes, record)
    assert len(entries) == 1 and entries[0]["falls"] == 0
    assert entries[0]["pushes_survived"] == {"60": 10}
    older = dict(_entry(1), actor_sha256="0" * 64)
    walking_report.add_evaluation(older, record)
    report = (tmp_path / "report.md").read_text()
    assert "earlier (00000000)" in report and "60 N 10/10" in report
    gone = dict(_entry(0), actor=f"policy:{tmp_path / 'removed'}", actor_sha256="1" * 64)
    walking_report.add_evaluation(gone, record)
    row = next(line for line in (tmp_path / "report.md").read_text().splitlines()
               if "removed" in line)
    assert "| file removed |" in row


def test_a_record_of_another_format_is_refused(tmp_path):
    record = tmp_path / "evaluations.json"
    record.write_text(json.dumps({"format": "something else", "evaluations": []}))
    with pytest.raises(ValueError, match="not a walking-evaluation record"):
        walking_report.add_evaluation(_entry(0), record)


def test_evaluate_walking_adds_its_figures_to_the_record(tmp_path):
    record = tmp_path / "evaluations.json"
    code = evaluate_walking.main(["--actor", "expert", "--episodes", "1", "--duration", "4",
                                  "--workers", "1", "--results", str(tmp_path / "results"),
                                  "--record", str(record)])
    (entry,) = walking_report.load_evaluations(record)
    assert code == 0 and entry["falls"] == 0 and entry["episodes"] == 1
    assert entry["actor_sha256"] == walkers.walker_sha256("expert")
    assert entry["rmse"]["z"] is not None and entry["rmse"]["z"] < 0.05


def _add_seed(args):
    seed, record = args
    walking_report.add_evaluation(_entry(seed), record)


def test_evaluations_finishing_together_all_land(tmp_path):
    """Evaluations run side by side (seed 0 and 1 in two processes) add their entries one
    at a time, so none overwrites another's."""
    from drake_cassie.parallel import parallel_map
    record = tmp_path / "walking" / "evaluations.json"
    seeds = list(range(6))
    parallel_map(_add_seed, [(seed, record) for seed in seeds], workers=3)
    assert sorted(e["seed"] for e in walking_report.load_evaluations(record)) == seeds


def test_an_evaluation_waits_while_another_holds_the_record(tmp_path):
    """While one process holds the record's lock, another's entry is not written; it lands
    as soon as the lock is released."""
    import threading
    import time

    from drake_cassie.records import exclusive
    record = tmp_path / "walking" / "evaluations.json"
    walking_report.add_evaluation(_entry(0), record)
    with exclusive(record):
        adder = threading.Thread(target=walking_report.add_evaluation,
                                 args=(_entry(1), record))
        adder.start()
        time.sleep(0.5)
        assert [e["seed"] for e in walking_report.load_evaluations(record)] == [0]
    adder.join(timeout=10)
    assert [e["seed"] for e in walking_report.load_evaluations(record)] == [0, 1]
