# SAC hyperparameters for pushbench in rl-baselines3-zoo's format (one entry per env id).
#   python -m rl_zoo3.train --algo sac --env pushbench/Walk-v1 --gym-packages pushbench \
#     --conf-file baselines/hyperparams/sac.yml --seed 0
# Learned whole-body recovery: joint offsets on the motion engine's targets from the
# proprioceptive observation, pushes from train-push-v0's family, VecNormalize'd observations.
pushbench/Walk-v1: &sac_residual
  policy: MlpPolicy
  n_timesteps: !!float 2e5
  n_envs: 1
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  env_wrapper:
    - pushbench.baselines.zoo.TrainingSeeds
  env_kwargs: {action_mode: joint_residual, obs_mode: proprio}
  monitor_kwargs: "dict(info_keywords=('is_success',))"
  learning_rate: !!float 3e-4
  buffer_size: 300000
  learning_starts: 10000
  batch_size: 256
  tau: 0.005
  gamma: 0.99
  train_freq: 1
  gradient_steps: 1
  ent_coef: auto
  policy_kwargs: "dict(net_arch=[256, 256])"

pushbench/Stand-v1: *sac_residual

pushbench/Kick-v1: *sac_residual
