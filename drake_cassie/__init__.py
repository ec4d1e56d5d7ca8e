"""drake_cassie: what low-dimensional linear system is Cassie plus its walking policy?

Subpackages (lower never imports upper):
  experiments/  runnable studies
  learning/     behaviour cloning + DAgger
  policy/       WalkingPolicy LeafSystem, networks, checkpoint I/O
  control/      model-based controllers (standing, walking)
  robot/        the Cassie MultibodyPlant and its outputs
  navigation/   scenario, global planner, MPC-DCBF, Kalman filter, command filter
  surrogate/    identified models as walkers
  sysid/        excitation, fitting, order selection, analysis (robot-agnostic)
"""

__version__ = "0.1.0"
