"""The learned walking policy (knows nothing of training).

* :mod:`~drake_cassie.policy.observation` -- the observation layout (fields,
  order, units, history), state features, normalisation statistics;
* :mod:`~drake_cassie.policy.networks` -- the paper's MLP (2 x 512 tanh) and
  MLP + 1-D CNN history encoder;
* :mod:`~drake_cassie.policy.checkpoint` -- weights (.pt, ``weights_only``)
  plus JSON sidecar, checked on load;
* :mod:`~drake_cassie.policy.walking_policy` -- ``WalkingPolicy``, the
  policy as a Drake actor (``command``, ``cassie_state`` ->
  ``motor_position_targets``).
"""
