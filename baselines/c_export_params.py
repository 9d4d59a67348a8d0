"""The C export's parameters: the JSON file read, the detector built, the spec and its hash.

:func:`load_params` reads ``{"filter": {...}, "classifier": {...}}``; :func:`params_spec` is
everything the generated C depends on, and :func:`params_hash` the SHA-256 of its canonical
JSON, which the generated files carry.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
from collections.abc import Mapping
from dataclasses import fields
from pathlib import Path
from typing import Any

from pushbench.baselines.classifier import ClassifierParams
from pushbench.baselines.integer_classifier import (
    CORDIC_ATAN_UDEG,
    DETECTOR_FILTERS,
    IntegerDetector,
)
from pushbench.envs.sensing.imu_calibration import ImuCalibration

__all__ = ["FORMAT_VERSION", "build_detector", "load_params", "params_hash", "params_spec"]

FORMAT_VERSION = 1
_FILTER_KEYS = frozenset({"kind", "dt", "Q", "R", "state_shift", "calibration"})
# What only the bias filter takes (the paper filter refuses them as unknown keys, as before).
_BIAS_FILTER_KEYS = _FILTER_KEYS | {"bias_shift", "gain_frac_bits"}
_CAL_KEYS = frozenset(f.name for f in fields(ImuCalibration))
_CLF_KEYS = frozenset(f.name for f in fields(ClassifierParams))


def load_params(path: str | os.PathLike[str] | None) -> tuple[dict[str, Any], ClassifierParams]:
    """``(filter_kwargs, classifier_params)`` from a JSON file, or the defaults for ``None``.

    The file is ``{"filter": {...}, "classifier": {...}}``, both optional: ``filter`` takes
    ``kind`` (:data:`~pushbench.baselines.integer_classifier.DETECTOR_FILTERS`, default
    ``"fixed_point"``, the paper's filter; ``"fixed_point_bias"`` adds a gyro-bias state and
    takes ``bias_shift`` and ``gain_frac_bits`` too), ``dt``, ``Q``, ``R`` (SI; 2×2, or 3×3
    ``Q`` for the bias filter), ``state_shift`` and ``calibration`` (the fields of
    :class:`~pushbench.envs.sensing.imu_calibration.ImuCalibration`); ``classifier`` the fields of
    :class:`~pushbench.baselines.classifier.ClassifierParams` (``"inf"`` for an off bound).
    Unknown keys are refused, naming them. ``kind`` comes back as the ``filter`` keyword of
    :class:`~pushbench.baselines.integer_classifier.IntegerDetector`.
    """
    if path is None:
        return {}, ClassifierParams()
    try:
        data = json.loads(Path(path).read_text())
    except OSError as exc:
        raise ValueError(f"params={str(path)!r}: cannot read it ({exc.strerror})") from None
    except json.JSONDecodeError as exc:
        raise ValueError(f"params={str(path)!r} is not valid JSON: {exc}") from None
    if not isinstance(data, dict) or set(data) - {"filter", "classifier"}:
        raise ValueError(
            f"params={str(path)!r} must be a JSON object with the keys 'filter' and/or "
            f"'classifier', got {sorted(data) if isinstance(data, dict) else type(data).__name__}"
        )
    raw = data.get("filter", {})
    kind = raw.get("kind") if isinstance(raw, dict) else None  # not an object: _section says
    if kind is not None and kind not in DETECTOR_FILTERS:
        raise ValueError(
            f"params={str(path)!r}: filter.kind={kind!r} is not one of the allowed values "
            f"{DETECTOR_FILTERS}"
        )
    keys = _BIAS_FILTER_KEYS if kind == "fixed_point_bias" else _FILTER_KEYS
    flt = _section(data, "filter", keys, path)
    clf = _section(data, "classifier", _CLF_KEYS, path)
    kwargs: dict[str, Any] = {k: v for k, v in flt.items() if k not in ("calibration", "kind")}
    if kind is not None:
        kwargs["filter"] = kind
    if "calibration" in flt:
        cal = flt["calibration"]
        if not isinstance(cal, dict) or set(cal) - _CAL_KEYS:
            raise ValueError(
                f"params={str(path)!r}: filter.calibration must be an object with keys from "
                f"{sorted(_CAL_KEYS)}, got {cal!r}"
            )
        kwargs["calibration"] = ImuCalibration(**cal)
    clf_kw = {k: _inf(v) for k, v in clf.items()}
    return kwargs, ClassifierParams(**clf_kw)


def _section(data: dict[str, Any], name: str, keys: frozenset[str], path: Any) -> dict[str, Any]:
    sec = data.get(name, {})
    if not isinstance(sec, dict):
        raise ValueError(f"params={str(path)!r}: {name!r} must be an object, got {sec!r}")
    unknown = set(sec) - keys
    if unknown:
        raise ValueError(
            f"params={str(path)!r}: unknown {name} keys {sorted(unknown)}; allowed: {sorted(keys)}"
        )
    return sec


def _inf(value: Any) -> Any:
    """JSON has no infinity: ``"inf"`` stands for an off bound (also inside pairs)."""
    if value == "inf":
        return math.inf
    if isinstance(value, list):
        return tuple(_inf(v) for v in value)
    return value


def build_detector(
    filter_kwargs: Mapping[str, Any] | None = None, params: ClassifierParams | None = None
) -> IntegerDetector:
    """The Python integer path for these parameters (what the C reproduces)."""
    return IntegerDetector(params, **dict(filter_kwargs or {}))


def params_spec(det: IntegerDetector) -> dict[str, Any]:
    """Everything the generated C depends on: source parameters and baked integers. The
    paper filter's spec has no ``kind`` (it is the one it always was, so its hash is too);
    the bias filter's says ``"kind": "fixed_point_bias"``, its 3×2 gain and its integers."""
    f, c = det.filter, det.classifier
    cal = f.calibration
    k = f.integer_constants
    kind = {} if det.filter_kind == "fixed_point" else {"kind": det.filter_kind}
    return {
        "format": FORMAT_VERSION,
        "filter": {
            **kind,
            "dt": f.dt,
            "gain": f.gain.tolist(),
            "state_scale": f.state_scale,
            "calibration": {
                "acc_zero": list(cal.acc_zero),
                "acc_counts_per_mps2": cal.acc_counts_per_mps2,
                "gyro_zero": list(cal.gyro_zero),
                "gyro_counts_per_radps": cal.gyro_counts_per_radps,
                "adc_max": cal.adc_max,
                "g": cal.g,
            },
            "integers": k,
        },
        "classifier": {
            "params": {
                fl.name: _json_number(getattr(c.params, fl.name)) for fl in fields(c.params)
            },
            "integers": {
                "a_phi": list(c.a_phi),
                "a_omega": list(c.a_omega),
                "beta_q": c.beta_q,
                "m_roll": c.m_roll,
                "m_fwd": c.m_fwd,
                "m_back": c.m_back,
                "m_lat": c.m_lat,
                "m_vfwd": c.m_vfwd,
                "m_vback": c.m_vback,
                "memory": int(c.memory),
                "fraction_q": c.fraction_q,
                "leak_q": c.leak_q,
                "gain_q": c.gain_q,
                "cordic_atan_udeg": list(CORDIC_ATAN_UDEG),
            },
        },
    }


def _json_number(value: Any) -> Any:
    if isinstance(value, tuple):
        return [_json_number(v) for v in value]
    if isinstance(value, float) and math.isinf(value):
        return "inf"
    return value


def params_hash(det: IntegerDetector) -> str:
    """SHA-256 (hex) of the canonical JSON of :func:`params_spec`."""
    text = json.dumps(params_spec(det), sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()
