# The learnable step action (ResidualReflexWrapper mode "capture"; evaluated with
# residual-reflex:PATH, whose loader reads the mode from the run): PPO decides when to step
# (a0 > 0.5), and where relative to the reflex's capture-point target (a1, a2 x 3 cm), so doing
# nothing is the undisturbed gait and the capture-point step is one action away.
#   python -m rl_zoo3.train --algo ppo --env pushbench/Walk-v1 --gym-packages pushbench \
#     --conf-file baselines/hyperparams/ppo_capture_step.yml --seed 0
# (or `pushbench train --algo capture-step --env pushbench/Walk-v1 --seed 0`).
# log_std_init -1.5 (std 0.22) around a mean near 0 at start: about 1 % of the periods request
# a step at first; step_cost charges the useless ones.
pushbench/Walk-v1: &capture
  policy: MlpPolicy
  n_timesteps: !!float 2e6
  n_envs: 2
  normalize: true
  env_wrapper:
    - pushbench.baselines.zoo.TrainingSeeds
    - pushbench.baselines.residual_reflex.ResidualReflexWrapper:
        mode: capture
        timing_range: 1.0
        placement_range: 0.03
  env_kwargs: {action_mode: step, obs_mode: minimal, step_cost: 0.3}
  monitor_kwargs: "dict(info_keywords=('is_success',))"
  n_steps: 1024
  batch_size: 128
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: !!float 3e-4
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  policy_kwargs: "dict(net_arch=dict(pi=[64, 64], vf=[64, 64]), activation_fn=nn.Tanh, log_std_init=-1.5)"

pushbench/Stand-v1: *capture

pushbench/Kick-v1: *capture
