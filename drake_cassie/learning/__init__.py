"""Training the walking policy: behaviour cloning + DAgger from an expert actor.

* :mod:`~drake_cassie.learning.config` -- ``TrainingConfig``, ``CommandBox``;
* :mod:`~drake_cassie.learning.experts` -- the experts (standing, walking) and
  the actor-contract check;
* :mod:`~drake_cassie.learning.rollout` -- rollout diagrams (expert driving
  with noise, or a network driving with the expert in shadow), parallel
  collection in spawned workers;
* :mod:`~drake_cassie.learning.dataset` -- the aggregated dataset and batches;
* :mod:`~drake_cassie.learning.dagger` -- the resumable training loop;
* :mod:`~drake_cassie.learning.refit` -- a long, decaying-rate fit of a run's
  whole aggregate (warm, or into another architecture), scored on held-out
  rollouts;
* :mod:`~drake_cassie.learning.relabel` -- replays a dataset's rollouts through
  the expert as it is now, so a retuned expert relabels the states already
  visited;
* :mod:`~drake_cassie.learning.ship` -- copies a checkpoint to models/policies/;
* :mod:`~drake_cassie.learning.train` -- the command line
  (``python -m drake_cassie.learning.train``).
"""
