"""Cross-simulator check: one actor on Agility Robotics' MuJoCo Cassie and on the Drake plant.

* :mod:`~drake_cassie.crosscheck.mujoco_cassie` -- the MJCF loaded and edited in
  memory (visual meshes dropped, a floor added, leg-leg contact on or off),
  the joint/body name map to the Drake plant, state mapping both ways,
  joint PD, leg-contact counting, rod stretch, the mapping checks;
* :mod:`~drake_cassie.crosscheck.runner` -- one command sequence in each
  simulator, the per-sequence figures and their JSON record.

``drake-cassie crosscheck`` (:mod:`drake_cassie.experiments.crosscheck`)
runs them side by side. ``mujoco`` is optional: ``pip install -e ".[crosscheck]"``.
"""
