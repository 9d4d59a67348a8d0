# PPO hyperparameters for pushbench in rl-baselines3-zoo's format: one complete entry per env
# id (the zoo has no inheritance; YAML anchors share the common part). Train with
#   python -m rl_zoo3.train --algo ppo --env pushbench/Walk-v1 --gym-packages pushbench \
#     --conf-file baselines/hyperparams/ppo.yml --seed 0 --vec-env subproc
# (or `pushbench train --algo ppo --env pushbench/Walk-v1 --seed 0`).
#
# The agent: a raw step request (trigger, dx, dy) from the paper's minimal observation, with
# pushes from train-push-v0's family (the env's default disturbances="train") and a cost per
# period it requests a step before anything has pushed it (step_cost). TrainingSeeds keeps
# every training and EvalCallback episode on training seeds. VecNormalize (normalize: true)
# statistics go to <run>/<env>/vecnormalize.pkl; the ppo:PATH loader applies them.
pushbench/Walk-v1: &ppo_step
  policy: MlpPolicy
  n_timesteps: !!float 2e6
  n_envs: 2
  normalize: true
  env_wrapper:
    - pushbench.baselines.zoo.TrainingSeeds
  env_kwargs: {action_mode: step, obs_mode: minimal, step_cost: 0.3}
  monitor_kwargs: "dict(info_keywords=('is_success',))"
  n_steps: 1024
  batch_size: 64
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: !!float 3e-4
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  policy_kwargs: "dict(net_arch=dict(pi=[64, 64], vf=[64, 64]), activation_fn=nn.Tanh, log_std_init=-1.0)"

pushbench/Stand-v1: *ppo_step

pushbench/Kick-v1: *ppo_step
