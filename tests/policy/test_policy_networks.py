"""The paper's two networks: shapes, configuration errors, and the one-sample inference path."""

import numpy as np
import pytest
import torch

from drake_cassie.policy.networks import (NetworkConfig, PolicyNetwork, SingleSampleInference,
                                          encoder_output_length)
from drake_cassie.policy.observation import (PAIR_SIZE, Normalization, ObservationConfig,
                                             ObservationLayoutError)

MLP = (NetworkConfig("mlp"), ObservationConfig())
CNN = (NetworkConfig("cnn"), ObservationConfig(encoder_history_length=66))


def test_mlp_is_two_tanh_layers_of_512():
    """The MLP maps the 217-D observation through 512 and 512 tanh units to 10 targets."""
    network = PolicyNetwork(*MLP)
    shapes = [tuple(p.shape) for p in network.parameters()]
    assert shapes == [(512, 217), (512,), (512, 512), (512,), (10, 512), (10,)]
    assert network(torch.zeros(3, 217)).shape == (3, 10)


def test_cnn_encodes_66_pairs_into_144_features():
    """Two strided Conv1d layers turn (66, 44) history into 16 x 9 features fed to the MLP."""
    network = PolicyNetwork(*CNN)
    assert encoder_output_length(CNN[0], 66) == 9
    assert network.mlp[0].in_features == 217 + 16 * 9
    out = network(torch.zeros(2, 217), torch.zeros(2, 66, PAIR_SIZE))
    assert out.shape == (2, 10)
    with pytest.raises(ObservationLayoutError, match="needs its encoder history"):
        network(torch.zeros(2, 217))


@pytest.mark.parametrize("config, observation, message", [
    (NetworkConfig("rnn"), ObservationConfig(), r"Valid architectures are: \['mlp', 'cnn'\]"),
    (NetworkConfig("mlp"), ObservationConfig(encoder_history_length=66),
     "expected encoder_history_length 0, received 66"),
    (NetworkConfig("cnn"), ObservationConfig(encoder_history_length=8), "longer history"),
], ids=["unknown", "mlp-with-encoder", "short-history"])
def test_inconsistent_network_config_is_rejected(config, observation, message):
    """Unknown architectures and history lengths that do not fit the network are errors."""
    with pytest.raises(ValueError, match=message):
        PolicyNetwork(config, observation)


@pytest.mark.parametrize("shape", [MLP, CNN], ids=["mlp", "cnn"])
def test_single_sample_inference_matches_the_module(shape):
    """The one-sample path gives the module's targets to 1e-5 rad, normalisation included."""
    torch.manual_seed(0)
    network = PolicyNetwork(*shape)
    rng = np.random.default_rng(0)
    normalization = Normalization.default(rng.normal(size=10))
    for table in (normalization.mean, normalization.std):
        for name in table:
            table[name] = table[name] + rng.uniform(0.1, 0.5, size=table[name].shape)
    network.set_normalization(normalization)
    inference = SingleSampleInference(network)
    obs = torch.as_tensor(rng.normal(size=217), dtype=torch.float32)
    history = torch.as_tensor(rng.normal(size=(66, PAIR_SIZE)), dtype=torch.float32)
    with torch.inference_mode():
        expected = network(obs[None], history[None] if network.uses_encoder else None)[0]
        received = inference(obs, history if network.uses_encoder else None)
    torch.testing.assert_close(received, expected, atol=1e-5, rtol=0)
