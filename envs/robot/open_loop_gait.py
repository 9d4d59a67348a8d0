"""The open-loop gait: stand, omnidirectional walk and the scripted kick.

Part of :class:`~pushbench.envs.robot.motion_engine.MotionEngine`, which holds the state
(``phase``, ``command``, the feet's ``_offsets``) and the configs. A recovery step changes a
gait period through the capture-step executor's hooks (``_cadence``, ``_swept_offset``,
``_settle_if_landed``, ``_swing_aim``, ``_pushed_off``, ``_foot_down``,
``_taking_recovery_steps``, ``_balanced_foot``, ``_keep_feet_apart``, ``_recovery_lean``,
:class:`~pushbench.envs.robot.capture_step.CaptureStepExecutor`); without a recovery they
leave the period as the gait made it.
"""

from __future__ import annotations

import math

import numpy as np

from pushbench.envs.robot.foot_target import FootTarget, smoothstep
from pushbench.envs.robot.spec import SIDES

MOTIONS: tuple[str, ...] = ("stand", "walk", "kick")
"""Motions a caller can start; ``"lunge"`` is entered only through ``start_lunge``."""
KICK_LEGS: tuple[str, ...] = ("left", "right")


class OpenLoopGait:
    """Stand, walk and kick: the foot targets and trunk lean of each control period."""

    # ------------------------------------------------------------------ commands
    def set_command(self, vx: float, vy: float, yaw_rate: float) -> None:
        """Set the walking velocity command (m/s, m/s, rad/s); checked against the limits."""
        self.walk_config.check_command(vx, vy, yaw_rate)
        self._target_command = [float(vx), float(vy), float(yaw_rate)]

    def start_walking(self, command: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> None:
        """Begin (or keep) walking; sway and lift ramp in over ``start_cycles``."""
        if self.motion == "kick":
            raise ValueError("cannot start walking during a kick; wait for kick_done")
        self.set_command(*command)
        self.motion = "walk"
        self._walking_requested = True

    def stop_walking(self) -> None:
        """Decelerate to zero, step in place for a cycle, ramp the gait out and stand."""
        self._walking_requested = False
        self._target_command = [0.0, 0.0, 0.0]
        self._stop_countdown = self.walk_config.period

    def start_kick(self, leg: str = "left") -> None:
        """Run the scripted kick with ``leg``; only from standing."""
        if leg not in KICK_LEGS:
            raise ValueError(f"kick leg must be one of {KICK_LEGS}, got {leg!r}")
        if self.motion != "stand":
            raise ValueError(f"a kick starts from standing, the engine is in {self.motion!r}")
        self.motion = "kick"
        self._kick_leg = leg
        self._kick_t = 0.0

    @property
    def kick_done(self) -> bool:
        return self.motion != "kick"

    @property
    def gait_amplitude(self) -> float:
        """0 standing, 1 walking at full sway and lift; in between during transitions."""
        return self._amplitude

    # ------------------------------------------------------------------ stand
    def _stand_feet(self, leg_height: float) -> dict[str, FootTarget]:
        feet = {}
        for side in SIDES:
            hip = self.legs[side].hip_point
            sign = 1.0 if side == "left" else -1.0
            feet[side] = FootTarget(hip[0], hip[1] + sign * self._spread(), hip[2] - leg_height)
        return feet

    def _spread(self) -> float:
        return self.walk_config.foot_spread * self._amplitude

    # ------------------------------------------------------------------ walk
    def _walk_step(
        self, lunge_offset: tuple[float, float] | None = None
    ) -> tuple[dict[str, FootTarget], float]:
        """One period of the gait; ``lunge_offset`` (m): a walking lunge's extra step."""
        cfg = self.walk_config
        cmd = self._follow_command()
        prev_phase = self.phase
        self.phase = (self.phase + self.dt * cfg.step_frequency * self._cadence()) % 1.0
        half_stance = 0.5 * (1.0 - cfg.swing_fraction) * cfg.period
        swept = self._swept_offset()
        if swept is not None:
            lunge_offset = swept
        if lunge_offset is not None:  # not rate-limited, and not kept in self.command
            cmd = [
                cmd[0] + lunge_offset[0] / half_stance,
                cmd[1] + lunge_offset[1] / half_stance,
                cmd[2],
            ]
        settled = self._settle_if_landed()
        if settled is not None:
            return settled, 0.0
        if self._amplitude == 0.0 and not self._walking_requested and not self.stepping:
            if max(abs(v) for o in self._offsets.values() for v in o) < 1e-6:
                self.motion = "stand"
                self.phase = 0.0
                return self._stand_feet(cfg.leg_height), 0.0
        feet, swinging = self._gait_feet(cmd, prev_phase, half_stance)
        if self._taking_recovery_steps():
            self._keep_feet_apart(feet, swinging)
        lean = (cfg.trunk_lean + cfg.lean_per_vx * cmd[0]) * self._amplitude
        return feet, self._recovery_lean(lean)

    def _follow_command(self) -> list[float]:
        """Rate-limit the command so feet never jump, and ramp the gait amplitude in while
        walking is requested, out after the stop countdown; the command followed (m/s,
        m/s, rad/s, ``self.command`` itself)."""
        cfg = self.walk_config
        dt = self.dt
        cmd = self.command
        for k in range(3):
            lim = cfg.accel_limit[k] * dt
            cmd[k] += min(lim, max(-lim, self._target_command[k] - cmd[k]))
        ramp = dt / (cfg.start_cycles * cfg.period)
        if self._walking_requested:
            self._amplitude = min(1.0, self._amplitude + ramp)
        elif cmd[0] == cmd[1] == cmd[2] == 0.0:
            if self._stop_countdown > 0.0:
                self._stop_countdown -= dt
            else:
                self._amplitude = max(0.0, self._amplitude - ramp)
        return cmd

    def _gait_feet(
        self, cmd: list[float], prev_phase: float, half_stance: float
    ) -> tuple[dict[str, FootTarget], list[str]]:
        """Both feet of the period at the gait's new phase, and the sides in the air."""
        cfg = self.walk_config
        feet = {}
        swinging: list[str] = []
        sway = cfg.lateral_sway * self._amplitude * math.sin(2.0 * math.pi * self.phase)
        spread = self._spread()
        # Recovery steps lift the foot fully even from standing or in a start transition.
        lift_amp = 1.0 if self._taking_recovery_steps() else self._amplitude
        for side in SIDES:
            shift = 0.0 if side == "left" else 0.5
            leg_phase = (self.phase - shift) % 1.0
            prev_leg_phase = (prev_phase - shift) % 1.0
            o = self._offsets[side]  # x, y, yaw of the foot relative to its neutral place
            if leg_phase < cfg.swing_fraction:
                swinging.append(side)
                lift_off = prev_leg_phase >= cfg.swing_fraction or prev_leg_phase > leg_phase
                s = leg_phase / cfg.swing_fraction
                lift = self._swing_offsets(side, s, lift_off, cmd, half_stance, spread, lift_amp)
            else:
                self._foot_down(side, prev_leg_phase < cfg.swing_fraction <= leg_phase)
                for k in range(3):  # stance feet move backwards at the body velocity
                    o[k] -= cmd[k] * self.dt
                lift = 0.0
            hx, hy, hz = self.legs[side].hip_tuple
            ny = hy + (spread if side == "left" else -spread)
            # The neutral place rotates with the foot's yaw, so a turning step pivots about the
            # trunk, not about the hip.
            c, s_ = math.cos(o[2]), math.sin(o[2])
            feet[side] = FootTarget(
                x=c * hx - s_ * ny + o[0],
                y=s_ * hx + c * ny + o[1] + sway,
                z=hz - cfg.leg_height + lift,
                yaw=o[2],
            )
            if self._taking_recovery_steps():
                feet[side] = self._balanced_foot(feet[side], lift)
        return feet, swinging

    def _swing_offsets(
        self,
        side: str,
        s: float,
        lift_off: bool,
        cmd: list[float],
        half_stance: float,
        spread: float,
        lift_amp: float,
    ) -> float:
        """Move the swinging foot's offsets ``s`` of the way through its swing (``lift_off``:
        its first period in the air) toward its landing place; the foot's lift (m)."""
        cfg = self.walk_config
        o = self._offsets[side]
        if lift_off:
            self._lift_offsets[side] = list(o)  # remember where we left
        lift_o = self._lift_offsets[side]
        # Move horizontally while the foot is clear of the floor, not at lift-off/landing.
        margin = cfg.swing_ground_margin
        move = smoothstep((s - margin) / (1.0 - 2.0 * margin))
        # Land half a stance stride ahead of neutral, plus a recovery step's offset.
        target = [cmd[k] * half_stance for k in range(3)]
        aim = self._swing_aim(side, s, lift_off, spread, target[1])
        if aim is not None:
            target[0] += aim[0]
            target[1] += aim[1]
        for k in range(3):
            o[k] = lift_o[k] + (target[k] - lift_o[k]) * move
        # (1 - cos) lifts and lands at zero vertical speed: no step in the knee's velocity.
        lift = cfg.foot_lift * lift_amp * 0.5 * (1.0 - math.cos(2.0 * math.pi * s))
        return self._pushed_off(side, s, lift)

    # ------------------------------------------------------------------ kick
    def _kick_step(self) -> tuple[dict[str, FootTarget], float]:
        cfg = self.kick_config
        self._kick_t += self.dt
        t = self._kick_t
        prev = np.zeros(5)
        values = prev
        for duration, *target in cfg.keyframes:
            target = np.asarray(target)
            if t <= duration:
                values = prev + (target - prev) * smoothstep(t / duration)
                break
            t -= duration
            prev = target
        else:
            self.motion = "stand"
            values = np.zeros(5)
        shift, x, lift, pitch, roll = values
        kick, support = self._kick_leg, ("right" if self._kick_leg == "left" else "left")
        toward_support = -1.0 if support == "right" else 1.0
        feet = self._stand_feet(cfg.leg_height)
        for side in SIDES:
            feet[side].y -= toward_support * shift  # feet move, so the trunk goes over support
        feet[kick].x += x
        feet[kick].z += lift
        feet[kick].pitch = pitch
        feet[support].roll = toward_support * roll
        return feet, 0.0
