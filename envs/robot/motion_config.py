"""Parameters of the open-loop motions, as data (one frozen dataclass per motion)."""

from __future__ import annotations

from dataclasses import dataclass, fields

from pushbench.envs.validation import check_fields

CONTROL_DT = 0.01
"""Control period (s): the paper's delta t, one IMU sample and one set of joint targets."""


# Callers run check_fields first, so the values compared here are finite real numbers.
def _check_positive(obj: object, *names: str) -> None:
    for name in names:
        value = getattr(obj, name)
        if not value > 0:
            raise ValueError(f"{type(obj).__name__}.{name} must be > 0, got {value!r}")


def _check_range(obj: object, name: str, low: float, high: float) -> None:
    value = getattr(obj, name)
    if not low <= value <= high:
        raise ValueError(f"{type(obj).__name__}.{name} must be in [{low}, {high}], got {value!r}")


def _check_non_negative(obj: object, *names: str) -> None:
    for name in names:
        _check_range(obj, name, 0.0, float("inf"))


@dataclass(frozen=True)
class WalkConfig:
    """The omnidirectional walk: parametric foot trajectories in the trunk frame.

    The gait cycle has two steps; each leg swings for ``swing_fraction`` of the cycle, so the
    rest is double support. The trunk sways laterally over the stance foot; a stance foot moves
    backwards relative to the trunk at the commanded velocity, which is what carries the robot
    forward, and the swing foot lands half a stance stride ahead of neutral.
    """

    step_frequency: float = 2.35  # gait cycles per second (two steps per cycle)
    swing_fraction: float = 0.275  # of the cycle, per leg
    foot_lift: float = 0.0325  # m, swing foot apex height
    swing_ground_margin: float = 0.085  # of the swing, at each end, with no horizontal motion
    lateral_sway: float = 0.0035  # m, trunk sway amplitude (feet move the other way)
    foot_spread: float = 0.02  # m, each foot outwards of the hip point (clearance)
    leg_height: float = 0.25  # m, hip point to sole while walking (bent knees)
    trunk_lean: float = 0.073  # rad, constant forward lean while walking
    lean_per_vx: float = 0.13  # rad per m/s, extra lean in the walking direction
    start_cycles: float = 1.0  # cycles to ramp sway and lift in (and out when stopping)
    accel_limit: tuple[float, float, float] = (0.4, 0.3, 1.5)  # vx, vy (m/s^2), yaw (rad/s^2)
    vx_range: tuple[float, float] = (-0.15, 0.2)  # m/s
    vy_range: tuple[float, float] = (-0.08, 0.08)  # m/s
    yaw_rate_range: tuple[float, float] = (-0.8, 0.8)  # rad/s
    # Combined commands: sum over axes of (component / its range end)^2 at most this. Each
    # axis alone may reach its range end; fast forward walking with a sideways or turning
    # part as well is where the open-loop gait stops being stable (docs/tuning.md).
    combined_limit: float = 1.5

    def __post_init__(self) -> None:
        check_fields(self)
        _check_positive(self, "leg_height", "start_cycles", "combined_limit")
        # At most 10 cycles/s: every swing then lasts a few control periods (at 50 the
        # 10 ms phase step would alias the gait).
        _check_range(self, "step_frequency", 1e-3, 10.0)
        _check_range(self, "swing_fraction", 0.05, 0.5)
        _check_range(self, "swing_ground_margin", 0.0, 0.4)
        _check_non_negative(self, "foot_lift", "lateral_sway", "foot_spread")
        if not all(a > 0 for a in self.accel_limit):
            raise ValueError(
                f"WalkConfig.accel_limit must be 3 rates > 0 (vx, vy m/s^2, yaw rad/s^2), "
                f"got {self.accel_limit!r}"
            )
        for f in fields(self):
            if f.name.endswith("_range"):
                low, high = getattr(self, f.name)
                if not low <= 0.0 <= high:
                    raise ValueError(
                        f"WalkConfig.{f.name} must be (min, max) with min <= 0 <= max, got "
                        f"{(low, high)}"
                    )

    @property
    def period(self) -> float:
        """Gait cycle duration (s)."""
        return 1.0 / self.step_frequency

    def check_command(self, vx: float, vy: float, yaw_rate: float) -> None:
        """Raise ``ValueError`` if a command is outside the engine's declared limits."""
        load = 0.0
        for name, value, (low, high) in (
            ("vx", vx, self.vx_range),
            ("vy", vy, self.vy_range),
            ("yaw_rate", yaw_rate, self.yaw_rate_range),
        ):
            if not low <= value <= high:
                raise ValueError(
                    f"walk command {name}={value!r} is outside the engine's limits "
                    f"[{low}, {high}] ({'rad/s' if name == 'yaw_rate' else 'm/s'})"
                )
            end = high if value > 0 else low
            load += (value / end) ** 2 if end else 0.0
        if load > self.combined_limit + 1e-9:
            raise ValueError(
                f"walk command ({vx!r}, {vy!r}, {yaw_rate!r}) combines too much: the sum of "
                f"(component / limit)^2 is {load:.3f} > combined_limit {self.combined_limit}"
            )


@dataclass(frozen=True)
class KickConfig:
    """A scripted kick: shift onto the support leg, lift, wind up, kick, return, shift back.

    ``keyframes`` are (duration s, trunk shift over the support foot m, kick foot x m, kick
    foot lift m, kick foot pitch rad, support foot roll rad); the engine interpolates them with
    smoothstep. The support-foot roll pre-tilts the support leg against the servos' compliance
    under the whole body's weight, so the trunk stays upright on one leg.
    """

    leg_height: float = 0.25
    keyframes: tuple[tuple[float, float, float, float, float, float], ...] = (
        (0.9, 0.045, 0.0, 0.0, 0.0, 0.0),  # shift the trunk over the support foot
        (0.4, 0.058, 0.0, 0.04, 0.0, 0.04),  # lift the kicking foot
        (0.3, 0.058, -0.04, 0.045, 0.15, 0.04),  # wind up
        (0.15, 0.058, 0.09, 0.045, -0.1, 0.04),  # kick
        (0.4, 0.058, 0.0, 0.04, 0.0, 0.04),  # retract
        (0.4, 0.045, 0.0, 0.0, 0.0, 0.0),  # put the foot down
        (1.2, 0.0, 0.0, 0.0, 0.0, 0.0),  # shift back to both feet
    )

    def __post_init__(self) -> None:
        check_fields(self)
        _check_positive(self, "leg_height")
        for i, kf in enumerate(self.keyframes):
            if len(kf) != 6 or not kf[0] > 0:
                raise ValueError(
                    f"KickConfig.keyframes[{i}] = {kf!r}: "
                    "need (duration > 0, shift, x, lift, pitch, roll)"
                )

    @property
    def duration(self) -> float:
        return sum(kf[0] for kf in self.keyframes)


@dataclass(frozen=True)
class LungeConfig:
    """The lunge step of the paper's §4, as the motion engine carries it out.

    On a trigger both feet go to the floor and the trunk shifts ``shift`` m towards the stance
    foot (``shift_time``), unloading the stepping leg; the stepping foot is lifted, moved by
    the requested horizontal offset and put down (``swing_time``); the robot holds the wide
    stance (``hold_time``), steps the foot back beside the stance foot (``return_time``),
    re-centres the trunk over both feet (``settle_time``) and resumes its motion. The trunk
    keeps the lean it had until the settle, so the trigger itself does not pitch it.
    ``max_offset`` caps the step (m), and the leg's reach caps it further; for
    ``refractory_time`` after the end no new lunge starts.

    While walking, the lunge is built into the gait instead (``walk_window``): for that long
    the gait runs at its command plus offset / (half a stance phase), not rate-limited, which
    lands its footfalls the offset further and moves the stance foot under the trunk; the
    walk then goes on at its own command. The burst is far beyond the walk's own velocity
    limits (3 cm is 0.2 m/s): it is meant for a robot already falling that way, and an
    unprovoked one of 5 cm or more can topple a robot walking undisturbed.
    """

    shift_time: float = 0.04
    shift: float = 0.02
    swing_time: float = 0.16
    lift: float = 0.03
    hold_time: float = 0.5
    return_time: float = 0.25
    settle_time: float = 0.3
    refractory_time: float = 0.3
    walk_window: float = 0.3  # s, length of a lunge built into the walking gait
    max_offset: float = 0.1
    hip_gain: float = 1.0  # rad of hip lean per rad of trunk pitch error (hold, step back)
    max_hip_lean: float = 0.4  # rad

    def __post_init__(self) -> None:
        check_fields(self)
        _check_positive(
            self,
            "shift_time",
            "swing_time",
            "lift",
            "hold_time",
            "return_time",
            "settle_time",
            "max_offset",
            "walk_window",
        )
        if not self.shift >= 0:
            raise ValueError(f"LungeConfig.shift must be >= 0 m, got {self.shift!r}")
        if not self.refractory_time >= 0:
            raise ValueError(
                f"LungeConfig.refractory_time must be >= 0 s, got {self.refractory_time!r}"
            )

    @property
    def duration(self) -> float:
        """From trigger to resuming the motion (s)."""
        return (
            self.shift_time + self.swing_time + self.hold_time + self.return_time + self.settle_time
        )


STEP_EXECUTORS: tuple[str, ...] = ("capture", "lunge")
"""How the engine carries out a step request: ``"capture"`` (the gait's own swing step,
re-aimed every period; from standing an immediate step) or ``"lunge"`` (the paper's literal
one-shot lift–move–place lunge, :class:`LungeConfig`)."""


@dataclass(frozen=True)
class CaptureStepConfig:
    """The capture-step controller: recovery steps are the gait's own swing steps.

    Every control period a step request (dx, dy) re-aims the recovery: the footfalls land
    (dx, dy) from where the gait would put them, and the part ``sweep`` of it (per axis) is
    also swept by the stance foot, so the trunk keeps travelling over the new foot instead of
    being stopped by a stiff, position-controlled leg (a swept step is a velocity burst of
    offset / half a stance phase, like walking out of the push; ``sweep = 0`` only moves the
    landing point). From standing or a kick the direction is fixed by the first request and
    only the length is re-aimed (the steps themselves tilt the robot sideways, which must not
    steer them). Walking, the requests re-aim the direction too until ``walk_steer_steps``
    recovery steps have landed: the gait's own sway is in the capture-point estimate the
    trigger fires on, so its first direction can be far off the push's, and it comes right
    as the push's part of it grows.

    From standing or kicking the stepping starts at once, no weight shift first, with the leg
    ``MotionEngine.first_step_leg`` picks (the kicking leg in a kick): the leg on the falling
    side for a request with a sideways part, unless it is at least ``unloaded_leg_ratio``
    times as long backward as sideways; the unloaded leg for that backward one and for a
    sagittal request. The falling-side leg carries the push's weight, so its step starts
    with a push-off: over the first ``push_off_fraction`` of the swing its foot target goes
    down by up to ``push_off_depth`` (a sine bump) before it lifts. The leg extends against
    the floor, which throws the trunk toward the other foot and unloads it; lifting a loaded
    foot without it only rolls the trunk onto that side. ``release_time`` after the last
    request, or once ``max_steps`` recovery steps have landed, the recovery ends: the next
    swings land where the gait puts them, a robot that was standing puts its feet down and
    re-centres its trunk over them (``settle_time``), and for ``refractory_time`` no new
    recovery starts.

    The swing foot is placed in the gravity-levelled frame: the parts ``level_gain`` of the
    trunk's roll and ``level_pitch_gain`` of its pitch away from its held posture (the
    onboard estimate, taken ``attitude_lead_s`` ahead along its filtered rate by
    :class:`~pushbench.envs.robot.step_controller.StepController`, minus its running mean
    over ``level_time_constant``) are rotated out of the swing foot's pose. A trunk pitched
    by θ carries a foot held in the trunk frame ``leg_height·sin θ`` back (5 cm at 0.2 rad).
    Two strategies act on the trunk's pitch away from its held posture during a recovery:
    walking, the trunk bends at the hips against it (``walk_hip_gain``, capped at
    ``max_walk_hip_lean``; pitched back, it leans forward), whose reaction on the feet pushes
    the centre of mass back toward the support while the step is in the air; and from
    standing, walking or a kick, each foot on the floor is pitched against it, in the trunk
    frame (``ankle_gain``; pitched back, its toes are raised), which with the sole on the
    floor turns the leg, and the body on it, back toward upright about the ankle.

    Fields (unit; allowed values; every number finite):

    * ``max_offset`` (m; > 0): the largest step offset; a longer request is scaled down to it
      (the leg's reach may cut it further).
    * ``min_width`` (m; > 0): the least sideways distance between the sole centres; landing
      points are cut sideways to keep it, so the legs never cross.
    * ``sweep`` ((x, y), of the offset; each in [0, 1]): the part of the offset the stance
      foot sweeps as well (0: only the landing point moves).
    * ``retarget_until`` (of the swing; [0, 1]): landing points are re-aimed until this part
      of each swing.
    * ``cadence`` (x the gait's phase rate; [0.5, 3]): the gait phase's speed while
      recovering.
    * ``release_time`` (s; > 0): the recovery ends this long after the last request.
    * ``max_steps`` (int; >= 1): the recovery ends once this many recovery steps have landed.
    * ``refractory_time`` (s; >= 0): after a recovery, no new one starts for this long.
    * ``settle_time`` (s; > 0): a robot recovered from standing re-centres its trunk over its
      feet over this long.
    * ``min_lateral`` (m; >= 0): a request's sideways part above this makes it sideways when
      the first leg is picked.
    * ``level_gain`` (of the trunk's roll; [0, 1.5]): the part of the roll taken out of the
      swing foot's pose.
    * ``level_pitch_gain`` (of the trunk's pitch; [0, 1.5]): the same for the pitch.
    * ``level_time_constant`` (s; > 0): the running mean of the attitude the motion holds.
    * ``unloaded_leg_ratio`` (|dx| / |dy|; > 0): from standing, a request at least this many
      times as long backward as sideways steps with the unloaded leg.
    * ``push_off_depth`` (m; [0, 0.1]): how far the loaded leg's foot target goes down before
      its first step (0: no push-off).
    * ``push_off_fraction`` (of that swing; (0, 1)): the push-off's length.
    * ``attitude_lead_s`` (s; [0, 0.2]): how far ahead along its filtered rate the attitude
      estimate is predicted (during a push the fixed-point filter's angle trails the
      trunk's).
    * ``walk_steer_steps`` (int; >= 0): walking, the recovery steps whose direction follows
      the requests (0: the first request's direction throughout).
    * ``walk_hip_gain`` (rad of hip lean per rad of trunk pitch; [0, 2]): the hip strategy,
      walking recoveries only (a recovery from standing keeps its lean; 0: off).
    * ``max_walk_hip_lean`` (rad; [0, 0.6]): the hip lean's cap.
    * ``ankle_gain`` (rad of stance-foot pitch per rad of trunk pitch; [0, 2]): the ankle
      strategy, every recovery (0: off).

    How the kid-size defaults (these) and the teen-size ones were chosen, with the commands,
    the split and the figures: ``docs/tuning.md``.
    """

    max_offset: float = 0.1  # m
    min_width: float = 0.08  # m, sole centres sideways (the soles are 0.072 m wide)
    sweep: tuple[float, float] = (1.0, 1.0)  # (x, y) part of the offset the stance sweeps
    retarget_until: float = 0.8  # of the swing
    cadence: float = 1.0
    release_time: float = 0.3  # s
    max_steps: int = 8  # recovery steps per recovery
    refractory_time: float = 0.3  # s after a recovery before the next one can start
    settle_time: float = 0.6  # s, a robot recovered from standing re-centres over its feet
    min_lateral: float = 0.01  # m, a request's sideways part that picks the first leg
    level_gain: float = 0.5  # of the trunk's roll (onboard estimate) taken out of the swing foot
    level_pitch_gain: float = 0.75  # of its pitch, the same
    level_time_constant: float = 0.5  # s, running mean of the attitude the motion holds
    unloaded_leg_ratio: float = 1.0  # from standing, backward |dx| >= this x |dy|: unloaded leg
    push_off_depth: float = 0.04  # m, the loaded leg's push-off before its first step (0: off)
    push_off_fraction: float = 0.5  # of that swing, the push-off's length
    attitude_lead_s: float = 0.04  # s, the attitude estimate predicted ahead along its rate
    walk_steer_steps: int = 8  # walking: recovery steps whose direction follows the requests
    walk_hip_gain: float = 0.25  # rad of lean per rad of trunk pitch, walking recoveries
    max_walk_hip_lean: float = 0.4  # rad, its cap
    ankle_gain: float = 0.5  # rad of stance-foot pitch per rad of trunk pitch, recoveries

    def __post_init__(self) -> None:
        check_fields(self)
        _check_positive(self, "max_offset", "min_width", "cadence", "release_time")
        _check_range(self, "retarget_until", 0.0, 1.0)
        _check_range(self, "cadence", 0.5, 3.0)
        _check_range(self, "level_gain", 0.0, 1.5)
        _check_range(self, "level_pitch_gain", 0.0, 1.5)
        if len(self.sweep) != 2:
            raise ValueError(f"CaptureStepConfig.sweep must be (x, y), got {self.sweep!r}")
        for v in self.sweep:
            if not 0.0 <= v <= 1.0:
                raise ValueError(
                    f"CaptureStepConfig.sweep must be (x, y) in [0, 1], got {self.sweep!r}"
                )
        _check_positive(self, "level_time_constant", "unloaded_leg_ratio")
        _check_range(self, "push_off_depth", 0.0, 0.1)
        if not 0.0 < self.push_off_fraction < 1.0:
            raise ValueError(
                "CaptureStepConfig.push_off_fraction must be in (0, 1) of the swing, got "
                f"{self.push_off_fraction!r}"
            )
        _check_range(self, "attitude_lead_s", 0.0, 0.2)
        _check_range(self, "walk_hip_gain", 0.0, 2.0)
        _check_range(self, "max_walk_hip_lean", 0.0, 0.6)
        _check_range(self, "ankle_gain", 0.0, 2.0)
        if not (isinstance(self.walk_steer_steps, int) and self.walk_steer_steps >= 0):
            raise ValueError(
                "CaptureStepConfig.walk_steer_steps must be an int >= 0, got "
                f"{self.walk_steer_steps!r}"
            )
        if not (isinstance(self.max_steps, int) and self.max_steps >= 1):
            raise ValueError(
                f"CaptureStepConfig.max_steps must be an int >= 1, got {self.max_steps!r}"
            )
        _check_positive(self, "settle_time")
        if not self.refractory_time >= 0:
            raise ValueError(
                f"CaptureStepConfig.refractory_time must be >= 0 s, got {self.refractory_time!r}"
            )
        if not self.min_lateral >= 0:
            raise ValueError(
                f"CaptureStepConfig.min_lateral must be >= 0 m, got {self.min_lateral!r}"
            )
