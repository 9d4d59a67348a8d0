"""``early-paper-reflex``: the paper reflex with its classifier's bounds 20 % tighter."""

from pushbench.baselines.reflex import ReflexPolicy, robot_reflex_params
from pushbench.baselines.user_policies import policy_factory


@policy_factory(description="the paper reflex, classifier bounds x 0.8 (an earlier trigger)")
def make(context, scale: float = 0.8):
    base = robot_reflex_params(context.robot_entry or context.robot)
    params = robot_reflex_params(
        context.robot_entry or context.robot, trigger_scale=base.trigger_scale * scale
    )
    return ReflexPolicy(context, detector="paper", params=params)
