"""The policy networks of the paper: an MLP, and the MLP with a CNN history encoder.

* ``mlp``: flat observation -> 512 tanh -> 512 tanh -> 10 (Li et al. 2021).
* ``cnn``: the same MLP whose input is the flat observation concatenated
  with a 1-D CNN encoding of the long history (66 pairs, 2 s at 33 Hz):
  Conv1d(44 -> 32, kernel 6, stride 3) -> tanh -> Conv1d(32 -> 16, kernel 4,
  stride 2) -> tanh -> flatten (16 x 9 = 144 features).

Both take raw (SI-unit) inputs and return raw motor position targets (rad):
the normalisation statistics are buffers of the module (not part of its
state dict; a checkpoint keeps them in its JSON sidecar), applied in
:meth:`PolicyNetwork.forward`. Training works in normalised units with
:meth:`PolicyNetwork.forward_normalized`.
"""



import dataclasses

import numpy as np
import torch
from torch import nn
from torch.nn import functional as F

from drake_cassie.policy.observation import (ACTION_SIZE, PAIR_SIZE, Normalization,
                                             ObservationConfig, ObservationLayoutError)

ARCHITECTURES = ("mlp", "cnn")


@dataclasses.dataclass
class NetworkConfig:
    """Network shape.

    Attributes:
      architecture: "mlp" or "cnn".
      hidden_sizes: widths of the tanh hidden layers of the MLP.
      encoder_channels: output channels of the two Conv1d layers (cnn only).
      encoder_kernel_sizes: kernel sizes of the two Conv1d layers (ticks).
      encoder_strides: strides of the two Conv1d layers (ticks).
    """

    architecture: str = "mlp"
    hidden_sizes: list[int] = dataclasses.field(default_factory=lambda: [512, 512])
    encoder_channels: list[int] = dataclasses.field(default_factory=lambda: [32, 16])
    encoder_kernel_sizes: list[int] = dataclasses.field(default_factory=lambda: [6, 4])
    encoder_strides: list[int] = dataclasses.field(default_factory=lambda: [3, 2])

    def validate(self, observation: ObservationConfig) -> None:
        if self.architecture not in ARCHITECTURES:
            raise ValueError(f"Unknown architecture '{self.architecture}'. "
                             f"Valid architectures are: {list(ARCHITECTURES)}")
        if not self.hidden_sizes or min(self.hidden_sizes) < 1:
            raise ValueError(f"hidden_sizes must be positive widths; got {self.hidden_sizes}")
        if self.architecture == "cnn":
            for name in ("encoder_channels", "encoder_kernel_sizes", "encoder_strides"):
                if len(getattr(self, name)) != 2:
                    raise ValueError(f"{name} needs 2 entries (a 2-layer CNN); "
                                     f"got {getattr(self, name)}")
            if encoder_output_length(self, observation.encoder_history_length) < 1:
                raise ObservationLayoutError(
                    f"the CNN encoder needs a longer history than "
                    f"encoder_history_length={observation.encoder_history_length}")
        elif observation.encoder_history_length != 0:
            raise ObservationLayoutError(
                f"the mlp architecture has no encoder; expected encoder_history_length 0, "
                f"received {observation.encoder_history_length}")


def encoder_output_length(config: NetworkConfig, history_length: int) -> int:
    """Time steps left after the two strided convolutions."""
    length = history_length
    for kernel, stride in zip(config.encoder_kernel_sizes, config.encoder_strides):
        length = (length - kernel) // stride + 1
    return length


class PolicyNetwork(nn.Module):
    """observation (N, obs) [, encoder history (N, L, 44)] -> motor position targets (N, 10)."""

    def __init__(self, config: NetworkConfig, observation: ObservationConfig):
        super().__init__()
        config.validate(observation)
        observation.validate()
        self.config = config
        self.observation_config = observation
        input_size = observation.observation_size
        self.encoder = None
        if config.architecture == "cnn":
            (c1, c2), (k1, k2) = config.encoder_channels, config.encoder_kernel_sizes
            s1, s2 = config.encoder_strides
            self.encoder = nn.Sequential(
                nn.Conv1d(PAIR_SIZE, c1, kernel_size=k1, stride=s1), nn.Tanh(),
                nn.Conv1d(c1, c2, kernel_size=k2, stride=s2), nn.Tanh(),
                nn.Flatten())
            input_size += c2 * encoder_output_length(config, observation.encoder_history_length)
        layers: list[nn.Module] = []
        for width in config.hidden_sizes:
            layers += [nn.Linear(input_size, width), nn.Tanh()]
            input_size = width
        layers.append(nn.Linear(input_size, ACTION_SIZE))
        self.mlp = nn.Sequential(*layers)
        self._linears = [m for m in self.mlp if isinstance(m, nn.Linear)]
        self._convolutions = ([] if self.encoder is None else
                              [m for m in self.encoder if isinstance(m, nn.Conv1d)])
        n_obs = observation.observation_size
        for name, size in (("observation_mean", n_obs), ("observation_std", n_obs),
                           ("pair_mean", PAIR_SIZE), ("pair_std", PAIR_SIZE),
                           ("action_mean", ACTION_SIZE), ("action_std", ACTION_SIZE)):
            self.register_buffer(name, torch.zeros(size), persistent=False)
        self.observation_std.fill_(1.0)
        self.pair_std.fill_(1.0)
        self.action_std.fill_(1.0)

    @property
    def uses_encoder(self) -> bool:
        return self.encoder is not None

    def set_normalization(self, normalization: Normalization) -> None:
        """Copy the statistics into the module's buffers."""
        normalization.check()
        mean, std = normalization.observation_arrays(self.observation_config.history_length,
                                                     self.observation_config.tick_fields)
        pair_mean, pair_std = normalization.pair_arrays()
        with torch.no_grad():
            for buffer, value in ((self.observation_mean, mean), (self.observation_std, std),
                                  (self.pair_mean, pair_mean), (self.pair_std, pair_std),
                                  (self.action_mean, normalization.mean["motor_position_targets"]),
                                  (self.action_std, normalization.std["motor_position_targets"])):
                buffer.copy_(torch.as_tensor(np.asarray(value), dtype=buffer.dtype))

    def normalize_inputs(self, observation: torch.Tensor,
                         history: torch.Tensor | None = None):
        obs = (observation - self.observation_mean) / self.observation_std
        hist = None if history is None else (history - self.pair_mean) / self.pair_std
        return obs, hist

    def normalize_actions(self, targets: torch.Tensor) -> torch.Tensor:
        return (targets - self.action_mean) / self.action_std

    def forward_normalized(self, observation: torch.Tensor,
                           history: torch.Tensor | None = None) -> torch.Tensor:
        """Normalised inputs -> normalised action."""
        # Functional calls on the layers' parameters: the same arithmetic as
        # calling the nn.Sequential containers, without their per-module call
        # overhead (~5 us each, more than the convolutions themselves cost).
        features = observation
        if self.encoder is not None:
            if history is None:
                raise ObservationLayoutError("the cnn policy needs its encoder history")
            # Conv1d wants (N, channels = pair entries, time).
            h = history.transpose(1, 2)
            for conv in self._convolutions:
                h = torch.tanh(F.conv1d(h, conv.weight, conv.bias, stride=conv.stride))
            features = torch.cat([observation, h.flatten(1)], dim=1)
        *hidden, output = self._linears
        for layer in hidden:
            features = torch.tanh(F.linear(features, layer.weight, layer.bias))
        return F.linear(features, output.weight, output.bias)

    def forward(self, observation: torch.Tensor,
                history: torch.Tensor | None = None) -> torch.Tensor:
        """Raw observation (and encoder history) -> motor position targets (rad)."""
        obs, hist = self.normalize_inputs(observation, history)
        return self.action_mean + self.action_std * self.forward_normalized(obs, hist)


class SingleSampleInference:
    """The network's arithmetic for one observation, with weights laid out for it.

    A snapshot (taken at construction) of the weights and normalisation of a
    :class:`PolicyNetwork`: linear layers as ``x @ W^T`` with W^T stored
    contiguous, convolutions as unfold + matrix product. For one sample this
    costs about half of ``PolicyNetwork.forward`` (batch-1 ``F.linear`` and
    ``conv1d`` spend most of their time in dispatch and layout); the result
    is the same to float32 rounding. Call under ``torch.inference_mode()``.
    """

    def __init__(self, network: PolicyNetwork):
        with torch.no_grad():
            copy = lambda t: t.detach().clone().contiguous()
            self._observation_mean = copy(network.observation_mean)
            self._observation_std = copy(network.observation_std)
            self._pair_mean, self._pair_std = copy(network.pair_mean), copy(network.pair_std)
            self._action_mean = copy(network.action_mean)
            self._action_std = copy(network.action_std)
            self._linears = [(copy(layer.weight.t()), copy(layer.bias))
                             for layer in network._linears]
            self._convolutions = [
                (copy(conv.weight.reshape(conv.out_channels, -1).t()), copy(conv.bias),
                 conv.kernel_size[0], conv.stride[0]) for conv in network._convolutions]

    def __call__(self, observation: torch.Tensor,
                 history: torch.Tensor | None = None) -> torch.Tensor:
        """Raw observation (obs,) [and encoder history (L, 44)] -> targets (10,)."""
        x = ((observation - self._observation_mean) / self._observation_std)[None]
        if self._convolutions:
            h = ((history - self._pair_mean) / self._pair_std).t()  # (channels, time)
            for weight_t, bias, kernel, stride in self._convolutions:
                columns = h.unfold(1, kernel, stride).transpose(0, 1).reshape(
                    -1, weight_t.shape[0])  # (time out, channels * kernel)
                h = torch.tanh(torch.addmm(bias, columns, weight_t)).t()
            x = torch.cat([x, h.reshape(1, -1)], dim=1)
        *hidden, (weight_t, bias) = self._linears
        for w, b in hidden:
            x = torch.tanh(torch.addmm(b, x, w))
        return self._action_mean + self._action_std * torch.addmm(bias, x, weight_t)[0]
