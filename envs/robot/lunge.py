"""The one-shot lunge, the paper's step executor (``step_executor="lunge"``).

Part of :class:`~pushbench.envs.robot.motion_engine.MotionEngine`. From standing or a kick
the lunge is a scripted step: shift the trunk over the stance foot, swing the other foot to
the requested offset (re-aimed while it is in the air), hold the wide stance with the hip
strategy, step back and settle, then resume the motion it interrupted. While walking it is
built into the gait instead (:class:`WalkingLunge`). After either, a refractory period
ignores new requests.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from pushbench.envs.robot.foot_target import FootTarget, lerp_foot, smoothstep, swing_foot, unit
from pushbench.envs.robot.hip_strategy import lunge_hip_lean
from pushbench.envs.robot.leg_ik import IKUnreachableError
from pushbench.envs.robot.spec import SIDES


@dataclass
class Lunge:
    """A lunge in progress: the feet it starts from, goes through and returns to."""

    leg: str
    stance: str
    lift_from: FootTarget
    stance_from: FootTarget
    shifted: dict[str, FootTarget]
    target: FootTarget
    back: FootTarget
    lean: float
    resume: tuple
    attitude0: tuple[float, float] | None = None
    direction: tuple[float, float] = (0.0, 0.0)
    unshift_y: float = 0.0  # moves the feet back under a centred trunk
    landed: FootTarget | None = None
    t: float = 0.0


@dataclass
class WalkingLunge:
    """A lunge built into the walking gait: its extra step (m), its direction, its age (s)."""

    offset: tuple[float, float]
    direction: tuple[float, float]
    t: float = 0.0


class LungeExecutor:
    """The lunge: its start, its re-aiming, each period's feet and its end."""

    @property
    def can_lunge(self) -> bool:
        """False while a lunge runs and during the refractory period after it."""
        return self._lunge is None and self.time >= self._refractory_until

    def choose_lunge_leg(self, dy: float, min_lateral: float = 0.01) -> str:
        """The leg that steps for a lateral offset ``dy`` (m): the one on that side; for a
        sagittal step the leg now swinging when walking, else the right one (the paper's
        Fig. 5: pushed backwards, the robot steps back with its right foot)."""
        if abs(dy) > min_lateral:
            return "left" if dy > 0 else "right"
        if self.motion == "walk":
            return "left" if self.phase < 0.5 else "right"
        return "right"

    def start_lunge(self, leg: str, dx: float, dy: float) -> tuple[float, float] | None:
        """Step ``leg`` by (dx, dy) m in the trunk's heading frame, then resume the motion.

        The offset is capped at ``max_offset`` and, if the IK cannot place the foot there, cut
        back along the same direction until it can. Returns the offset carried out, or None
        if a lunge is running or refractory (the request is ignored, not queued).
        """
        if leg not in SIDES:
            raise ValueError(f"lunge leg must be one of {SIDES}, got {leg!r}")
        if not (math.isfinite(dx) and math.isfinite(dy)):
            raise ValueError(f"lunge offset must be finite, got ({dx!r}, {dy!r})")
        if not self.can_lunge:
            return None
        cfg = self.lunge_config
        if self.motion == "walk" and self._amplitude >= 0.5:
            return self._start_walking_lunge(dx, dy)
        stance = "right" if leg == "left" else "left"
        ground = min(f.z for f in self._last_feet.values())
        toward_stance = 1.0 if stance == "left" else -1.0
        # Both feet on the floor, shifted so the trunk sits over the stance foot.
        shifted = {
            side: dataclasses.replace(
                f, z=ground, pitch=0.0, roll=0.0, y=f.y - toward_stance * cfg.shift
            )
            for side, f in self._last_feet.items()
        }
        target, dx, dy = self._capped_target(shifted, leg, stance, dx, dy)
        neutral = self._stand_feet(self.walk_config.leg_height)
        # Where the foot goes back to: beside the stance foot, as in the stand posture.
        back = dataclasses.replace(
            shifted[stance],
            x=shifted[stance].x + neutral[leg].x - neutral[stance].x,
            y=shifted[stance].y + neutral[leg].y - neutral[stance].y,
        )
        resume = (self.motion, tuple(self._target_command), self._walking_requested)
        self._lunge = Lunge(
            leg=leg,
            stance=stance,
            lift_from=dataclasses.replace(self._last_feet[leg]),
            stance_from=dataclasses.replace(self._last_feet[stance]),
            shifted=shifted,
            target=target,
            back=back,
            lean=self._last_lean,
            resume=resume,
            attitude0=self._attitude,
            direction=unit(dx, dy),
            unshift_y=toward_stance * cfg.shift,
        )
        self.motion = "lunge"
        return dx, dy

    def _start_walking_lunge(self, dx: float, dy: float) -> tuple[float, float]:
        """While walking the gait already unloads one leg after the other, so the lunge is
        built into it (both legs step in turn: the requested leg does not matter): for
        ``walk_window`` s the gait walks at its command plus (dx, dy) / t_half (t_half: half
        a stance phase), which puts the footfalls in that window (dx, dy) from where the gait
        would put them and moves the stance foot under the trunk by as much; then the gait
        returns to its command without rate limit."""
        norm = math.hypot(dx, dy)
        cap = self.lunge_config.max_offset
        if norm > cap:
            dx, dy = dx * cap / norm, dy * cap / norm
        self._lunge = WalkingLunge(offset=(dx, dy), direction=unit(dx, dy))
        self.motion = "lunge"
        return dx, dy

    def retarget_lunge(self, dx: float, dy: float) -> tuple[float, float] | None:
        """Move the landing point of the running lunge while its foot is still in the air.

        A reflex re-plans the step as the fall develops (the push may still be acting when
        the lunge is triggered). Same cap as :meth:`start_lunge`; returns the offset now
        targeted, or None when no lunge foot is in the air (the request is then ignored).
        """
        if not (math.isfinite(dx) and math.isfinite(dy)):
            raise ValueError(f"lunge offset must be finite, got ({dx!r}, {dy!r})")
        lg, cfg = self._lunge, self.lunge_config
        if isinstance(lg, WalkingLunge):
            if lg.t >= cfg.walk_window:
                return None
            ux, uy = lg.direction
            length = min(cfg.max_offset, max(0.0, dx * ux + dy * uy))
            lg.offset = (length * ux, length * uy)
            return lg.offset
        if lg is None or lg.t >= cfg.shift_time + 0.8 * cfg.swing_time:
            return None
        # Keep the direction chosen at the trigger (where the push sends the robot) and re-aim
        # only the length: the swing itself tilts the robot sideways, which must not steer
        # the step.
        ux, uy = lg.direction
        length = max(0.0, dx * ux + dy * uy)
        lg.target, dx, dy = self._capped_target(
            lg.shifted, lg.leg, lg.stance, length * ux, length * uy
        )
        return dx, dy

    def _capped_target(
        self, shifted: dict[str, FootTarget], leg: str, stance: str, dx: float, dy: float
    ) -> tuple[FootTarget, float, float]:
        """Landing pose for offset (dx, dy): capped at max_offset, then cut back along the
        same direction until the IK reaches it (0 offset if nothing is reachable)."""
        norm = math.hypot(dx, dy)
        cap = self.lunge_config.max_offset
        if norm > cap:
            dx, dy = dx * cap / norm, dy * cap / norm
        for _ in range(20):
            target = dataclasses.replace(shifted[leg], x=shifted[leg].x + dx, y=shifted[leg].y + dy)
            if self._reachable({leg: target, stance: shifted[stance]}, self._last_lean):
                return target, dx, dy
            dx, dy = 0.8 * dx, 0.8 * dy
        return dataclasses.replace(shifted[leg]), 0.0, 0.0

    def _reachable(self, feet: dict[str, FootTarget], lean: float) -> bool:
        try:
            self.ctrl_from_feet(feet, lean)
        except IKUnreachableError:
            return False
        return True

    def _lunge_step(self) -> tuple[dict[str, FootTarget], float]:
        """One period of the running lunge: its feet and trunk lean."""
        cfg, lg = self.lunge_config, self._lunge
        assert lg is not None
        lg.t += self.dt
        t = lg.t
        if isinstance(lg, WalkingLunge):
            return self._walking_lunge_step(lg)
        if t <= cfg.shift_time:
            # Put both feet down and move the trunk over the stance foot (feet move the other
            # way in the trunk frame), unloading the leg that will step.
            s = smoothstep(t / cfg.shift_time)
            return {
                lg.leg: lerp_foot(lg.lift_from, lg.shifted[lg.leg], s),
                lg.stance: lerp_foot(lg.stance_from, lg.shifted[lg.stance], s),
            }, lg.lean
        t -= cfg.shift_time
        feet = {lg.stance: dataclasses.replace(lg.shifted[lg.stance])}
        if t <= cfg.swing_time:
            foot = swing_foot(lg.shifted[lg.leg], lg.target, t / cfg.swing_time, cfg.lift)
            # Keep the flying sole parallel to the floor as the trunk tilts, so it lands flat
            # instead of on an edge (from the onboard attitude estimate, if the env gives one).
            if self._attitude is not None and lg.attitude0 is not None:
                foot.roll = -(self._attitude[0] - lg.attitude0[0])
                foot.pitch = -(self._attitude[1] - lg.attitude0[1])
            lg.landed = foot
            feet[lg.leg] = foot
            return feet, lg.lean
        t -= cfg.swing_time
        if t <= cfg.hold_time:
            # Over the wide stance: the trunk moves to the middle of the two feet, then back
            # over the stance foot for the step back (both feet move alike: nothing slides).
            feet[lg.leg] = dataclasses.replace(lg.landed)
            u = t / cfg.hold_time
            s = smoothstep(u / 0.4) if u < 0.5 else smoothstep((1.0 - u) / 0.4)
            ddx = -0.5 * (lg.landed.x - lg.shifted[lg.leg].x) * s
            ddy = -0.5 * (lg.landed.y - lg.shifted[lg.leg].y) * s + lg.unshift_y * s
            for f in feet.values():
                f.x += ddx
                f.y += ddy
            return feet, lunge_hip_lean(lg.lean, cfg, self._attitude, lg.attitude0)
        t -= cfg.hold_time
        if t <= cfg.return_time:
            feet[lg.leg] = swing_foot(lg.landed, lg.back, t / cfg.return_time, cfg.lift)
            return feet, lunge_hip_lean(lg.lean, cfg, self._attitude, lg.attitude0)
        t -= cfg.return_time
        neutral = self._stand_feet(self.walk_config.leg_height)
        s = smoothstep(t / cfg.settle_time)
        # Both feet move together: the trunk re-centres over them, nothing slides.
        feet = {
            lg.stance: lerp_foot(lg.shifted[lg.stance], neutral[lg.stance], s),
            lg.leg: lerp_foot(lg.back, neutral[lg.leg], s),
        }
        if t >= cfg.settle_time:
            self._finish_lunge()
        return feet, lg.lean * (1.0 - s)

    def _walking_lunge_step(self, lg: WalkingLunge) -> tuple[dict[str, FootTarget], float]:
        """One period of the gait with the lunge's extra step, for ``walk_window`` s."""
        cfg = self.lunge_config
        feet, lean = self._walk_step(lg.offset)
        if lg.t >= cfg.walk_window:
            self._lunge = None
            self._refractory_until = self.time + cfg.refractory_time
            # The offset feet walk back under the trunk in the next steps: clamp those.
            self._clamp_until = self.time + self.walk_config.period
            self.motion = "walk"
        return feet, lean

    def _finish_lunge(self) -> None:
        lg = self._lunge
        assert lg is not None
        motion, command, walking = lg.resume
        self._lunge = None
        self._refractory_until = self.time + self.lunge_config.refractory_time
        self.motion = "stand"
        self.phase = 0.0
        self._amplitude = 0.0
        self.command = [0.0, 0.0, 0.0]
        for side in SIDES:
            self._offsets[side] = [0.0, 0.0, 0.0]
        if motion == "walk" and walking:
            self.start_walking(tuple(command))
