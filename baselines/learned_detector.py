"""A learned instability detector: logistic regression over a short window of filtered IMU.

The learned counterpart of the paper's §3 classifier. It sees exactly what the classifier
sees (the filtered ``roll``, ``pitch``, ``roll_rate``, ``pitch_rate``, every 10 ms) and
answers the same question, "is the robot falling?", as a probability learnt from the
simulator's fall labels instead of hand-set bounds.

Features. Each channel is taken relative to a slow running mean (an EMA with time constant
``neutral_time_constant``, started at the first sample), like the paper's adaptive neutral,
so a held lean or a miscalibrated accelerometer (Fig. 3) is not a fall. Over the last
``window`` steps (10 = 100 ms) of these deviations ``d`` the features are, per step and
channel, the positive and the negative part (``max(d, 0)``, ``max(-d, 0)``: a linear model on
signed values could only ever detect falls to one side), plus, at the newest step, the
squared angle and rate deviations and the per-axis products angle × rate (positive when the
robot moves away from its neutral: the sign structure of the paper's L = Φ + α·ω).
Features are standardised with the training set's mean and scale.

Model. ``p = σ(w·x + b)`` fitted by :func:`fit_logistic`: ``scipy.optimize.minimize``
(L-BFGS-B, analytic gradient) on the sample-weighted mean log loss plus ``l2/2·|w|²`` (the
intercept is not penalised). The label of a step is "the robot falls within the next
``horizon_s`` seconds" (0.5 s): long enough for a lunge, short enough that a push the robot
survives looks different from one it does not.

Training (:func:`train_detector`) uses detection-track rollouts of the *training split only*
(``train-push-v0`` + ``train-undisturbed-v0``; ``pushbench train-detector`` records them
with :mod:`pushbench.scripts.tune_classifier`'s recorder). Classes are balanced by weight;
negatives are subsampled (each kept one carries the weight of those dropped) to keep the fit
small. The alarm threshold on ``p`` is then chosen on the same split against the targets
the classifier was tuned to: the most falls detected with fewer than ``fa_target`` false
alarms per minute of undisturbed motion and a median lead of at least 150 ms, taking the
middle (in log-odds) of the band of thresholds that do so, for margin on both sides
(:func:`choose_threshold`). Falls, lead times and false alarms are
scored by the benchmark's own rule (:mod:`pushbench.baselines.detection_scoring`).

Output: ``score = p / threshold`` (so ``score > 1`` alarms and the runner's ROC sweeps the
threshold), ``direction_deg`` from the window's mean deviation of ``L = angle + 0.1 s ·
rate`` (0 forward, 90 left, as :class:`~pushbench.baselines.classifier.InstabilityClassifier`),
``intensity = p``.

File (``.npz``, :meth:`LearnedDetector.save` / :meth:`LearnedDetector.load`): weights, bias,
feature mean and scale, threshold, window, neutral time constant, dt, horizon, and a JSON
``metadata`` string (training command, seed, split names and content hashes, figures).
"""

from __future__ import annotations

import functools
import json
import math
import os
import zipfile
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from scipy.special import expit

from pushbench.baselines import detection_scoring
from pushbench.baselines.classifier import fall_direction_deg
from pushbench.baselines.detector_features import (  # noqa: F401  (re-exported)
    CHANNELS,
    N_CHANNELS,
    N_EXTRA,
    episode_features,
    fit_logistic,
    log_loss,
    n_features,
    neutral_deviation,
    window_features,
)
from pushbench.baselines.policy_api import DetectorOutput

FORMAT = "pushbench-learned-detector"
FORMAT_VERSION = 1
DIRECTION_LOOK_AHEAD_S = 0.1
MIN_LEAD_S = 0.15
"""The benchmark's median-lead target (tune_classifier's): time left for a lunge."""
_ARRAYS: tuple[str, ...] = (
    "format",
    "format_version",
    "weights",
    "bias",
    "mean",
    "scale",
    "threshold",
    "window",
    "neutral_time_constant",
    "dt",
    "horizon_s",
    "metadata",
)


# ----------------------------------------------------------------------------- detector
@dataclass
class LearnedDetector:
    """Per-step detector with the ``reset()`` / ``update(...) -> DetectorOutput`` interface
    of the paper's classifier, so :class:`~pushbench.baselines.reflex.ReflexPolicy` drives
    the lunge reflex with it unchanged."""

    weights: np.ndarray
    bias: float
    mean: np.ndarray
    scale: np.ndarray
    threshold: float
    window: int = 10
    neutral_time_constant: float = 1.0
    dt: float = 0.01
    horizon_s: float = 0.5
    metadata: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.weights = np.asarray(self.weights, dtype=np.float64).reshape(-1)
        self.mean = np.asarray(self.mean, dtype=np.float64).reshape(-1)
        self.scale = np.asarray(self.scale, dtype=np.float64).reshape(-1)
        problems = _check_params(
            self.weights,
            self.bias,
            self.mean,
            self.scale,
            self.threshold,
            self.window,
            self.neutral_time_constant,
            self.dt,
            self.horizon_s,
        )
        if problems:
            raise ValueError("LearnedDetector: " + "; ".join(problems))
        self.bias, self.threshold = float(self.bias), float(self.threshold)
        self.window = int(self.window)
        # Fold the standardisation into the weights: one dot product per step.
        self._w = self.weights / self.scale
        self._b = self.bias - float(np.dot(self._w, self.mean))
        self.reset()

    @property
    def alpha(self) -> float:
        """Per-step weight of the running mean (dt / time constant)."""
        return min(1.0, self.dt / self.neutral_time_constant)

    def reset(self) -> None:
        """Start of an episode: no neutral yet, an all-zero deviation window."""
        self._neutral: list[float] | None = None
        self._buf = np.zeros((self.window, N_CHANNELS))
        self.last = DetectorOutput(False, 0.0)

    def probability(self, raw_features: np.ndarray) -> np.ndarray:
        """``p`` for raw features ``(..., F)`` (the batch path of training and tests)."""
        return expit(raw_features @ self._w + self._b)

    def episode_probabilities(self, obs: np.ndarray) -> np.ndarray:
        """``p`` at every step of one episode ``(n, 4)``, as ``update`` would give it."""
        return self.probability(episode_features(obs, self.window, self.alpha))

    def update(
        self, roll: float, pitch: float, roll_rate: float, pitch_rate: float
    ) -> DetectorOutput:
        """One 10 ms step with the filtered attitude (rad) and rates (rad/s)."""
        x = (float(roll), float(pitch), float(roll_rate), float(pitch_rate))
        if not all(math.isfinite(v) for v in x):  # a diverged step: report, keep state
            self.last = DetectorOutput(False, 0.0)
            return self.last
        a = self.alpha
        if self._neutral is None:
            self._neutral = list(x)
        else:
            self._neutral = [a * v + (1.0 - a) * n for v, n in zip(x, self._neutral, strict=True)]
        buf = self._buf
        buf[:-1] = buf[1:]
        buf[-1] = [v - n for v, n in zip(x, self._neutral, strict=True)]
        z = float(window_features(buf) @ self._w) + self._b
        p = float(expit(z))
        m = buf.mean(axis=0)
        d_roll = m[0] + DIRECTION_LOOK_AHEAD_S * m[2]
        d_pitch = m[1] + DIRECTION_LOOK_AHEAD_S * m[3]
        direction = fall_direction_deg(d_roll, d_pitch)  # the classifier's frame
        self.last = DetectorOutput(p > self.threshold, p / self.threshold, direction, p)
        return self.last

    def copy(self) -> LearnedDetector:
        """A fresh detector with the same parameters (its own per-episode state)."""
        return LearnedDetector(
            self.weights.copy(),
            self.bias,
            self.mean.copy(),
            self.scale.copy(),
            self.threshold,
            self.window,
            self.neutral_time_constant,
            self.dt,
            self.horizon_s,
            json.loads(json.dumps(self.metadata)),
        )

    # ------------------------------------------------------------------------- files
    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write the ``.npz`` (atomically: a crash never leaves half a detector)."""
        path = Path(path)
        if path.suffix != ".npz":
            raise ValueError(f"learned detector file {str(path)!r} must end in .npz")
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(path.name + ".tmp.npz")
        np.savez(
            tmp,
            format=np.array(FORMAT),
            format_version=np.array(FORMAT_VERSION),
            weights=self.weights,
            bias=np.array(self.bias),
            mean=self.mean,
            scale=self.scale,
            threshold=np.array(self.threshold),
            window=np.array(self.window),
            neutral_time_constant=np.array(self.neutral_time_constant),
            dt=np.array(self.dt),
            horizon_s=np.array(self.horizon_s),
            metadata=np.array(json.dumps(self.metadata, sort_keys=True, allow_nan=False)),
        )
        os.replace(tmp, path)
        return path

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> LearnedDetector:
        """Read a detector file; a missing, corrupt or foreign file raises a ValueError that
        names it (the CLI shows that message as is)."""
        p = Path(path)
        if not p.is_file():
            raise ValueError(f"learned detector file {str(p)!r} does not exist")
        stat = p.stat()
        return _load_cached(os.fspath(p.resolve()), stat.st_mtime_ns, stat.st_size).copy()


def _check_params(
    weights: np.ndarray,
    bias: Any,
    mean: np.ndarray,
    scale: np.ndarray,
    threshold: Any,
    window: Any,
    tau: Any,
    dt: Any,
    horizon: Any,
) -> list[str]:
    """What is wrong with a parameter set (empty when nothing is)."""
    out = []
    if not (isinstance(window, int | np.integer) and not isinstance(window, bool) and window >= 1):
        return [f"window must be an int >= 1, got {window!r}"]
    f = n_features(int(window))
    for name, arr in (("weights", weights), ("mean", mean), ("scale", scale)):
        if arr.shape != (f,):
            out.append(f"{name} must have shape ({f},) for window {window}, got {arr.shape}")
        elif not np.all(np.isfinite(arr)):
            out.append(f"{name} must be finite")
    if scale.shape == (f,) and np.any(scale <= 0):
        out.append("scale must be > 0")
    for name, v, lo, hi in (
        ("bias", bias, -math.inf, math.inf),
        ("threshold", threshold, 0.0, 1.0),
        ("neutral_time_constant", tau, 0.0, math.inf),
        ("dt", dt, 0.0, math.inf),
        ("horizon_s", horizon, 0.0, math.inf),
    ):
        ok = isinstance(v, int | float | np.floating | np.integer) and not isinstance(v, bool)
        ok = ok and math.isfinite(float(v)) and lo < float(v) < hi
        if not ok:
            rng = "in (0, 1)" if name == "threshold" else ("finite" if name == "bias" else "> 0")
            out.append(f"{name} must be a number {rng}, got {v!r}")
    return out


@functools.lru_cache(maxsize=16)
def _load_cached(path: str, _mtime_ns: int, _size: int) -> LearnedDetector:
    """One parse per file version (an evaluation builds a detector per episode)."""
    label = f"learned detector file {path!r}"
    try:
        with np.load(path, allow_pickle=False) as z:
            missing = [k for k in _ARRAYS if k not in z.files]
            if missing:
                raise ValueError(f"{label} lacks {missing}: not a pushbench learned detector")
            arrays = {k: z[k] for k in _ARRAYS}
    except ValueError as exc:
        if str(exc).startswith(label):
            raise
        raise ValueError(f"{label} is not a valid .npz: {exc}") from None
    except (OSError, EOFError, zipfile.BadZipFile, KeyError) as exc:
        raise ValueError(
            f"{label} is corrupt or not an .npz: {type(exc).__name__}: {exc}"
        ) from None
    if str(arrays["format"]) != FORMAT:
        raise ValueError(f"{label}: format {str(arrays['format'])!r}, expected {FORMAT!r}")
    if int(arrays["format_version"]) != FORMAT_VERSION:
        raise ValueError(
            f"{label}: format version {int(arrays['format_version'])}, this pushbench reads "
            f"{FORMAT_VERSION}"
        )
    try:
        metadata = json.loads(str(arrays["metadata"]))
    except ValueError as exc:
        raise ValueError(f"{label}: metadata is not JSON: {exc}") from None
    scalars = {}
    for k in ("bias", "threshold", "neutral_time_constant", "dt", "horizon_s", "window"):
        a = arrays[k]
        if a.shape != () or a.dtype.kind not in "fiu":
            raise ValueError(f"{label}: {k} must be a number, got {a!r}")
        scalars[k] = a.item()
    try:
        return LearnedDetector(
            weights=arrays["weights"],
            bias=scalars["bias"],
            mean=arrays["mean"],
            scale=arrays["scale"],
            threshold=scalars["threshold"],
            window=scalars["window"],
            neutral_time_constant=scalars["neutral_time_constant"],
            dt=scalars["dt"],
            horizon_s=scalars["horizon_s"],
            metadata=metadata if isinstance(metadata, dict) else {"metadata": metadata},
        )
    except ValueError as exc:
        raise ValueError(f"{label}: {exc}") from None


# ----------------------------------------------------------------------------- training
@dataclass(frozen=True)
class DetectorEpisode:
    """One detection-track rollout: the filtered IMU per step and what happened."""

    obs: np.ndarray  # (n, 4): roll, pitch, roll_rate, pitch_rate
    t: np.ndarray  # (n,) s, simulated time of each observation
    fall_time: float = math.nan  # nan: no fall
    pushes: tuple[float, ...] = ()  # start times of pushes / collisions
    undisturbed: bool = False

    @property
    def fell(self) -> bool:
        return math.isfinite(self.fall_time)


def labels(ep: DetectorEpisode, horizon_s: float) -> np.ndarray:
    """1 where the robot falls within ``horizon_s`` after the step, else 0."""
    if not ep.fell:
        return np.zeros(len(ep.t))
    return ((ep.t >= ep.fall_time - horizon_s) & (ep.t < ep.fall_time)).astype(np.float64)


def detection_figures(
    probs: Sequence[np.ndarray], episodes: Sequence[DetectorEpisode], thresholds: np.ndarray
) -> dict[str, np.ndarray]:
    """TPR, median lead (s) and false alarms/min for each threshold, by the benchmark's rule
    (:func:`pushbench.baselines.detection_scoring.threshold_sweep` over the episodes laid
    end to end; an onset at threshold ``t`` is ``p[k-1] <= t < p[k]``, the detector starting
    stable)."""
    lengths = np.array([len(p) for p in probs], dtype=int)
    stop = np.cumsum(lengths)
    start = stop - lengths
    t = np.concatenate([ep.t for ep in episodes]) if episodes else np.zeros(0)
    w = detection_scoring.windows(
        t,
        start,
        stop,
        np.array([ep.fall_time for ep in episodes], dtype=np.float64),
        [ep.pushes for ep in episodes],
        np.array([ep.undisturbed for ep in episodes], dtype=bool),
        _dt(episodes[0]) if episodes else 0.01,
    )
    score = np.concatenate(probs) if probs else np.zeros(0)
    return detection_scoring.threshold_sweep(score, t, w, np.asarray(thresholds, np.float64))


def _dt(ep: DetectorEpisode) -> float:
    return float(np.median(np.diff(ep.t))) if len(ep.t) > 1 else 0.01


def choose_threshold(
    figures: Mapping[str, np.ndarray],
    thresholds: np.ndarray,
    fa_target: float,
    min_lead_s: float = MIN_LEAD_S,
) -> int:
    """Index of the threshold: the middle (in log-odds) of the *band* of thresholds that
    detect the most falls with ``fa < fa_target`` and a median lead ``>= min_lead_s``.

    Why the middle: false alarms fall and misses rise steeply with the threshold, so either
    end of the band sits on a knife edge for episodes the split does not hold (the lowest
    threshold, i.e. the longest lead, is the first to alarm on a gait a little outside the
    training commands). Without a threshold meeting the lead, the lead condition is dropped;
    without one meeting ``fa_target``, the one with the fewest false alarms is returned (the
    report's ``feasible`` says so).
    """
    ts = np.asarray(thresholds, dtype=np.float64)
    fa, tpr, lead = (np.asarray(figures[k], dtype=np.float64) for k in ("fa", "tpr", "lead"))
    ok = fa < fa_target
    if not ok.any():
        return int(np.argmin(fa))
    with_lead = ok & (np.nan_to_num(lead, nan=-1.0) >= min_lead_s)
    if with_lead.any():
        ok = with_lead
    best = tpr[ok].max()
    band = np.flatnonzero(ok & (tpr >= best - 1e-12))
    logit = np.log(ts[band]) - np.log1p(-ts[band])
    mid = 0.5 * (logit.min() + logit.max())
    return int(band[np.argmin(np.abs(logit - mid))])


@dataclass(frozen=True)
class TrainReport:
    """What training found, on the training split (for the metadata and the console)."""

    threshold: float
    tpr: float
    lead_median_s: float
    false_alarms_per_min: float
    feasible: bool
    falls: int
    positives: int
    samples: int
    fit_iterations: int
    fit_message: str

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready (NaN, e.g. no lead without a detection, becomes None)."""
        out = {k: getattr(self, k) for k in self.__dataclass_fields__}
        return {
            k: None if isinstance(v, float) and not math.isfinite(v) else v for k, v in out.items()
        }


def train_detector(
    episodes: Sequence[DetectorEpisode],
    horizon_s: float = 0.5,
    window: int = 10,
    neutral_time_constant: float = 1.0,
    l2: float = 1e-4,
    fa_target: float = 0.1,
    negative_fraction: float = 0.25,
    seed: int = 0,
    dt: float = 0.01,
    metadata: Mapping[str, Any] | None = None,
    log: Callable[[str], None] | None = None,
) -> tuple[LearnedDetector, TrainReport]:
    """Fit the detector on ``episodes`` and choose its threshold on them (module docstring).

    ``negative_fraction`` of the negative steps (drawn with ``seed``) enter the fit, each
    weighted ``1 / negative_fraction``; classes are then balanced by weight. The threshold
    sweep uses every step.
    """
    if not episodes:
        raise ValueError("train_detector needs at least one episode")
    if not 0.0 < negative_fraction <= 1.0:
        raise ValueError(f"negative_fraction must be in (0, 1], got {negative_fraction!r}")
    if not (math.isfinite(fa_target) and fa_target > 0):
        raise ValueError(f"fa_target must be a finite number > 0, got {fa_target!r}")
    if not (math.isfinite(horizon_s) and horizon_s > 0):
        raise ValueError(f"horizon_s must be a finite number > 0, got {horizon_s!r}")
    say = log or (lambda _msg: None)
    alpha = min(1.0, dt / neutral_time_constant)
    rng = np.random.default_rng(seed)
    xs, ys, ws = [], [], []
    for ep in episodes:
        feats = episode_features(ep.obs, window, alpha)
        y = labels(ep, horizon_s)
        keep = (y == 1.0) | (rng.random(len(y)) < negative_fraction)
        xs.append(feats[keep])
        ys.append(y[keep])
        ws.append(np.where(y[keep] == 1.0, 1.0, 1.0 / negative_fraction))
    x, y, w = np.concatenate(xs), np.concatenate(ys), np.concatenate(ws)
    n_pos = int(y.sum())
    if n_pos == 0 or n_pos == len(y):
        raise ValueError(f"training needs falls and non-falls; got {n_pos} of {len(y)} positive")
    # Balance the classes: each carries half the total weight.
    w = np.where(y == 1.0, w * (0.5 / w[y == 1.0].sum()), w * (0.5 / w[y == 0.0].sum()))
    mean = np.average(x, axis=0, weights=w)
    scale = np.sqrt(np.average((x - mean) ** 2, axis=0, weights=w))
    scale = np.where(scale > 1e-12, scale, 1.0)
    say(f"fit: {len(y)} samples ({n_pos} positive), {x.shape[1]} features")
    coef, bias, res = fit_logistic((x - mean) / scale, y, w, l2=l2)
    del x
    det = LearnedDetector(
        coef, bias, mean, scale, 0.5, window, neutral_time_constant, dt, horizon_s, {}
    )
    probs = [det.episode_probabilities(ep.obs) for ep in episodes]
    allp = np.concatenate(probs)
    lo = min(max(float(np.quantile(allp, 0.5)), 1e-6), 0.5)
    # evenly in log-odds: the band's middle is taken there
    ts = expit(np.linspace(math.log(lo / (1.0 - lo)), 16.0, 600))
    fig = detection_figures(probs, episodes, ts)
    i = choose_threshold(fig, ts, fa_target)
    report = TrainReport(
        threshold=float(ts[i]),
        tpr=float(fig["tpr"][i]),
        lead_median_s=float(fig["lead"][i]),
        false_alarms_per_min=float(fig["fa"][i]),
        feasible=bool(fig["fa"][i] < fa_target),
        falls=int(fig["falls"][i]),
        positives=n_pos,
        samples=len(y),
        fit_iterations=int(res.nit),
        fit_message=str(res.message),
    )
    meta = {
        **dict(metadata or {}),
        "horizon_s": horizon_s,
        "l2": l2,
        "fa_target": fa_target,
        "negative_fraction": negative_fraction,
        "seed": seed,
        "train_figures": report.as_dict(),
    }
    det = LearnedDetector(
        coef, bias, mean, scale, report.threshold, window, neutral_time_constant, dt, horizon_s,
        json.loads(json.dumps(meta, allow_nan=False, default=str)),
    )  # fmt: skip
    return det, report


__all__ = [
    "CHANNELS",
    "DetectorEpisode",
    "LearnedDetector",
    "TrainReport",
    "choose_threshold",
    "detection_figures",
    "episode_features",
    "fit_logistic",
    "labels",
    "log_loss",
    "n_features",
    "neutral_deviation",
    "train_detector",
    "window_features",
]
