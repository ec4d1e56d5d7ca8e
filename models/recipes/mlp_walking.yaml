# The default walking policy models/policies/mlp_walking (2 x 512 MLP):
# behaviour cloning + DAgger from the ALIP walking expert on a 2 ms training
# plant, stopped at a wall-clock budget, then two warm refits on the whole
# aggregate, shipped for Cassie's standard 0.5 ms plant.
#     drake-cassie train models/recipes/mlp_walking.yaml
# Commands are random box draws held 2.5 s (a quarter of the channels at a
# box edge); no window of the identification excitation (a clean subject
# for system identification). The stages step keeps the DAgger iterations
# nearest 10 %, 30 % and 100 % of the final samples (float16 weights) for the
# campaign's linearity-by-training-stage study; the shipped policy is the
# refitted last stage.
run_dir: runs/mlp_walking
dagger:
  budget_s: 5000.0          # s of iteration wall time on 2 cores
  training:
    expert: walking
    seed: 29
    dagger_iterations: 80   # a cap; the budget ends the stage first
    expert_rollouts: 32
    rollouts_per_iteration: 24
    rollout_duration: 30.0  # s
    command_hold: 2.5       # s
    command_box:
      low: [-0.5, -0.3, 0.8, -0.6]   # vx, vy (m/s), z (m), yaw rate (rad/s)
      high: [1.0, 0.3, 1.0, 0.6]
      edge_share: 0.25
    excitation_share: 0.0
    expert_share_start: 0.5
    expert_share_iterations: 2
    gradient_steps: 3000
    batch_size: 1024
    learning_rate: 0.001
    learning_rate_schedule: cosine
    num_workers: 2
    training_threads: 2
    network:
      architecture: mlp
      hidden_sizes: [512, 512]
    cassie:
      time_step: 0.002      # s, the training plant
      leg_contact: false    # the expert falls on the leg-contact plant (README, Known limits)
      pd_gains:             # the expert's walking gains (walking_pd_gains)
        hip_roll: {kp: 500.0, kd: 20.0}
        hip_yaw: {kp: 500.0, kd: 20.0}
        hip_pitch: {kp: 440.0, kd: 16.0}
        knee: {kp: 480.0, kd: 19.2}
        foot: {kp: 250.0, kd: 10.0}
refits:
  - {steps: 15000, batch_size: 1024, learning_rate: 0.0003, threads: 2}
  - {steps: 15000, batch_size: 1024, learning_rate: 0.0001, threads: 2}
ship:
  name: mlp_walking
  plant_time_step: 0.0005   # s, Cassie's standard plant
stages:
  destination: models/policies/stages
  sample_fractions: [0.1, 0.3, 1.0]
  refits: false
