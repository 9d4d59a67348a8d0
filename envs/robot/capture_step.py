"""The capture-step executor: a step request re-aims the gait's own swing steps.

Part of :class:`~pushbench.envs.robot.motion_engine.MotionEngine` (``step_executor=
"capture"``, see :class:`~pushbench.envs.robot.motion_config.CaptureStepConfig`). A request
starts a recovery (from standing or a kick the gait starts stepping at once); while it
runs, the gait's period calls the hooks below: they speed up the cadence, sweep the stance
foot, aim the swing foot at the capture point, push off the loaded leg, level the flying
foot, pitch the feet on the floor and lean the trunk (the balance strategies), and keep the
feet apart. ``release_time`` after the last request the recovery ends; a recovery from
standing then settles back to the stand posture.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from pushbench.envs.robot.ankle_strategy import ankle_pitch
from pushbench.envs.robot.foot_target import FootTarget, smoothstep, unit
from pushbench.envs.robot.hip_strategy import walking_hip_lean
from pushbench.envs.robot.levelling import levelling_tilt, untilt
from pushbench.envs.robot.spec import SIDES


@dataclass
class Recovery:
    """A capture-step recovery in progress: the latest requested offset (m) and when."""

    offset: tuple[float, float]
    last_request: float
    direction: tuple[float, float] = (0.0, 0.0)
    landed: int = 0  # recovery steps that have touched down
    walking: bool = False  # started while walking (not from standing or a kick)


class CaptureStepExecutor:
    """Capture-step recoveries: their requests, their first step and the gait's hooks."""

    @property
    def recovering(self) -> bool:
        """True from a capture-step request until ``release_time`` after the last one."""
        return self._recovery is not None

    def _request_capture_step(self, dx: float, dy: float) -> None:
        """:meth:`MotionEngine.request_step` for the capture-step executor."""
        cfg = self.capture_config
        norm = math.hypot(dx, dy)
        if norm > cfg.max_offset:
            dx, dy = dx * cfg.max_offset / norm, dy * cfg.max_offset / norm
        if self._recovery is None and self.time < self._refractory_until:
            return
        walking = self.motion == "walk" and not self._stepping_gait and not self._settle
        if self._recovery is None and (self.motion in ("stand", "kick") or self._settle):
            self._start_stepping(dx, dy)
        if self._recovery is None:
            self._recovery = Recovery(
                offset=(dx, dy),
                last_request=self.time,
                direction=unit(dx, dy),
                walking=walking,
            )
        elif self._recovery.walking and self._recovery.landed < cfg.walk_steer_steps:
            rec = self._recovery
            rec.offset, rec.direction, rec.last_request = (dx, dy), unit(dx, dy), self.time
        else:
            # Re-aim the length only, along the direction of the first request: the steps
            # themselves tilt the robot sideways, which must not steer them.
            rec = self._recovery
            ux, uy = rec.direction
            length = max(0.0, dx * ux + dy * uy)
            rec.offset = (length * ux, length * uy)
            rec.last_request = self.time

    def first_step_leg(self, dx: float, dy: float) -> str:
        """The leg that takes the first recovery step from standing for a request (dx, dy).

        The falling side is the request's when its sideways part exceeds ``min_lateral``,
        else the side the trunk rolls to (the onboard attitude estimate against its held
        posture). A request with a sideways part steps out with the leg on that side, the
        one the push loads (its step starts with a push-off, see :class:`CaptureStepConfig`;
        the other leg could only land on the capture point by crossing over), unless it is
        at least ``unloaded_leg_ratio`` times as long backward as sideways: stepping back
        with the loaded leg tips the robot over it, and the unloaded leg still reaches the
        capture point's sagittal line (stopped ``min_width`` short of crossing). A sagittal
        request steps with the unloaded leg, lifting the loaded one would drop the support
        under the capture point. With no lateral sign at all, the right leg (the paper's
        Fig. 5). During a kick the kicking leg steps: it is the unloaded one."""
        if self.motion == "kick":
            return self._kick_leg
        cfg = self.capture_config
        sideways = abs(dy) > cfg.min_lateral
        fall = 0.0  # > 0: falling to the left
        if sideways:
            fall = dy
        elif (err := self._attitude_error()) is not None:
            # roll > 0 lifts the left side: the robot falls to its right
            fall = -err[0]
        if fall == 0.0:
            return "right"
        falling_side = "left" if fall > 0 else "right"
        unloaded = "right" if falling_side == "left" else "left"
        if not sideways or -dx >= cfg.unloaded_leg_ratio * abs(dy):
            return unloaded
        return falling_side

    def _start_stepping(self, dx: float, dy: float) -> None:
        """Enter the gait from standing or a kick with a swing of :meth:`first_step_leg`,
        from where the feet are now, without a weight shift first."""
        cfg = self.walk_config
        leg = self.first_step_leg(dx, dy)
        # The falling-side leg carries the push's weight (never so in a kick: the kicking
        # leg is in the air): its first swing pushes off before it lifts.
        loaded = self.motion != "kick" and abs(dy) > self.capture_config.min_lateral
        loaded = loaded and (dy > 0) == (leg == "left")
        self._push_off_leg = leg if loaded and self.capture_config.push_off_depth > 0 else None
        ground = min(f.z for f in self._last_feet.values())
        spread = self._spread()
        self._settle = None
        for side in SIDES:
            f = self._last_feet[side]
            hx, hy, _ = self.legs[side].hip_tuple
            ny = hy + (spread if side == "left" else -spread)
            self._offsets[side] = [f.x - hx, f.y - ny, 0.0]
            self._lift_offsets[side] = list(self._offsets[side])
        # A foot already in the air (the kick) goes on from its height, not from the floor.
        lifted = min(max(self._last_feet[leg].z - ground, 0.0), cfg.foot_lift)
        s0 = math.acos(1.0 - 2.0 * lifted / cfg.foot_lift) / (2.0 * math.pi) if lifted else 0.0
        start = (0.0 if leg == "left" else 0.5) + s0 * cfg.swing_fraction
        # Just before ``start``: the next period's phase advance is the lift-off.
        self.phase = (start - 1e-9) % 1.0
        self._stepping_gait = True
        self.motion = "walk"
        self._walking_requested = False
        self._stop_countdown = 0.0
        self._target_command = [0.0, 0.0, 0.0]
        self.command = [0.0, 0.0, 0.0]

    def _update_recovery(self) -> None:
        rec, cfg = self._recovery, self.capture_config
        if rec is None:
            return
        quiet = self.time - rec.last_request >= cfg.release_time
        if not quiet and not (rec.landed >= cfg.max_steps):
            return
        self._recovery = None
        self._clamp_until = self.time + self.walk_config.period
        self._refractory_until = self.time + cfg.refractory_time

    def _settle_feet(self) -> dict[str, FootTarget]:
        """Standing after a recovery: the feet from where the steps put them back to the
        stand posture over ``settle_time`` (trunk-frame motion of both feet alike)."""
        assert self._settle is not None
        t0, offsets = self._settle
        s = smoothstep((self.time - t0) / self.capture_config.settle_time)
        feet = self._stand_feet(self.walk_config.leg_height)
        for side in SIDES:
            feet[side].x += offsets[side][0] * (1.0 - s)
            feet[side].y += offsets[side][1] * (1.0 - s)
        if s >= 1.0:
            self._settle = None
        return feet

    # ------------------------------------------------------------------ the gait's hooks
    def _cadence(self) -> float:
        """The gait's step-frequency factor: ``cadence`` during a recovery."""
        return self.capture_config.cadence if self._recovery is not None else 1.0

    def _swept_offset(self) -> tuple[float, float] | None:
        """The part of the recovery's offset (m) the stance foot sweeps under the trunk
        (``sweep`` of it, walked at as an extra step); None without a recovery."""
        rec = self._recovery
        if rec is None:
            return None
        sweep = self.capture_config.sweep
        return (rec.offset[0] * sweep[0], rec.offset[1] * sweep[1])

    def _settle_if_landed(self) -> dict[str, FootTarget] | None:
        """Recovered from standing: once no foot is in the air, stand where the feet are
        and re-centre the trunk over them (both feet move alike: nothing slides); the
        period's feet then, else None (the gait goes on)."""
        if not (self._stepping_gait and self._recovery is None):
            return None
        cfg = self.walk_config
        if not all(
            (self.phase - (0.0 if side == "left" else 0.5)) % 1.0 >= cfg.swing_fraction
            for side in SIDES
        ):
            return None
        self._stepping_gait = False
        self._push_off_leg = None  # (its swing may land in this very period)
        self._settle = (self.time, {sd: list(o) for sd, o in self._offsets.items()})
        for side in SIDES:
            self._offsets[side] = [0.0, 0.0, 0.0]
        self.motion = "stand"
        self.phase = 0.0
        return self._settle_feet()

    def _taking_recovery_steps(self) -> bool:
        """True while the gait's steps are a recovery's (walking or from standing)."""
        return self._recovery is not None or self._stepping_gait

    def _swing_aim(
        self, side: str, s: float, lift_off: bool, spread: float, base_y: float
    ) -> tuple[float, float] | None:
        """The recovery's offset (m) added to the landing place of ``side``'s swing, ``s``
        of the way through it (``lift_off``: its first period in the air, which forgets
        the last swing's aim); re-aimed until ``retarget_until``, then held."""
        if lift_off:
            self._swing_target[side] = None
        rec = self._recovery
        if rec is not None and s <= self.capture_config.retarget_until:
            sweep = self.capture_config.sweep
            rest = (rec.offset[0] * (1.0 - sweep[0]), rec.offset[1] * (1.0 - sweep[1]))
            self._swing_target[side] = self._landing_offset(side, rest, spread, base_y)
        return self._swing_target[side]

    def _pushed_off(self, side: str, s: float, lift: float) -> float:
        """The swing's ``lift`` (m) less the push-off of the loaded leg's first swing."""
        if side == self._push_off_leg:
            lift -= self._push_off(s)
        return lift

    def _foot_down(self, side: str, landed: bool) -> None:
        """``side`` is on the floor this period (``landed``: it touched down in it): its
        push-off swing is over, and a recovery step has landed."""
        if side == self._push_off_leg:
            self._push_off_leg = None  # its one push-off swing has landed
        rec = self._recovery
        if rec is not None and landed:
            rec.landed += 1  # a recovery step has touched down

    def _balanced_foot(self, foot: FootTarget, lift: float) -> FootTarget:
        """A recovery step's foot with the balance strategies: a foot in the air levelled,
        one on the floor (a push-off presses into it) pitched by the ankle strategy."""
        if lift > 0.0:
            tilt = levelling_tilt(self.capture_config, self._attitude_error())
            if tilt is not None:
                return untilt(foot, *tilt)
            return foot
        foot.pitch += ankle_pitch(self.capture_config, self._attitude_error())
        return foot

    def _recovery_lean(self, lean: float) -> float:
        """The gait's trunk ``lean`` with a walking recovery's hip strategy."""
        rec = self._recovery
        if rec is not None and rec.walking:
            lean -= walking_hip_lean(self.capture_config, self._attitude_error())
        return lean

    def _push_off(self, s: float) -> float:
        """How far (m) the push-off lowers the foot target at swing fraction ``s``: a sine
        bump of ``push_off_depth`` over the first ``push_off_fraction`` of the swing (the
        target goes back up to the swing's lift from there on)."""
        cc = self.capture_config
        if s >= cc.push_off_fraction:
            return 0.0
        return cc.push_off_depth * math.sin(math.pi * s / cc.push_off_fraction)

    def _landing_offset(
        self, side: str, offset: tuple[float, float], spread: float, base_y: float
    ) -> tuple[float, float]:
        """A recovery step's offset for the swinging ``side`` (landing at ``base_y`` + its
        y without it), cut sideways so that its sole stays ``min_width`` from the other
        (stance) foot: the legs never cross."""
        dx, dy = offset
        other = "right" if side == "left" else "left"
        ny = {
            sd: self.legs[sd].hip_tuple[1] + (spread if sd == "left" else -spread) for sd in SIDES
        }
        gap = self.capture_config.min_width - (ny["left"] - ny["right"])
        other_y = self._offsets[other][1] - base_y
        if side == "left":
            dy = max(dy, other_y + gap)
        else:
            dy = min(dy, other_y - gap)
        return dx, dy

    def _keep_feet_apart(self, feet: dict[str, FootTarget], swinging: list[str]) -> None:
        """Recovery steps sweep the stance foot sideways too: whenever that brings the soles
        closer than ``min_width``, the swinging foot (both, half each, in double support)
        moves out, in its target and in the gait's offsets (legs never cross or collide)."""
        short = self.capture_config.min_width - (feet["left"].y - feet["right"].y)
        if short <= 0.0:
            return
        movers = swinging or list(SIDES)
        for side in movers:
            shift = short / len(movers) * (1.0 if side == "left" else -1.0)
            feet[side].y += shift
            self._offsets[side][1] += shift
