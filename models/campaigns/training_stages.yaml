# Linearity by training stage (Li et al., RSS 2022, cross-policy validation on
# vy): the paper's campaign on vy alone at the project nominal, for the
# stage checkpoints of models/recipes/mlp_walking.yaml, the shipped policies
# and the expert; the report's "Linearity by training stage" table and plot.
#     drake-cassie campaign --config models/campaigns/training_stages.yaml \
#         --results results/training_stages --report diagrams/campaign/training_stages.md \
#         --actor policy:models/policies/stages/<stage> ... --actor expert
# Per actor: the 500 s composite, one validation step record, three chirps
# (about 930 simulated s). Units: m/s, m, rad/s; s; Hz.
channels: [vy]
nominals:
  - name: project
    command: [0.3, 0.0, 0.92, 0.0]
amplitude_ranges:
  - [-0.3, 0.3]
  - [-0.2, 0.2]
  - [-0.07, 0.06]
  - [-0.4, 0.4]
log_period: 0.005
stride_period: 0.8
identification:
  duration: 500.0
  seed: 0
  max_poles: 5
validation:
  kinds: [steps]
  seeds: [10]
  duration: 100.0
  hold_time_range: [2.0, 6.0]
  prediction_horizon_steps: 5
chirps:
  duration: 100.0
  start_frequency_hz: 0.0
  end_frequency_hz: 1.0
  amplitudes: [0.3, 0.2, 0.065, 0.4]
  seeds: [20, 21, 22]
  lead_in_jitter: 0.8
  window_duration: 10.0
decoupling:
  cutoff_hz: 0.6
  lowpass: true
