!!python/object/apply:collections.OrderedDict
- - - batch_size
    - 512
  - - clip_range
    - 0.1
  - - ent_coef
    - 0.0
  - - env_kwargs
    - action_mode: step
      disturbances: boundary
      obs_mode: minimal
      step_cost: 0.3
  - - env_wrapper
    - - pushbench.baselines.zoo.TrainingSeeds
      - pushbench.baselines.zoo.TrainingMix:
          undisturbed_probability: 0.25
      - pushbench.baselines.residual_reflex.ResidualReflexWrapper:
          earlier_only: true
          mode: residual
          placement_range: 0.03
          timing_range: 1.0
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
    - dict(net_arch=dict(pi=[64, 64], vf=[64, 64]), activation_fn=nn.Tanh, log_std_init=-1.5)
  - - target_kl
    - 0.02
  - - vf_coef
    - 0.5
