"""The paper's instability classifier (Radkhah et al., CLAWAR 2010, §3 and the §5.2 memory).

Per axis (roll, pitch) the classifier forms the *instability measure*

    L = α_Φ·Φ + α_ω·ω                                  (§3.1)

from the filtered angle Φ and rate ω. With α_Φ = 1 and α_ω = τ seconds, L is "the angle in τ
seconds if the rate held", which is why it runs ahead of the attitude in the paper's Fig. 4.
An *adaptive neutral position* follows L as an exponential moving average

    N_L,i = (1 − β)·N_L,i−1 + β·L_i,   N_L,0 = 0        (§3.2)

so that a held posture (the walking lean, a miscalibrated accelerometer as in Fig. 3) becomes
the new neutral: only the *deviation* D = L − N_L is bounded. Its time constant is δt/β
(≈ 0.2 s for β = 0.05 at δt = 10 ms: a constant offset is 90 % absorbed after 0.45 s, the
paper's "after only half a second").

Bounds (§3.3): per axis on |D| (the paper's L ∈ [L_min, L_max]), and on the trajectory vector
(D_roll, D_pitch) with a bound that depends on its angle θ to the viewing direction (0, 1):
an ellipse with semi-axes (lateral, sagittal), the sagittal semi-axis being the forward or
the backward one depending on the sign of D_pitch,

    bound(θ) = 1 / sqrt((sin θ / lateral)² + (cos θ / sagittal)²),

so the bound changes smoothly with the direction and is higher sideways (the robot "tends to
tilt faster forwards than to fall over to its sides").

Frame and signs (checked against the env by ``tests/test_classifier.py``): roll is positive
with the left side up, pitch positive nose down
(:func:`pushbench.envs.sensing.imu.attitude_ground_truth`).
A robot falling *forward* has D_pitch > 0, one falling to its *left* has D_roll < 0. In the
paper's bird's-eye plot (x = L_roll, y = L_pitch, the robot looking along +y) +x is therefore
the robot's right, and the fall direction in the heading frame (degrees counter-clockwise from
forward, 0 forward, 90 left, as in :class:`~pushbench.envs.disturbances.events.Push`) is
``atan2(−D_roll, D_pitch)``.

The classifier is pure Python on floats: it runs every 10 ms inside rollouts, where numpy's
per-call overhead would dominate a handful of multiplications.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, fields

from pushbench.baselines.policy_api import DetectorOutput

AXES: tuple[str, str] = ("roll", "pitch")
PAPER_DT = 0.01


def _err(name: str, value: object, allowed: str) -> ValueError:
    return ValueError(f"ClassifierParams.{name} must be {allowed}, got {value!r}")


def _positive(name: str, value: object, allow_inf: bool = False) -> float:
    ok = isinstance(value, int | float) and not isinstance(value, bool) and value > 0
    ok = ok and (math.isfinite(value) or (allow_inf and value == math.inf))
    if not ok:
        raise _err(name, value, "a number in (0, inf]" if allow_inf else "a finite number > 0")
    return float(value)


def _pair(name: str, value: object, allow_zero: bool) -> tuple[float, float]:
    allowed = "a (roll, pitch) pair of finite numbers " + (">= 0" if allow_zero else "> 0")
    try:
        a, b = value  # type: ignore[misc]
    except (TypeError, ValueError):
        raise _err(name, value, allowed) from None
    out = []
    for v in (a, b):
        if not (isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)):
            raise _err(name, value, allowed)
        if v < 0 or (v == 0 and not allow_zero):
            raise _err(name, value, allowed)
        out.append(float(v))
    return out[0], out[1]


@dataclass(frozen=True)
class ClassifierParams:
    """Weights, neutral rate, bounds and memory of :class:`InstabilityClassifier`.

    Angles in rad, rates in rad/s, so with α_Φ = 1 the measure L and its deviation D are in
    rad and every bound is in rad. The bounds are ``pushbench tune-classifier``'s choice on
    the training split only; β is not tuned, it is fixed by the Fig. 3 requirement (the
    command, the rule it chose by and the figures: ``docs/tuning.md``).

    Scaling every bound by ``s`` is the same as alarming at ``score > s`` (without memory),
    which is how the ROC sweeps the threshold.
    """

    alpha_phi: tuple[float, float] = (1.0, 1.0)
    """α_Φ per axis (roll, pitch), dimensionless: the weight of the angle in L."""
    alpha_omega: tuple[float, float] = (0.2, 0.1)
    """α_ω per axis (roll, pitch) in s: the look-ahead of L (L ≈ Φ + α_ω·ω for α_Φ = 1);
    0.1-0.3 s is about the time a push leaves before the robot is past saving."""
    beta: float = 0.05
    """β of the adaptive neutral, per step, in [0, 1]: time constant δt/β (0.2 s at 10 ms),
    so a constant offset is 90 % absorbed after ≈ 0.45 s (Fig. 3). 0 freezes the neutral at
    0 (absolute bounds), 1 makes it follow L exactly (nothing ever alarms)."""
    roll_bound: float = math.inf
    """rad, per-axis bound on |D_roll| (the paper's §3.1 [L_min, L_max]); ``inf`` = off."""
    pitch_bounds: tuple[float, float] = (math.inf, math.inf)
    """rad, per-axis bounds on D_pitch (forward: D_pitch > 0, backward: −D_pitch); ``inf`` =
    off. The defaults leave the axes to the vector bound, which already bounds each axis at
    its semi-axis and also catches diagonal falls."""
    lateral_bound: float = 0.3597
    """rad, semi-axis of the vector bound sideways (on D_roll): higher than the sagittal ones
    because the robot tilts more slowly to its sides (§3.3)."""
    forward_bound: float = 0.2398
    """rad, semi-axis of the vector bound forward (D_pitch > 0)."""
    backward_bound: float = 0.2997
    """rad, semi-axis of the vector bound backward (D_pitch < 0)."""
    memory: bool = False
    """The §5.2 extension, off by default: "an unstable attitude should be rated more
    critical, the longer it is taken up"."""
    memory_fraction: float = 0.5
    """Memory integrates the excess of the vector ratio |D|/bound(θ) over this fraction."""
    memory_gain: float = 5.0
    """1/s: score += memory_gain × the leaky integral (s) of that excess."""
    memory_time_constant_s: float = 0.3
    """s, leak of the memory integral, so an old excursion is forgotten."""

    def __post_init__(self) -> None:
        """Validate every field; the message names the field, its value and what is allowed."""
        object.__setattr__(self, "alpha_phi", _pair("alpha_phi", self.alpha_phi, True))
        object.__setattr__(self, "alpha_omega", _pair("alpha_omega", self.alpha_omega, True))
        if all(a == 0 for a in (*self.alpha_phi, *self.alpha_omega)):
            raise _err("alpha_phi", self.alpha_phi, "non-zero on some axis with alpha_omega")
        b = self.beta
        if not (isinstance(b, int | float) and not isinstance(b, bool) and 0.0 <= b <= 1.0):
            raise _err("beta", b, "a number in [0, 1]")
        object.__setattr__(self, "beta", float(b))
        object.__setattr__(self, "roll_bound", _positive("roll_bound", self.roll_bound, True))
        try:
            fwd, back = self.pitch_bounds
        except (TypeError, ValueError):
            raise _err("pitch_bounds", self.pitch_bounds, "a (forward, backward) pair") from None
        object.__setattr__(
            self,
            "pitch_bounds",
            (_positive("pitch_bounds", fwd, True), _positive("pitch_bounds", back, True)),
        )
        for name in ("lateral_bound", "forward_bound", "backward_bound"):
            object.__setattr__(self, name, _positive(name, getattr(self, name)))
        if not isinstance(self.memory, bool):
            raise _err("memory", self.memory, "True or False")
        m = self.memory_fraction
        if not (isinstance(m, int | float) and not isinstance(m, bool) and 0.0 <= m < 1.0):
            raise _err("memory_fraction", m, "a number in [0, 1)")
        if not (isinstance(self.memory_gain, int | float) and self.memory_gain >= 0):
            raise _err("memory_gain", self.memory_gain, "a finite number >= 0")
        if not math.isfinite(self.memory_gain):
            raise _err("memory_gain", self.memory_gain, "a finite number >= 0")
        _positive("memory_time_constant_s", self.memory_time_constant_s)

    def scaled(self, s: float) -> ClassifierParams:
        """These parameters with every bound multiplied by ``s`` (> 0): the ROC's knob."""
        s = _positive("scaled(s)", s)
        kw = {f.name: getattr(self, f.name) for f in fields(self)}
        kw["roll_bound"] *= s
        kw["pitch_bounds"] = (self.pitch_bounds[0] * s, self.pitch_bounds[1] * s)
        for name in ("lateral_bound", "forward_bound", "backward_bound"):
            kw[name] *= s
        return ClassifierParams(**kw)

    def vector_bound(self, d_roll: float, d_pitch: float) -> float:
        """rad: the direction-dependent bound on |(D_roll, D_pitch)| along that vector.

        The ellipse with semi-axes ``lateral_bound`` (on D_roll) and ``forward_bound`` /
        ``backward_bound`` (on D_pitch, by its sign): a smooth function of the angle θ to the
        viewing direction (continuous also across θ = ±90°, where both halves meet at
        ``lateral_bound``). A zero vector gets the lateral bound (any value would do).
        """
        mag = math.hypot(d_roll, d_pitch)
        if mag == 0.0:
            return self.lateral_bound
        sag = self.forward_bound if d_pitch >= 0.0 else self.backward_bound
        s, c = d_roll / mag, d_pitch / mag  # sin θ, cos θ
        return 1.0 / math.sqrt((s / self.lateral_bound) ** 2 + (c / sag) ** 2)


def fall_direction_deg(d_roll: float, d_pitch: float) -> float:
    """Heading-frame direction (deg in [0, 360), 0 forward, 90 left) the robot falls towards,
    from the roll and pitch deviations (roll > 0 = left side up = falling right, pitch > 0 =
    nose down = falling forward); NaN for a zero vector (no direction)."""
    if d_roll == 0.0 and d_pitch == 0.0:
        return math.nan
    return math.degrees(math.atan2(-d_roll, d_pitch)) % 360.0


class InstabilityClassifier:
    """The paper's classifier, one :meth:`update` per filtered IMU sample.

    ``score = max(|D_roll|/roll_bound, D_pitch/pitch_bound(sign), |D|/vector_bound(θ))``
    (+ the memory term when enabled); ``unstable = score > 1``; ``direction_deg`` from the
    deviation vector; ``intensity = |D|/vector_bound(θ)``. After each update the attributes
    ``L``, ``neutral``, ``deviation`` (each a ``(roll, pitch)`` tuple), ``memory_integral``
    and ``last`` (the :class:`DetectorOutput`) describe that step, for plots and logs.
    """

    def __init__(self, params: ClassifierParams | None = None, dt: float = PAPER_DT) -> None:
        if not (isinstance(dt, int | float) and math.isfinite(dt) and dt > 0):
            raise ValueError(f"dt must be a finite number > 0 s, got {dt!r}")
        self.params = params or ClassifierParams()
        self.dt = float(dt)
        p = self.params
        self._a_phi_r, self._a_phi_p = p.alpha_phi
        self._a_om_r, self._a_om_p = p.alpha_omega
        self._beta = p.beta
        self._leak = math.exp(-self.dt / p.memory_time_constant_s)
        self.reset()

    def reset(self) -> None:
        """Start a new episode: neutral N_L,0 = 0 (as in the paper), memory empty."""
        self.L: tuple[float, float] = (0.0, 0.0)
        self.neutral: tuple[float, float] = (0.0, 0.0)
        self.deviation: tuple[float, float] = (0.0, 0.0)
        self.memory_integral = 0.0
        self.last = DetectorOutput(False, 0.0)

    def update(
        self, roll: float, pitch: float, roll_rate: float, pitch_rate: float
    ) -> DetectorOutput:
        """One step with the filtered attitude (rad) and rates (rad/s); returns the verdict."""
        p = self.params
        if not math.isfinite(roll + pitch + roll_rate + pitch_rate):
            # Diverged physics or a broken sample: no verdict, and keep the state clean so
            # one NaN does not blind the classifier for the rest of the episode.
            self.last = DetectorOutput(False, 0.0)
            return self.last
        lr = self._a_phi_r * roll + self._a_om_r * roll_rate
        lp = self._a_phi_p * pitch + self._a_om_p * pitch_rate
        b = self._beta
        nr, np_ = self.neutral
        nr = (1.0 - b) * nr + b * lr
        np_ = (1.0 - b) * np_ + b * lp
        dr, dp = lr - nr, lp - np_
        self.L, self.neutral, self.deviation = (lr, lp), (nr, np_), (dr, dp)

        ratio = math.hypot(dr, dp) / p.vector_bound(dr, dp)
        pitch_bound = p.pitch_bounds[0] if dp >= 0.0 else p.pitch_bounds[1]
        score = max(abs(dr) / p.roll_bound, abs(dp) / pitch_bound, ratio)
        if p.memory:
            excess = max(0.0, ratio - p.memory_fraction)
            self.memory_integral = self._leak * self.memory_integral + excess * self.dt
            score += p.memory_gain * self.memory_integral
        self.last = DetectorOutput(
            unstable=score > 1.0,
            score=score,
            direction_deg=fall_direction_deg(dr, dp),
            intensity=ratio,
        )
        return self.last

    def from_observation(self, obs: Sequence[float], slices: Mapping[str, slice]) -> DetectorOutput:
        """:meth:`update` with ``roll`` … ``pitch_rate`` read from a flat env observation
        (``slices`` from :meth:`PolicyContext.slices`)."""
        vals = [float(obs[slices[name].start]) for name in _OBS_NAMES]
        return self.update(*vals)


_OBS_NAMES = ("roll", "pitch", "roll_rate", "pitch_rate")


EARLY_WARNING_PARAMS = ClassifierParams(
    alpha_omega=(0.4025, 0.169),
    beta=0.00624,
    lateral_bound=0.7264,
    forward_bound=0.3584,
    backward_bound=0.4067,
)
"""The early-warning preset (detector ``"early"``, policy ``early-reflex``): the same
classifier with a neutral eight times slower (β 0.006, a 1.6 s time constant), so that less
of a slow tip-over is absorbed before it alarms, longer look-aheads (0.40 s roll, 0.17 s
pitch) and wider bounds to keep false alarms out (0.73 rad sideways, 0.36 forward, 0.41
backward). ``pushbench tune-classifier --objective lead --fa-target 0.005 --walk-commands
36`` chose it on the training split: the longest median lead with every fall detected and
no false alarm in 127 undisturbed minutes (``docs/tuning.md``). It gives up the paper's
Fig. 3 behaviour (a held offset is 90 % absorbed after ≈ 3.7 s, not 0.45 s): it is an
option beside the paper's defaults, not them."""
