# PPO fine-tuning of the shipped walking policy on its own reward, on the
# plant with leg-leg contact (the legs collide), so the question "is the
# closed loop a low-order linear system?" is asked of an RL policy.
#     drake-cassie finetune models/recipes/mlp_walking_ppo.yaml [--max-wall-s S]
# The run resumes from runs/mlp_walking_ppo/state.pt when rerun; stage
# checkpoints go to runs/mlp_walking_ppo/stages/ppo_<samples> and, float16, to
# models/policies/stages/mlp_walking_ppo_<samples> for the campaign; the final
# actor of each call ships, float16, as models/policies/mlp_walking_ppo.
run_dir: runs/mlp_walking_ppo
seed: 31
total_samples: 5000000       # the shipped run: at least 5 M samples (the paper: about 400 M)
num_envs: 4                  # two per core: 195 against 165 samples/s with two (same
                             # run, same state, back to back; changed at 3.52 M samples)
rollout_steps: 512           # per environment and update (2048 samples per update)
batch_size: 512
epochs: 5
learning_rate: 3.0e-5
gamma: 0.99                  # ~3 s horizon at 33 Hz
gae_lambda: 0.95
clip_range: 0.1
target_kl: 0.02
action_std: 0.1              # fixed, in the network's normalised action units
critic_warmup_samples: 100000
checkpoint_samples: 20000
stage_samples: [300000, 1000000, 3000000]
stage_destination: models/policies/stages
stage_name: mlp_walking_ppo
ship_destination: models/policies/mlp_walking_ppo
env:
  policy: models/policies/mlp_walking
  time_step: 0.002           # s, training plant (evaluated on Cassie's 0.5 ms plant)
  leg_contact: true
  episode_duration: 10.0     # s
  command_hold: 2.5          # s
  command_box:
    low: [-0.5, -0.3, 0.8, -0.6]
    high: [1.0, 0.3, 1.0, 0.6]
    edge_share: 0.25
