# TD3 hyperparameters for pushbench, keyed by env id (rl-baselines3-zoo style).
# `default` applies to every env; an env's entry overrides it key by key (env_kwargs merge).
# Runner keys (not passed to TD3): policy, n_timesteps, n_envs, normalize, env_kwargs,
# eval_freq, n_eval_episodes, save_freq, noise_type, noise_std.
# normalize is off for the reason given in ppo.yml.
default:
  policy: MlpPolicy
  n_timesteps: 200000
  n_envs: 1
  normalize: false
  learning_rate: 1.0e-3
  buffer_size: 300000
  learning_starts: 10000
  batch_size: 256
  tau: 0.005
  gamma: 0.99
  train_freq: 1
  gradient_steps: 1
  noise_type: normal
  noise_std: 0.1
  policy_kwargs:
    net_arch: [400, 300]
  eval_freq: 20000
  n_eval_episodes: 5
  save_freq: 50000

pushbench/Walk-v0:
  env_kwargs: {action_mode: joint_residual, obs_mode: proprio}

pushbench/Stand-v0:
  env_kwargs: {action_mode: joint_residual, obs_mode: proprio}

pushbench/Kick-v0:
  env_kwargs: {action_mode: joint_residual, obs_mode: proprio}
