# SAC hyperparameters for pushbench, keyed by env id (rl-baselines3-zoo style).
# `default` applies to every env; an env's entry overrides it key by key (env_kwargs merge).
# Runner keys (not passed to SAC): policy, n_timesteps, n_envs, normalize, env_kwargs,
# eval_freq, n_eval_episodes, save_freq, noise_type, noise_std.
# normalize is off for the reason given in ppo.yml (the sac:PATH loader sees raw obs).
default:
  policy: MlpPolicy
  n_timesteps: 200000
  n_envs: 1
  normalize: false
  learning_rate: 3.0e-4
  buffer_size: 300000
  learning_starts: 10000
  batch_size: 256
  tau: 0.005
  gamma: 0.99
  train_freq: 1
  gradient_steps: 1
  ent_coef: auto
  policy_kwargs:
    net_arch: [256, 256]
  eval_freq: 20000
  n_eval_episodes: 5
  save_freq: 50000

# Learned whole-body recovery: joint offsets on top of the motion engine's targets, from
# the proprioceptive observation (IMU + joint positions and velocities).
pushbench/Walk-v0:
  env_kwargs: {action_mode: joint_residual, obs_mode: proprio}

pushbench/Stand-v0:
  env_kwargs: {action_mode: joint_residual, obs_mode: proprio}

pushbench/Kick-v0:
  env_kwargs: {action_mode: joint_residual, obs_mode: proprio}
