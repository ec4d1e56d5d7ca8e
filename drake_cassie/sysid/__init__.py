"""System identification toolkit (robot-agnostic).

Identify low-order continuous-time transfer functions from any recorded
input/output channel, as in Li et al. (RSS 2022):

- :mod:`.excitation`: random steps / ramps / linear chirp, the paper's
  composite, paired chirp experiments; arrays and Drake source systems.
- :mod:`.fitting`: :func:`fit_transfer_function` (SRIVC + output-error
  refinement after anti-aliased decimation).
- :mod:`.order_selection`: :func:`select_order`, Hankel singular values.
- :mod:`.metrics`: fit %, free-run simulation, k-step-ahead prediction, low-pass.
- :mod:`.analysis`: poles/zeros/bandwidth, linearity versus frequency,
  cutoff estimate, decoupling table.
- :mod:`.model`: :class:`IdentifiedTransferFunction`, :class:`IdentifiedMimoModel`
  (JSON, control canonical form, Drake ``LinearSystem``).
- :mod:`.plots`: PNG figures.

Submodules are imported on demand; importing this package is cheap.
"""

from drake_cassie.sysid.model import (IdentifiedMimoModel, IdentifiedTransferFunction,
                                      load_paper_cnn_model)

CHANNEL_INPUT_NAMES = ("vx_desired", "vy_desired", "z_desired", "yaw_rate_desired")
"""Walker command channels, in port order (m/s, m/s, m, rad/s)."""

CHANNEL_OUTPUT_NAMES = ("vx", "vy", "z", "yaw_rate")
"""Walker measured channels, in port order (m/s, m/s, m, rad/s)."""

__all__ = ["IdentifiedMimoModel", "IdentifiedTransferFunction", "load_paper_cnn_model",
           "CHANNEL_INPUT_NAMES", "CHANNEL_OUTPUT_NAMES"]
