!!python/object/apply:collections.OrderedDict
- - - batch_size
    - 512
  - - clip_range
    - 0.1
  - - ent_coef
    - 0.0
  - - env_kwargs
    - action_mode: joint_residual
      disturbances: boundary
      obs_mode: proprio
      residual_scale: 0.6
  - - env_wrapper
    - - pushbench.baselines.zoo.TrainingSeeds
      - pushbench.baselines.zoo.TrainingMix:
          undisturbed_probability: 0.25
  - - gae_lambda
    - 0.95
  - - gamma
    - 0.99
  - - learning_rate
    - 0.0001
  - - max_grad_norm
    - 0.5
  - - monitor_kwargs
    - dict(info_keywords=('is_success',))
  - - n_envs
    - 2
  - - n_epochs
    - 5
  - - n_steps
    - 2048
  - - n_timesteps
    - 2000000.0
  - - normalize
    - true
  - - policy
    - MlpPolicy
  - - policy_kwargs
    - dict(net_arch=dict(pi=[256, 256], vf=[256, 256]), activation_fn=nn.Tanh, log_std_init=-3.4)
  - - target_kl
    - 0.02
  - - vf_coef
    - 0.5
