# PPO hyperparameters for pushbench, keyed by env id (rl-baselines3-zoo style).
# `default` applies to every env; an env's entry overrides it key by key (env_kwargs merge).
# Runner keys (not passed to PPO): policy, n_timesteps, n_envs, normalize, env_kwargs,
# eval_freq, n_eval_episodes, save_freq. See pushbench.baselines.training.
#
# normalize is off: pushbench's observations are already O(1) in SI units (rad, rad/s, m/s,
# sin/cos of the gait phase), and the `ppo:PATH` loader of baselines/policies.py feeds the
# raw observation to the model, so a model trained with VecNormalize would need its
# vecnormalize.pkl applied at evaluation time.
default:
  policy: MlpPolicy
  n_timesteps: 200000
  n_envs: 2            # the benchmark's machines have 2 cores (SubprocVecEnv)
  normalize: false
  n_steps: 1024        # per env: 2048 steps (about 2 episodes of 10 s) per update
  batch_size: 64
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: 3.0e-4
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  policy_kwargs:
    net_arch: {pi: [64, 64], vf: [64, 64]}
    activation_fn: tanh
  eval_freq: 20000
  n_eval_episodes: 5
  save_freq: 50000

# The learned counterpart of the lunge reflex: a step request (trigger, dx, dy) from the
# paper's minimal observation while random pushes from the training distribution arrive.
pushbench/Walk-v0:
  env_kwargs: {action_mode: step, obs_mode: minimal}

pushbench/Stand-v0:
  env_kwargs: {action_mode: step, obs_mode: minimal}

pushbench/Kick-v0:
  env_kwargs: {action_mode: step, obs_mode: minimal}
