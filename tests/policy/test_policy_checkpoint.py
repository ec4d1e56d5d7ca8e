"""Policy checkpoints: exact round trip, and clear errors for corrupted or mismatched files."""

import json

import numpy as np
import pytest
import torch
from pydrake.systems.framework import DiagramBuilder

from drake_cassie.policy.checkpoint import (CheckpointError, load_policy, make_policy,
                                            read_spec, save_policy, spec_for_plant)
from drake_cassie.policy.networks import NetworkConfig
from drake_cassie.policy.observation import PAIR_SIZE
from drake_cassie.robot.cassie_plant import AddCassie

TINY = dict(hidden_sizes=[16, 16], encoder_channels=[4, 4])


@pytest.fixture(scope="module")
def plant():
    return AddCassie(DiagramBuilder()).plant


def _tiny_policy(plant, architecture="mlp", seed=0):
    spec = spec_for_plant(plant, architecture,
                          network=NetworkConfig(architecture=architecture, **TINY))
    return make_policy(spec, seed=seed)


def _saved(plant, tmp_path, architecture="mlp"):
    model = _tiny_policy(plant, architecture)
    return model, save_policy(model, tmp_path / "policy")


def _edit_sidecar(path, edit):
    data = json.loads(path.read_text())
    edit(data)
    path.write_text(json.dumps(data))


@pytest.mark.parametrize("architecture", ["mlp", "cnn"])
def test_loaded_policy_matches_the_in_memory_network(plant, tmp_path, architecture):
    """Saved then loaded (weights_only), the network gives the same targets to 1e-5 rad."""
    model, sidecar = _saved(plant, tmp_path, architecture)
    loaded = load_policy(sidecar)
    rng = np.random.default_rng(0)
    n_obs = model.spec.observation.observation_size
    obs = torch.as_tensor(rng.normal(size=(8, n_obs)), dtype=torch.float32)
    history = None
    if architecture == "cnn":
        assert model.spec.observation.encoder_history_length == 66
        history = torch.as_tensor(rng.normal(size=(8, 66, PAIR_SIZE)), dtype=torch.float32)
    with torch.no_grad():
        expected, received = model.network(obs, history), loaded.network(obs, history)
    torch.testing.assert_close(received, expected, atol=1e-5, rtol=0)
    assert loaded.spec.pd_gains == model.spec.pd_gains
    np.testing.assert_array_equal(loaded.spec.nominal_motor_positions,
                                  model.spec.nominal_motor_positions)


def test_sidecar_describes_fields_units_and_statistics(plant, tmp_path):
    """The JSON sidecar lists each field with its size, units, elements and normalisation."""
    _, sidecar = _saved(plant, tmp_path)
    data = json.loads(sidecar.read_text())
    fields = {f["name"]: f for f in data["observation"]["fields"]}
    assert fields["motor_velocities"]["units"] == "rad/s"
    assert fields["motor_velocities"]["size"] == 10
    assert data["observation"]["observation_size"] == 217
    assert len(data["normalization"]["std"]["pelvis_velocity_in_heading"]) == 3
    assert data["policy_period"] == 0.03 and data["observation"]["gait_period"] == 0.8


def test_corrupted_weights_are_rejected(plant, tmp_path):
    """Flipping bytes of the .pt file fails the SHA-256 check with a message saying so."""
    _, sidecar = _saved(plant, tmp_path)
    weights = sidecar.with_suffix(".pt")
    data = bytearray(weights.read_bytes())
    data[len(data) // 2] ^= 0xFF
    weights.write_bytes(bytes(data))
    with pytest.raises(CheckpointError, match="corrupted or were replaced"):
        load_policy(sidecar)


@pytest.mark.parametrize("edit, message", [
    (lambda d: d["observation"].pop("gait_period"), "missing field 'observation.gait_period'"),
    (lambda d: d.pop("policy_period"), "missing field 'policy_period'"),
    (lambda d: d["normalization"]["std"].__setitem__("command", [1.0, 1.0]),
     "std of 'command': expected size 4, received shape \\(2,\\)"),
    (lambda d: d["normalization"]["mean"]["motor_positions"].__setitem__(0, float("nan")),
     "mean of 'motor_positions' is not finite"),
    (lambda d: d["observation"]["fields"][3].update(units="deg"),
     "'pelvis_orientation_in_heading': expected units '-', received 'deg'"),
    (lambda d: d["nominal_motor_positions"].pop(), "'nominal_motor_positions' should be 10"),
    (lambda d: d["observation"].update(history_length=3), "'history': expected size 132"),
    (lambda d: d["plant"].update(leg_contact="yes"), "'plant.leg_contact' should be true or"),
], ids=["missing-gait-period", "missing-policy-period", "wrong-size", "non-finite",
        "units", "nominal", "history-length", "leg-contact"])
def test_mismatched_sidecar_names_the_field(plant, tmp_path, edit, message):
    """A missing field, a wrong size or a non-finite value in the sidecar is named in the error."""
    _, sidecar = _saved(plant, tmp_path)
    _edit_sidecar(sidecar, edit)
    with pytest.raises(CheckpointError, match=message):
        read_spec(sidecar)


def _replace_weights(sidecar, state):
    import hashlib
    weights = sidecar.with_suffix(".pt")
    torch.save(state, weights)
    _edit_sidecar(sidecar, lambda d: d["weights"].update(
        sha256=hashlib.sha256(weights.read_bytes()).hexdigest()))


def test_wrong_tensor_shape_is_named(plant, tmp_path):
    """Weights of another width (hash updated) fail with the tensor's name and both shapes."""
    model, sidecar = _saved(plant, tmp_path)
    state = model.network.state_dict()
    state["mlp.2.weight"] = torch.zeros(16, 15)
    _replace_weights(sidecar, state)
    with pytest.raises(CheckpointError, match=r"'mlp.2.weight' has shape \(16, 15\); "
                                              r"expected \(16, 16\)"):
        load_policy(sidecar)


def test_non_finite_weight_is_named(plant, tmp_path):
    """A NaN in the weights fails loading with the tensor named."""
    model, sidecar = _saved(plant, tmp_path)
    state = {k: v.clone() for k, v in model.network.state_dict().items()}
    state["mlp.0.bias"][3] = float("inf")
    _replace_weights(sidecar, state)
    with pytest.raises(CheckpointError, match="'mlp.0.bias' has non-finite values"):
        load_policy(sidecar)


def test_weights_of_another_architecture_are_rejected(plant, tmp_path):
    """CNN weights behind an MLP sidecar fail with the unexpected encoder tensors listed."""
    _, sidecar = _saved(plant, tmp_path)
    _replace_weights(sidecar, _tiny_policy(plant, "cnn").network.state_dict())
    with pytest.raises(CheckpointError, match="unexpected \\['encoder.0.weight'"):
        load_policy(sidecar)


class _NotATensor:
    pass


def test_pickled_objects_are_never_loaded(plant, tmp_path):
    """A weights file holding an arbitrary Python object is refused (weights_only=True)."""
    model, sidecar = _saved(plant, tmp_path)
    state = dict(model.network.state_dict())
    state["payload"] = _NotATensor()
    _replace_weights(sidecar, state)
    with pytest.raises(CheckpointError, match="cannot be read \\(weights_only=True\\)"):
        load_policy(sidecar)


def test_missing_files_are_reported(tmp_path):
    """A checkpoint path without files says which file does not exist."""
    with pytest.raises(CheckpointError, match="nowhere.json does not exist"):
        load_policy(tmp_path / "nowhere")


def test_half_precision_checkpoint_is_the_rounded_network(plant, tmp_path):
    """float16 storage: half the file; the loaded network is the original with its weights
    rounded to half precision, run in float32."""
    model = _tiny_policy(plant)
    full = save_policy(model, tmp_path / "full")
    half = save_policy(model, tmp_path / "half", weights_dtype="float16")
    assert json.loads(half.read_text())["weights"]["dtype"] == "float16"
    size = {p: p.with_suffix(".pt").stat().st_size for p in (full, half)}
    assert size[half] < 0.75 * size[full]
    loaded = load_policy(half)
    for name, value in loaded.network.state_dict().items():
        assert value.dtype == torch.float32
        original = model.network.state_dict()[name]
        torch.testing.assert_close(value, original.half().float(), atol=0, rtol=0)
    with pytest.raises(CheckpointError, match="weights_dtype 'int8' is not one of"):
        save_policy(model, tmp_path / "bad", weights_dtype="int8")


def test_the_training_plant_s_leg_contact_travels_with_the_checkpoint(plant, tmp_path):
    """A policy trained with leg-leg contact walks on that plant; a sidecar written before
    the field existed means a plant without it."""
    from drake_cassie.walkers import make_actor_factory
    model = _tiny_policy(plant)
    model.spec.plant_leg_contact = True
    sidecar = save_policy(model, tmp_path / "legs")
    assert read_spec(sidecar).plant_leg_contact is True
    assert make_actor_factory(f"policy:{tmp_path / 'legs'}")[1].leg_contact is True
    _edit_sidecar(sidecar, lambda d: d["plant"].pop("leg_contact"))
    assert read_spec(sidecar).plant_leg_contact is False
    assert make_actor_factory(f"policy:{tmp_path / 'legs'}")[1].leg_contact is False
