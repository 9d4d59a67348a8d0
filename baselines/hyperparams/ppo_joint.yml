# The joint residual agent (policy ppo:PATH, action_mode joint_residual): 20 joint offsets
# (x residual_scale 0.6 rad) on the motion engine's targets from the proprioceptive
# observation, rl-baselines3-zoo format. It trains from the paper reflex cloned in the same
# action space (the reflex stepping through the joint offsets it writes itself,
# pushbench.baselines.residual_lunge; `pushbench clone-reference --conf-file` this file):
#   pushbench train --algo ppo-joint --env pushbench/Walk-v1 --seed 0 --start reference -- \
#     --eval-freq -1 --checkpoint-freq 50000 --fixed-eval-freq 200000 \
#     --fixed-eval-episodes 20 --fixed-eval-pushes boundary
# From PPO's own start (offsets near 0: no reflex) it did not learn to step: 300 k steps
# left train-push-v0's first 150 episodes at 0.34 survival against no reflex's 0.33
# (`pushbench evaluate --policy ppo:PATH --suite train-push-v0 --episodes 150`).
# Status: no agent of this file is shipped. Its cloned start fits the reference's offsets
# open loop (0.014 rad RMS while stepping) but falls closed loop (0.03 of train-push-v0's
# first 150, no reflex 0.33); docs/training.md has the trials and the next design.
# residual_scale 0.6: at the env's default 0.15 rad the reference's own steps are clipped
# and it saves less (train-push-v0, first 150 episodes: 0.37 survival at 0.15, 0.43 at 0.3,
# 0.47 at 0.6, as in step mode; no reflex 0.33).
# The training mix is the step agents' (boundary pushes, the seven walking commands, a
# quarter unpushed, PPO kept close to its start); log_std_init -3.4 keeps the exploration
# to about 0.02 rad per joint (0.033 x 0.6 rad), which the gait tolerates.
pushbench/Walk-v1: &ppo_joint
  policy: MlpPolicy
  n_timesteps: !!float 2e6
  n_envs: 2
  normalize: true
  env_wrapper:
    - pushbench.baselines.zoo.TrainingSeeds
    - pushbench.baselines.zoo.TrainingMix:
        undisturbed_probability: 0.25
  env_kwargs:
    {action_mode: joint_residual, obs_mode: proprio, disturbances: boundary, residual_scale: 0.6}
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
  policy_kwargs: "dict(net_arch=dict(pi=[256, 256], vf=[256, 256]), activation_fn=nn.Tanh, log_std_init=-3.4)"

pushbench/Stand-v1: *ppo_joint

pushbench/Kick-v1: *ppo_joint
