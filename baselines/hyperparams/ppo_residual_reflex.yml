# The residual reflex (policy residual-reflex:PATH): PPO correcting the reference reflex's step
# request (timing, placement; pushbench.baselines.residual_reflex), rl-baselines3-zoo format.
#   python -m rl_zoo3.train --algo ppo --env pushbench/Walk-v1 --gym-packages pushbench \
#     --conf-file baselines/hyperparams/ppo_residual_reflex.yml --seed 0
# (or `pushbench train --algo residual-reflex --env pushbench/Walk-v1 --seed 0`).
# The policy's mean starts at 0 (the zoo's orthogonal init, gain 0.01 on the action head): the
# agent starts at the reference, and a small log_std_init keeps its exploration near it.
# Training pushes: disturbances="boundary" (BOUNDARY_PUSHES, 1-2 pushes of 0.8-3 N·s), near
# the robot's survival boundary, where a step's timing and placement decide the outcome; the
# default "train" family (0.3-6 N·s, up to 3 pushes) leaves 16 of 20 walking episodes decided
# before any step matters. Train with the fixed evaluation on the same family:
#   --eval-freq -1 --checkpoint-freq 50000 --fixed-eval-freq 100000 --fixed-eval-episodes 20
#   --fixed-eval-pushes boundary
# PPO kept close to its start (lr 1e-4, 5 epochs of 512-sample batches over 4096 steps,
# clip 0.1, target_kl 0.02): with the zoo-style 3e-4 / 10 epochs / batch 128 the placement
# outputs, which act only in the few periods that step, drifted (mean |a1| 0.9 by 0.9 M
# steps) and the fixed evaluation fell from 0.35 to 0.20 survival; at 200 k steps on the
# boundary pushes the conservative setting stood at 0.60 / return 745 against 0.50 / 686
# (the start: 0.50 / 713).
# Every episode walks at one of walk-undisturbed-v0's seven commands, and a quarter of them
# have no push (TrainingMix): trained at 0.1 m/s only with a push in every episode, the
# residual reflex stepped 2.1 times a minute and fell in 1-2 of 32 undisturbed episodes at
# 0.2 m/s (walk-push-v0: +0.08 / +0.12 N·s over the paper reflex, seeds 0 / 1).
# earlier_only: the agent may bring the reference's step earlier, never remove or delay it.
# Free to delay it, design 3 (the mix above) lost backward on all three seeds, and two of them
# learned to suppress the backward step (walk-push-v0 at 180°: 0.87 N·s, no reflex's figure,
# against the paper reflex's 1.05).
pushbench/Walk-v1: &residual
  policy: MlpPolicy
  n_timesteps: !!float 2e6
  n_envs: 2
  normalize: true
  env_wrapper:
    - pushbench.baselines.zoo.TrainingSeeds
    - pushbench.baselines.zoo.TrainingMix:
        undisturbed_probability: 0.25
    - pushbench.baselines.residual_reflex.ResidualReflexWrapper:
        mode: residual
        timing_range: 1.0
        placement_range: 0.03
        earlier_only: true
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
  policy_kwargs: "dict(net_arch=dict(pi=[64, 64], vf=[64, 64]), activation_fn=nn.Tanh, log_std_init=-1.5)"

pushbench/Stand-v1: *residual

pushbench/Kick-v1: *residual
