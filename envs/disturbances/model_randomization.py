"""Domain randomization's configuration: the model parameters drawn at reset, as data.

:class:`~pushbench.envs.domain_randomization.DomainRandomizer` applies it to the model.
"""

from __future__ import annotations

from dataclasses import dataclass

from pushbench.envs.disturbances.field_checks import Range, check_range
from pushbench.envs.validation import check_fields

__all__ = ["DomainRandomization"]


@dataclass(frozen=True)
class DomainRandomization:
    """Model parameters drawn at reset (off by default in the env: pass one to enable).

    Scales are multiplicative factors ``(min, max)`` on the nominal model; latencies are whole
    control periods ``(min, max)``, inclusive.
    """

    mass_scale: Range = (0.9, 1.1)
    friction_scale: Range = (0.7, 1.3)
    servo_gain_scale: Range = (0.8, 1.2)
    action_latency_steps: tuple[int, int] = (0, 1)
    sensor_latency_steps: tuple[int, int] = (0, 1)

    def __post_init__(self) -> None:
        check_fields(self)
        owner = type(self).__name__
        for name in ("mass_scale", "friction_scale", "servo_gain_scale"):
            object.__setattr__(
                self, name, check_range(owner, name, getattr(self, name), 1e-3, 10.0)
            )
        for name in ("action_latency_steps", "sensor_latency_steps"):
            lo, hi = check_range(owner, name, getattr(self, name), 0, 20)
            if lo != int(lo) or hi != int(hi):
                raise ValueError(
                    f"{owner}.{name} must be whole control periods, got {getattr(self, name)!r}"
                )
            object.__setattr__(self, name, (int(lo), int(hi)))
