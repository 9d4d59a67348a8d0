# PPO hyperparameters for pushbench in rl-baselines3-zoo's format: one complete entry per env
# id (the zoo has no inheritance; YAML anchors share the common part).
#
# The raw step request (policy ppo:PATH): (trigger, dx, dy) from the paper's minimal
# observation, no reflex inside. It trains from the paper reflex cloned
# (`pushbench clone-reference`, pushbench.baselines.reference_cloning), with
#   pushbench train --algo ppo --env pushbench/Walk-v1 --seed 0 --start reference -- \
#     --eval-freq -1 --checkpoint-freq 50000 --fixed-eval-freq 100000 \
#     --fixed-eval-episodes 20 --fixed-eval-pushes boundary
# From PPO's own start (mean 0: a step requested half the time) it learned "never step"
# first: with these settings its fixed evaluation fell from 0.55 to 0.30 survival in 100 k
# steps. Cloned, it starts at 0.39 [0.32, 0.47] of train-push-v0's first 150 episodes with
# 2.4 unprovoked step requests a minute, and after 200 k steps of PPO stood at
# 0.43 [0.36, 0.51] with none (paper reflex 0.47 [0.40, 0.55], no reflex 0.33 [0.26, 0.41];
# `pushbench evaluate --policy ppo:PATH --suite train-push-v0 --episodes 150`).
# The training mix is the residual reflex's (ppo_residual_reflex.yml): boundary pushes, the
# seven undisturbed walking commands, a quarter of the episodes without a push, PPO kept
# close to its start. TrainingSeeds keeps every training and evaluation episode on training
# seeds. VecNormalize statistics go to <run>/<env>/vecnormalize.pkl; ppo:PATH applies them.
pushbench/Walk-v1: &ppo_step
  policy: MlpPolicy
  n_timesteps: !!float 2e6
  n_envs: 2
  normalize: true
  env_wrapper:
    - pushbench.baselines.zoo.TrainingSeeds
    - pushbench.baselines.zoo.TrainingMix:
        undisturbed_probability: 0.25
  env_kwargs: {action_mode: step, obs_mode: minimal, step_cost: 0.3, disturbances: boundary}
  monitor_kwargs: "dict(info_keywords=('is_success',))"
  n_steps: 2048
  batch_size: 512
  n_epochs: 5
  target_kl: 0.02
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: !!float 1e-4
  clip_range: 0.1
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  policy_kwargs: "dict(net_arch=dict(pi=[64, 64], vf=[64, 64]), activation_fn=nn.Tanh, log_std_init=-1.0)"

pushbench/Stand-v1: *ppo_step

pushbench/Kick-v1: *ppo_step
