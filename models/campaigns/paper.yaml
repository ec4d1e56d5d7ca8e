# The system-identification campaign of Li et al. (RSS 2022), the default
# config of `drake-cassie campaign` (loaded into
# drake_cassie.experiments.campaign.CampaignConfig; unknown keys are errors).
#     drake-cassie campaign --actor policy:models/policies/mlp_walking
# Per actor and nominal command: the paper's 500 s composite per channel
# (identification), fresh random steps and ramps (validation, seeds never
# fitted), 0 -> 1 Hz chirps over three seeds (fit versus frequency, cutoff)
# and every pair of channels chirped together (decoupling, Table I).
# Units: vx, vy m/s; z m; yaw rate rad/s; time s; frequency Hz.
# About 5600 simulated s per nominal and actor if nothing falls.
nominals:
  - name: project            # identify.NOMINAL_COMMAND
    command: [0.3, 0.0, 0.92, 0.0]
  - name: paper              # the paper's constants while a channel is not excited
    command: [0.0, 0.0, 0.98, 0.0]
amplitude_ranges:            # [low, high] offsets from the nominal (identify.AMPLITUDE_RANGES)
  - [-0.3, 0.3]              # vx (m/s)
  - [-0.2, 0.2]              # vy (m/s)
  - [-0.07, 0.06]            # z (m)
  - [-0.4, 0.4]              # yaw rate (rad/s)
log_period: 0.005            # s (200 Hz records)
stride_period: 0.8           # s, one stride (left and right step): the 1.25 Hz sway's period
identification:
  duration: 500.0            # s per channel: steps 200 s, ramps 200 s, chirp 100 s
  seed: 0                    # the fitting seed, as drake-cassie identify
  max_poles: 5
validation:
  kinds: [steps, ramps]
  seeds: [10, 11]            # disjoint from identification.seed and chirps.seeds (checked)
  duration: 100.0            # s per record
  hold_time_range: [2.0, 6.0]  # s per level / ramp segment
  prediction_horizon_steps: 5  # the paper's k = 5 (here at the log period)
chirps:
  duration: 100.0            # s, the paper's sweep
  start_frequency_hz: 0.0
  end_frequency_hz: 1.0
  amplitudes: [0.3, 0.2, 0.065, 0.4]  # about the nominal (half the amplitude ranges)
  seeds: [20, 21, 22]        # lead-in jitter and sign per seed; the first runs the pairs
  lead_in_jitter: 0.8        # s, one gait cycle
  window_duration: 10.0      # s, 0.1 Hz of the sweep
decoupling:
  cutoff_hz: 0.6             # the paper's f_c
  lowpass: true              # score after the paper's 5 Hz low-pass
