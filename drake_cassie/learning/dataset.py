"""The aggregated DAgger dataset and the network's training batches.

The dataset keeps what rollouts logged -- raw plant states, tick times,
commands, applied and expert targets -- per tick, tagged by iteration and
rollout. Observations are rebuilt from those with the policy's own
feature code (:mod:`drake_cassie.policy.observation`), so the dataset
outlives changes of the observation layout (the shaped command of a policy
with command slew limits is recomputed from the raw commands).
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import torch

from drake_cassie.control.command_shaping import slew_limited_commands
from drake_cassie.learning.rollout import RolloutData
from drake_cassie.policy.checkpoint import PolicySpec
from drake_cassie.records import write_npz_atomic
from drake_cassie.policy.observation import (HEADING_SPEED_INDEX, Normalization,
                                             StateFeatureExtractor, flat_observation, gait_clock,
                                             gather_history, reference_headings,
                                             tracking_integrals, wrap_angle)

ARRAYS = ("times", "plant_states", "commands", "applied_targets", "expert_targets")


@dataclasses.dataclass
class RolloutSummary:
    iteration: int
    index: int
    driver: str
    samples: int
    fell_at: float | None
    fall_reason: str | None
    wall_time: float


class Dataset:
    """Ticks of many rollouts, concatenated in the order they were added."""

    def __init__(self):
        self._chunks: list[dict[str, np.ndarray]] = []
        self.rollouts: list[RolloutSummary] = []
        self._cache: dict[str, np.ndarray] | None = None

    def add(self, rollout: RolloutData) -> None:
        if rollout.num_samples == 0:
            return
        self._chunks.append({k: np.asarray(getattr(rollout, k)) for k in ARRAYS})
        self.rollouts.append(RolloutSummary(rollout.iteration, rollout.index, rollout.driver,
                                            rollout.num_samples, rollout.fell_at,
                                            rollout.fall_reason, rollout.wall_time))
        self._cache = None

    @property
    def num_samples(self) -> int:
        return sum(r.samples for r in self.rollouts)

    def arrays(self) -> dict[str, np.ndarray]:
        """Concatenated arrays, plus ``iteration``, ``rollout`` and ``rollout_start`` per sample."""
        if self._cache is None:
            if not self._chunks:
                raise ValueError("the dataset is empty")
            out = {k: np.concatenate([c[k] for c in self._chunks]) for k in ARRAYS}
            lengths = np.array([r.samples for r in self.rollouts])
            starts = np.concatenate([[0], np.cumsum(lengths)[:-1]])
            out["rollout"] = np.repeat(np.arange(len(lengths)), lengths)
            out["rollout_start"] = np.repeat(starts, lengths)
            out["iteration"] = np.repeat([r.iteration for r in self.rollouts], lengths)
            self._cache = out
        return self._cache

    def keep_iterations_before(self, iteration: int) -> "Dataset":
        """A dataset of the rollouts of iterations < ``iteration``."""
        kept = Dataset()
        for chunk, summary in zip(self._chunks, self.rollouts):
            if summary.iteration < iteration:
                kept._chunks.append(chunk)
                kept.rollouts.append(summary)
        return kept

    def extend(self, other: "Dataset", iteration: int) -> None:
        """Append ``other``'s rollouts, tagged as rollouts of ``iteration`` of this run."""
        for chunk, summary in zip(other._chunks, other.rollouts):
            self._chunks.append(chunk)
            self.rollouts.append(dataclasses.replace(summary, iteration=iteration))
        self._cache = None

    def select_rollouts(self, indices) -> "Dataset":
        """A dataset of the rollouts at positions ``indices`` (in the order added)."""
        kept = Dataset()
        for i in sorted(set(int(i) for i in indices)):
            kept._chunks.append(self._chunks[i])
            kept.rollouts.append(self.rollouts[i])
        return kept

    def mapped(self, transform) -> "Dataset":
        """The same rollouts (tags kept), each one's arrays replaced by ``transform(arrays)``."""
        out = Dataset()
        for chunk, summary in zip(self._chunks, self.rollouts):
            new = {k: np.asarray(v) for k, v in transform(dict(chunk)).items()}
            if set(new) != set(ARRAYS) or any(len(new[k]) != summary.samples for k in ARRAYS):
                raise ValueError(f"rollout {summary.iteration}/{summary.index}: a transform "
                                 f"must return {ARRAYS}, {summary.samples} ticks each")
            out._chunks.append(new)
            out.rollouts.append(summary)
        return out

    def joined(self, other: "Dataset") -> "Dataset":
        """A dataset of this one's rollouts followed by ``other``'s (tags kept)."""
        out = Dataset()
        for source in (self, other):
            out._chunks.extend(source._chunks)
            out.rollouts.extend(source.rollouts)
        return out

    def rollout_arrays(self) -> list[dict[str, np.ndarray]]:
        """Each rollout's arrays (keys ``ARRAYS``), in the order added."""
        return [dict(c) for c in self._chunks]

    def with_expert_targets(self, labels: list[np.ndarray]) -> "Dataset":
        """The same rollouts with new labels (one (K, 10) array per rollout, in order)."""
        if len(labels) != len(self._chunks):
            raise ValueError(f"{len(labels)} label arrays for {len(self._chunks)} rollouts")
        out = Dataset()
        for chunk, summary, new in zip(self._chunks, self.rollouts, labels):
            new = np.asarray(new, dtype=float)
            if new.shape != chunk["expert_targets"].shape:
                raise ValueError(f"rollout {summary.iteration}/{summary.index}: labels of shape "
                                 f"{new.shape}; expected {chunk['expert_targets'].shape}")
            out._chunks.append(dict(chunk, expert_targets=new))
            out.rollouts.append(summary)
        return out

    def save(self, path: Path) -> None:
        """Write atomically (a temporary file renamed over ``path``)."""
        arrays = {f"{k}_{i}": c[k] for i, c in enumerate(self._chunks) for k in ARRAYS}
        summaries = json.dumps([dataclasses.asdict(r) for r in self.rollouts])
        write_npz_atomic(path, dict(rollouts=np.array(summaries), **arrays))

    @classmethod
    def load(cls, path: Path) -> "Dataset":
        dataset = cls()
        with np.load(path, allow_pickle=False) as data:
            summaries = json.loads(str(data["rollouts"]))
            for i, summary in enumerate(summaries):
                dataset._chunks.append({k: data[f"{k}_{i}"] for k in ARRAYS})
                dataset.rollouts.append(RolloutSummary(**summary))
        return dataset


class TrainingArrays:
    """Observations (rebuilt from a dataset) and labels, served as torch batches."""

    def __init__(self, dataset: Dataset, features: StateFeatureExtractor, spec: PolicySpec):
        data = dataset.arrays()
        self._spec = spec
        self.states = features(data["plant_states"])
        self.commands = data["commands"]
        limits = spec.observation.command_slew_limits
        if limits is not None:  # what the policy observes: the command the expert tracked
            self.commands = slew_limited_commands(
                self.commands, data["rollout_start"], features.pelvis_height(data["plant_states"]),
                limits, spec.policy_period)
        yaw = features.yaw(data["plant_states"])
        psi = reference_headings(yaw, self.commands[:, 3], data["rollout_start"],
                                 spec.policy_period, spec.observation.heading_error_limit)
        self.heading_errors = wrap_angle(yaw - psi)[:, None]
        self.tracking_integrals = None
        if spec.observation.tracking_integrals is not None:
            self.tracking_integrals = tracking_integrals(
                self.commands, self.states[:, HEADING_SPEED_INDEX],
                features.yaw_rate(data["plant_states"]), data["rollout_start"],
                spec.policy_period, spec.observation.tracking_integrals)
        self.clocks = gait_clock(data["times"], spec.observation.gait_period)
        self.applied = data["applied_targets"]
        self.labels = data["expert_targets"]
        self.rollout_start = data["rollout_start"]
        self.num_samples = len(self.labels)

    def fit_normalization(self) -> Normalization:
        """Statistics of these samples (actions: the expert's targets)."""
        return Normalization.fit(self.commands, self.heading_errors, self.clocks, self.states,
                                 self.labels, self.tracking_integrals)

    def observations(self, indices: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
        """Raw flat observations (B, obs) and encoder histories (B, L, 44) or None."""
        obs_config = self._spec.observation
        history = gather_history(self.states, self.applied, self.rollout_start, indices,
                                 max(obs_config.buffer_length, 1),
                                 np.asarray(self._spec.nominal_motor_positions))
        observation = flat_observation(self.commands[indices], self.heading_errors[indices],
                                       self.clocks[indices], self.states[indices], history,
                                       obs_config.history_length,
                                       None if self.tracking_integrals is None else
                                       self.tracking_integrals[indices])
        encoder = (history[:, :obs_config.encoder_history_length]
                   if obs_config.encoder_history_length > 0 else None)
        return observation, encoder

    def batch(self, indices: np.ndarray):
        """Torch tensors (observation, encoder history or None, expert targets) for ``indices``."""
        observation, encoder = self.observations(indices)
        as_tensor = lambda a: torch.from_numpy(np.ascontiguousarray(a, dtype=np.float32))
        return (as_tensor(observation), None if encoder is None else as_tensor(encoder),
                as_tensor(self.labels[indices]))
