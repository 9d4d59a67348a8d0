"""A user's reflex in ~30 lines: step to the capture point when it strays from where it sits.

    pushbench evaluate --policy examples/capture_point_reflex.py:make --suite walk-push-v0 \
        --out runs/example-reflex --bisect --workers 2

It reads only the filtered IMU of the minimal observation (no simulator state): the capture
point's offset from its slow average (the gait's own sway stays below about 6 cm) triggers a
step of gain x (dx, dy) m, which the env's capture-step executor carries out. Its defaults
(trigger 0.10 m, gain 0.3) were picked on the training split: train-push-v0's first 100
episodes, survival 0.37 against no reflex's 0.30, no step before a push.
"""

import math

import numpy as np

from pushbench.baselines.user_policies import policy_factory

G, Z = 9.81, 0.26  # gravity, the kid-size's hip height (m): the pendulum's omega = sqrt(G / Z)


class CapturePointReflex:
    def __init__(self, context, trigger: float, gain: float, beta: float):
        self.ctx, self.trigger, self.gain, self.beta = context, trigger, gain, beta
        self.s = context.slices()
        self.omega = math.sqrt(G / Z)
        self.neutral = [0.0, 0.0]  # slow average of (pitch, roll): the gait's lean

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        roll, pitch = float(obs[self.s["roll"]][0]), float(obs[self.s["pitch"]][0])
        droll, dpitch = float(obs[self.s["roll_rate"]][0]), float(obs[self.s["pitch_rate"]][0])
        self.neutral[0] += self.beta * (pitch - self.neutral[0])
        self.neutral[1] += self.beta * (roll - self.neutral[1])
        # The capture point's offset, small angles: Z (theta - neutral + dtheta / omega).
        dx = Z * (pitch - self.neutral[0] + dpitch / self.omega)
        dy = -Z * (roll - self.neutral[1] + droll / self.omega)
        if math.hypot(dx, dy) < self.trigger:
            return np.zeros(self.ctx.action_shape, dtype=np.float32), state
        return self.ctx.step_action(self.gain * dx, self.gain * dy), state


@policy_factory(description="capture-point threshold reflex (examples/capture_point_reflex.py)")
def make(context, trigger: float = 0.10, gain: float = 0.3, beta: float = 0.02):
    return CapturePointReflex(context, trigger, gain, beta)
