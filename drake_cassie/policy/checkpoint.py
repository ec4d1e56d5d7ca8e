"""Policy checkpoints: weights (.pt, tensors only) plus a JSON sidecar.

``save_policy(model, "models/policies/walking_mlp")`` writes

* ``walking_mlp.pt`` -- the network's state dict, loaded back with
  ``torch.load(..., weights_only=True)`` (no arbitrary unpickling);
* ``walking_mlp.json`` -- everything else, written once: the observation
  layout (field names, order, sizes, units, element names), normalisation
  statistics, network shape, policy and gait periods, the nominal posture,
  the plant time step and PD gains the policy was trained with, training
  provenance (expert, samples, iteration, seed) and the weights' SHA-256.

``load_policy(path)`` checks the sidecar against the code's layout and the
weights against the sidecar; a missing field, a wrong size, a non-finite
value or a corrupted weights file raises :class:`CheckpointError` naming it.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
from pathlib import Path
from typing import Any

import numpy as np
import torch
from pydrake.multibody.plant import MultibodyPlant

from drake_cassie import names
from drake_cassie.records import write_bytes_atomic, write_torch_atomic
from drake_cassie.policy.networks import NetworkConfig, PolicyNetwork
from drake_cassie.policy.observation import (ACTION_SIZE, Normalization, ObservationConfig,
                                             ObservationLayoutError, check_layout_description,
                                             layout_description, nominal_motor_positions)

CHECKPOINT_FORMAT = "drake_cassie.policy"
CHECKPOINT_FORMAT_VERSION = 1
ENCODER_HISTORY_DURATION = 2.0  # s of (state, action) history the CNN encoder sees (paper)


RATIO_TOLERANCE = 1e-9  # policy ticks per plant step are whole to this


class CheckpointError(ValueError):
    """A policy checkpoint is missing, corrupted, or does not match the code or the plant."""


@dataclasses.dataclass
class PolicySpec:
    """Everything about a policy except its weights.

    Attributes:
      network: network shape.
      observation: gait period and history lengths.
      normalization: per-field statistics of the training data.
      nominal_motor_positions: rad, MOTOR_JOINTS order; pads the action
        history before the first tick.
      policy_period: s between policy ticks (0.03 s: 60 plant steps at 2 kHz).
      plant_time_step: s, plant period the policy runs with: the one it was
        trained with, unless shipped for another (``learning.ship
        --plant-time-step``; ``training['trained_plant_time_step']`` then
        keeps the training one).
      pd_gains: joint-side [kp (N*m/rad), kd (N*m*s/rad)] per motor joint the
        policy was trained with (its actions only mean something through them).
      plant_leg_contact: the legs collided with each other in the plant it was
        trained on (``CassieConfig.leg_contact``); its walkers run on that plant.
      training: provenance (expert, samples, iteration, seed, ...).
    """

    network: NetworkConfig
    observation: ObservationConfig
    normalization: Normalization
    nominal_motor_positions: np.ndarray
    policy_period: float = 0.03
    plant_time_step: float | None = None
    pd_gains: dict[str, list[float]] | None = None
    plant_leg_contact: bool = False
    training: dict[str, Any] = dataclasses.field(default_factory=dict)


@dataclasses.dataclass
class PolicyModel:
    """A policy ready to run: its spec and the torch network (with normalisation buffers)."""

    spec: PolicySpec
    network: PolicyNetwork


def check_plant_time_step(policy_period: float, time_step: float) -> None:
    """Raise CheckpointError unless ``policy_period`` is a whole number of ``time_step``
    (both s, the step positive)."""
    ratio = policy_period / time_step
    if abs(ratio - round(ratio)) > RATIO_TOLERANCE * max(1.0, ratio) or round(ratio) < 1:
        raise CheckpointError(
            f"policy_period {policy_period} s is not a whole number of plant "
            f"time steps ({time_step} s); ratio {ratio}")


def plant_pd_gains(plant: MultibodyPlant) -> dict[str, list[float]]:
    """[kp, kd] of each motor's joint PD, keyed by MOTOR_JOINTS name."""
    gains = {}
    for joint, actuator in zip(names.MOTOR_JOINTS, names.ACTUATORS):
        pd = plant.GetJointActuatorByName(actuator).get_controller_gains()
        gains[joint] = [float(pd.p), float(pd.d)]
    return gains


def spec_for_plant(plant: MultibodyPlant, architecture: str = "mlp", *,
                   policy_period: float = 0.03, gait_period: float = 0.8,
                   network: NetworkConfig | None = None,
                   observation: ObservationConfig | None = None,
                   command_slew_limits=None,
                   heading_error_limit: float | None = None,
                   tracking_integrals=None, leg_contact: bool = False) -> PolicySpec:
    """A spec for a new policy of ``plant``: default normalisation, the plant's gains and posture;
    ``leg_contact`` is the plant's ``CassieConfig.leg_contact``.

    The CNN architecture sees ENCODER_HISTORY_DURATION = 2 s of history
    (floor(2 s / policy_period) pairs: 66 at 0.03 s, as in the paper); the
    MLP none beyond its 4 pairs.
    """
    network = network or NetworkConfig(architecture=architecture)
    if observation is None:
        encoder = (int(ENCODER_HISTORY_DURATION / policy_period + 1e-9)
                   if network.architecture == "cnn" else 0)
        observation = ObservationConfig(
            gait_period=gait_period, encoder_history_length=encoder,
            command_slew_limits=None if command_slew_limits is None else list(command_slew_limits),
            heading_error_limit=heading_error_limit,
            tracking_integrals=None if tracking_integrals is None else list(tracking_integrals))
    nominal = nominal_motor_positions(plant)
    return PolicySpec(network=network, observation=observation,
                      normalization=Normalization.default(nominal),
                      nominal_motor_positions=nominal, policy_period=policy_period,
                      plant_time_step=plant.time_step(), pd_gains=plant_pd_gains(plant),
                      plant_leg_contact=leg_contact)


def make_policy(spec: PolicySpec, *, seed: int | None = None) -> PolicyModel:
    """A policy with freshly initialised weights (``seed`` fixes them)."""
    nominal = np.asarray(spec.nominal_motor_positions, dtype=float)
    if nominal.shape != (ACTION_SIZE,) or not np.all(np.isfinite(nominal)):
        raise CheckpointError(f"nominal_motor_positions: expected {ACTION_SIZE} finite values, "
                              f"received {nominal}")
    if not (np.isfinite(spec.policy_period) and spec.policy_period > 0):
        raise CheckpointError(f"policy_period must be a positive number of seconds; "
                              f"got {spec.policy_period}")
    if seed is not None:
        torch.manual_seed(seed)
    network = PolicyNetwork(spec.network, spec.observation)
    network.set_normalization(spec.normalization)
    network.eval()
    return PolicyModel(spec, network)


def checkpoint_stem(path: str | os.PathLike) -> Path:
    """The checkpoint ``<stem>`` that ``<stem>``, ``<stem>.pt`` and ``<stem>.json`` name."""
    path = Path(path)
    return path.with_suffix("") if path.suffix in (".pt", ".json") else path


def _paths(path: str | os.PathLike) -> tuple[Path, Path]:
    stem = checkpoint_stem(path)
    return stem.with_name(stem.name + ".pt"), stem.with_name(stem.name + ".json")


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


WEIGHT_DTYPES = {"float32": torch.float32, "float16": torch.float16}


def save_policy(model: PolicyModel, path: str | os.PathLike, *,
                weights_dtype: str = "float32") -> Path:
    """Write ``<path>.pt`` and ``<path>.json`` (atomically); returns the sidecar's path.

    ``weights_dtype`` "float16" stores the weights rounded to half precision
    (half the file; for training-stage checkpoints kept for study): the
    policy loaded back is the rounded one, run in float32.
    """
    if weights_dtype not in WEIGHT_DTYPES:
        raise CheckpointError(f"weights_dtype {weights_dtype!r} is not one of "
                              f"{list(WEIGHT_DTYPES)}")
    weights_path, sidecar_path = _paths(path)
    weights_path.parent.mkdir(parents=True, exist_ok=True)
    spec = model.spec
    state = {k: v.detach().cpu().clone() for k, v in model.network.state_dict().items()}
    for name, tensor in state.items():
        if not torch.all(torch.isfinite(tensor)):
            raise CheckpointError(f"refusing to save: weight '{name}' is not finite")
    state = {k: v.to(WEIGHT_DTYPES[weights_dtype]) for k, v in state.items()}
    write_torch_atomic(weights_path, state)
    sidecar = {
        "format": CHECKPOINT_FORMAT,
        "format_version": CHECKPOINT_FORMAT_VERSION,
        "weights": {"file": weights_path.name, "sha256": _sha256(weights_path),
                    "dtype": weights_dtype,
                    "tensors": {k: list(v.shape) for k, v in state.items()}},
        "network": dataclasses.asdict(spec.network),
        "policy_period": spec.policy_period,
        "observation": layout_description(spec.observation),
        "normalization": spec.normalization.to_dict(),
        "nominal_motor_positions": np.asarray(spec.nominal_motor_positions, float).tolist(),
        "plant": {"time_step": spec.plant_time_step, "pd_gains": spec.pd_gains,
                  "leg_contact": spec.plant_leg_contact},
        "training": spec.training,
    }
    try:
        text = json.dumps(sidecar, indent=1, allow_nan=False)
    except ValueError as error:
        raise CheckpointError(f"refusing to save a non-finite value in the sidecar: {error}")
    write_bytes_atomic(sidecar_path, text.encode())
    return sidecar_path


def _get(data: dict, dotted: str, sidecar: Path, kind: type | tuple[type, ...]):
    value: Any = data
    for part in dotted.split("."):
        if not isinstance(value, dict) or part not in value:
            raise CheckpointError(f"checkpoint sidecar {sidecar} is missing field '{dotted}'")
        value = value[part]
    if not isinstance(value, kind):
        raise CheckpointError(f"checkpoint sidecar {sidecar}: field '{dotted}' should be "
                              f"{kind}, received {type(value).__name__} {value!r}")
    return value


def _read_sidecar(sidecar_path: Path) -> dict:
    if not sidecar_path.is_file():
        raise CheckpointError(f"checkpoint sidecar {sidecar_path} does not exist")
    try:
        data = json.loads(sidecar_path.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as error:
        raise CheckpointError(f"checkpoint sidecar {sidecar_path} is not valid JSON: {error}")
    if not isinstance(data, dict):
        raise CheckpointError(f"checkpoint sidecar {sidecar_path} should hold a JSON object")
    fmt = data.get("format"), data.get("format_version")
    if fmt != (CHECKPOINT_FORMAT, CHECKPOINT_FORMAT_VERSION):
        raise CheckpointError(
            f"checkpoint sidecar {sidecar_path}: expected format "
            f"{(CHECKPOINT_FORMAT, CHECKPOINT_FORMAT_VERSION)}, received {fmt}")
    return data


def read_spec(path: str | os.PathLike) -> PolicySpec:
    """The checked spec of a checkpoint (its sidecar), without loading weights."""
    _, sidecar_path = _paths(path)
    data = _read_sidecar(sidecar_path)
    number = (int, float)
    net = _get(data, "network", sidecar_path, dict)
    try:
        network = NetworkConfig(**net)
    except TypeError as error:
        raise CheckpointError(f"checkpoint sidecar {sidecar_path}: bad 'network' entry: {error}")
    observation = ObservationConfig(
        gait_period=float(_get(data, "observation.gait_period", sidecar_path, number)),
        history_length=_get(data, "observation.history_length", sidecar_path, int),
        encoder_history_length=_get(data, "observation.encoder_history_length",
                                    sidecar_path, int),
        # Absent in checkpoints written before command shaping: the raw command.
        command_slew_limits=data["observation"].get("command_slew_limits"),
        heading_error_limit=data["observation"].get("heading_error_limit"),
        # Absent in checkpoints written before the tracking-integral field.
        tracking_integrals=data["observation"].get("tracking_integrals"))
    try:
        observation.validate()
        network.validate(observation)
        check_layout_description(_get(data, "observation", sidecar_path, dict), observation)
        normalization = Normalization.from_dict(
            _get(data, "normalization", sidecar_path, dict))
    except (ObservationLayoutError, ValueError, TypeError) as error:
        raise CheckpointError(f"checkpoint sidecar {sidecar_path}: {error}") from error
    nominal = np.asarray(_get(data, "nominal_motor_positions", sidecar_path, list), dtype=float)
    if nominal.shape != (ACTION_SIZE,) or not np.all(np.isfinite(nominal)):
        raise CheckpointError(f"checkpoint sidecar {sidecar_path}: 'nominal_motor_positions' "
                              f"should be {ACTION_SIZE} finite values, received {nominal}")
    period = float(_get(data, "policy_period", sidecar_path, number))
    if not (np.isfinite(period) and period > 0):
        raise CheckpointError(f"checkpoint sidecar {sidecar_path}: 'policy_period' must be "
                              f"positive, received {period}")
    plant = _get(data, "plant", sidecar_path, dict)
    pd_gains = plant.get("pd_gains")
    if pd_gains is not None:
        if not isinstance(pd_gains, dict) or set(pd_gains) != set(names.MOTOR_JOINTS):
            raise CheckpointError(f"checkpoint sidecar {sidecar_path}: 'plant.pd_gains' should "
                                  f"name every motor joint {list(names.MOTOR_JOINTS)}")
        for joint, gains in pd_gains.items():
            if (not isinstance(gains, list) or len(gains) != 2
                    or not np.all(np.isfinite(np.asarray(gains, dtype=float)))):
                raise CheckpointError(f"checkpoint sidecar {sidecar_path}: 'plant.pd_gains."
                                      f"{joint}' should be finite [kp, kd], received {gains}")
    # Absent in checkpoints written before leg-leg contact: the plant had none.
    leg_contact = plant.get("leg_contact", False)
    if not isinstance(leg_contact, bool):
        raise CheckpointError(f"checkpoint sidecar {sidecar_path}: 'plant.leg_contact' should "
                              f"be true or false, received {leg_contact!r}")
    return PolicySpec(network=network, observation=observation, normalization=normalization,
                      nominal_motor_positions=nominal, policy_period=period,
                      plant_time_step=plant.get("time_step"), pd_gains=pd_gains,
                      plant_leg_contact=leg_contact, training=data.get("training", {}))


def load_policy(path: str | os.PathLike) -> PolicyModel:
    """Load and check a checkpoint (``<stem>``, ``<stem>.pt`` or ``<stem>.json``)."""
    weights_path, sidecar_path = _paths(path)
    spec = read_spec(sidecar_path)
    data = _read_sidecar(sidecar_path)
    expected_sha = _get(data, "weights.sha256", sidecar_path, str)
    if not weights_path.is_file():
        raise CheckpointError(f"checkpoint weights {weights_path} do not exist")
    received_sha = _sha256(weights_path)
    if received_sha != expected_sha:
        raise CheckpointError(
            f"checkpoint weights {weights_path} are corrupted or were replaced: expected "
            f"SHA-256 {expected_sha[:16]}..., received {received_sha[:16]}...")
    try:
        state = torch.load(weights_path, map_location="cpu", weights_only=True)
    except Exception as error:  # torch raises several types for bad files
        raise CheckpointError(f"checkpoint weights {weights_path} cannot be read "
                              f"(weights_only=True): {error}") from error
    model = make_policy(spec)
    check_state_dict(state, model.network, source=str(weights_path))
    model.network.load_state_dict(state)
    model.network.eval()
    return model


def check_state_dict(state: Any, network: PolicyNetwork, *, source: str) -> None:
    """Raise CheckpointError naming a missing, unexpected, mis-shaped or non-finite tensor."""
    if not isinstance(state, dict):
        raise CheckpointError(f"{source}: expected a dict of tensors, "
                              f"received {type(state).__name__}")
    expected = network.state_dict()
    missing = [k for k in expected if k not in state]
    unexpected = [k for k in state if k not in expected]
    if missing or unexpected:
        raise CheckpointError(f"{source}: tensors do not match the "
                              f"{network.config.architecture} network: missing {missing}, "
                              f"unexpected {unexpected}")
    for name, tensor in state.items():
        if not isinstance(tensor, torch.Tensor):
            raise CheckpointError(f"{source}: '{name}' should be a tensor, "
                                  f"received {type(tensor).__name__}")
        if tuple(tensor.shape) != tuple(expected[name].shape):
            raise CheckpointError(f"{source}: tensor '{name}' has shape {tuple(tensor.shape)}; "
                                  f"expected {tuple(expected[name].shape)}")
        if not torch.all(torch.isfinite(tensor)):
            raise CheckpointError(f"{source}: tensor '{name}' has non-finite values")
