"""Agility Robotics' MuJoCo Cassie beside the Drake plant (a simulator adapter, no studies).

* :mod:`~drake_cassie.crosscheck.mujoco_cassie` -- the MJCF loaded and edited in
  memory (visual meshes dropped, a floor added, leg-leg contact on or off),
  the joint/body name map to the Drake plant, state mapping both ways,
  joint PD, leg-contact counting, rod stretch, the mapping checks.

The study that uses it sits above, in experiments:
:mod:`~drake_cassie.experiments.crosscheck_runs` (one command sequence in each
simulator, its figures and record).

``drake-cassie crosscheck`` (:mod:`drake_cassie.experiments.crosscheck`)
runs them side by side. ``mujoco`` is optional: ``pip install -e ".[crosscheck]"``.
"""
