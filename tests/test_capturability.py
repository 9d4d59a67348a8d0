"""Capturability bounds: the closed forms of the linear inverted pendulum, and the model's
support polygon, CoM and step reach read independently of the bound function."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from pushbench.envs.robot.capturability import (
    model_capturability,
    ray_to_hull,
    step_bounds,
)
from pushbench.envs.robots.kidsize import SPEC


def test_step_bounds_match_the_closed_forms() -> None:
    """p0 = m·ω0·r, p1 = m·ω0·(r + l·e^(−ω0Δt)), p2 adds l·e^(−2ω0Δt): otherwise the
    recursion is mis-coded and every ring on the plots is wrong."""
    m, z, r, reach, dt = 3.74, 0.274, 0.065, 0.12, 0.2
    w0 = math.sqrt(9.81 / z)
    p0, p1, p2 = step_bounds(m, z, r, reach, dt)
    assert p0 == pytest.approx(m * w0 * r, rel=1e-12)
    assert p1 == pytest.approx(m * w0 * (r + reach * math.exp(-w0 * dt)), rel=1e-12)
    assert p2 == pytest.approx(
        m * w0 * (r + reach * math.exp(-w0 * dt) + reach * math.exp(-2 * w0 * dt)), rel=1e-12
    )
    # The worked figures: m·ω0 ≈ 22.4 N·s/m; l = 0.1 m at 0.2 s adds ≈ 0.67 N·s.
    assert m * w0 == pytest.approx(22.4, abs=0.1)
    assert step_bounds(m, z, r, 0.1, 0.2)[1] - p0 == pytest.approx(0.67, abs=0.01)


def test_step_bounds_limits() -> None:
    """A step that lands at once adds its whole reach; one that never lands adds nothing."""
    m, z, r, reach = 3.0, 0.3, 0.05, 0.1
    w0 = math.sqrt(9.81 / z)
    assert step_bounds(m, z, r, reach, 0.0, steps=3) == pytest.approx(
        [m * w0 * (r + k * reach) for k in range(4)]
    )
    far = step_bounds(m, z, r, reach, 100.0)
    assert far == pytest.approx([m * w0 * r] * 3)


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [({"mass": 0.0}, "mass"), ({"r": -0.1}, "r"), ({"step_time": math.nan}, "step_time")],
)
def test_step_bounds_reject_bad_input(kwargs: dict, name: str) -> None:
    args = {"mass": 3.0, "com_height": 0.3, "r": 0.05, "reach": 0.1, "step_time": 0.2, **kwargs}
    with pytest.raises(ValueError, match=name):
        step_bounds(**args)


def test_ray_to_hull_on_a_rectangle() -> None:
    rect = np.array([[-0.1, -0.05], [0.2, -0.05], [0.2, 0.05], [-0.1, 0.05]])
    assert ray_to_hull(rect, (0.0, 0.0), 0.0) == pytest.approx(0.2)
    assert ray_to_hull(rect, (0.0, 0.0), 180.0) == pytest.approx(0.1)
    assert ray_to_hull(rect, (0.0, 0.0), 90.0) == pytest.approx(0.05)
    assert ray_to_hull(rect, (0.0, 0.0), 45.0) == pytest.approx(0.05 * math.sqrt(2))
    with pytest.raises(ValueError, match="not inside"):
        ray_to_hull(rect, (0.5, 0.0), 0.0)


def test_model_bounds_read_the_robot() -> None:
    """Mass, CoM height and the sagittal support margins against MuJoCo's own quantities
    (body masses, subtree CoM, the foot boxes' extent from their geom AABBs)."""
    cap = model_capturability(SPEC, step_time=0.2)
    model = SPEC.load_model()
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key(SPEC.home_key).id)
    mujoco.mj_forward(model, data)
    assert cap.mass == pytest.approx(float(model.body_mass.sum()))
    assert 0.25 < cap.com_height < 0.30  # the 0.274 m
    com_x = data.subtree_com[0][0]
    front = max(
        data.geom_xpos[model.geom(SPEC.legs[s].foot_geom).id][0]
        + model.geom_size[model.geom(SPEC.legs[s].foot_geom).id][0]
        for s in ("left", "right")
    )
    back = min(
        data.geom_xpos[model.geom(SPEC.legs[s].foot_geom).id][0]
        - model.geom_size[model.geom(SPEC.legs[s].foot_geom).id][0]
        for s in ("left", "right")
    )
    assert cap.margin_by_direction["0"] == pytest.approx(front - com_x, abs=1e-6)
    assert cap.margin_by_direction["180"] == pytest.approx(com_x - back, abs=1e-6)
    # Left-right symmetric robot: mirrored directions have the same bounds.
    for a, b in (("90", "270"), ("45", "315"), ("135", "225")):
        assert cap.bound_by_direction[a] == pytest.approx(cap.bound_by_direction[b], rel=1e-3)
    # Every bound is the closed form of its own r and l, and steps only add.
    for d, b in cap.bound_by_direction.items():
        expected = step_bounds(
            cap.mass, cap.com_height, cap.margin_by_direction[d], cap.reach_by_direction[d], 0.2
        )
        assert [b["0"], b["1"], b["2"]] == pytest.approx(expected)
        assert b["0"] < b["1"] < b["2"]
    # A step reaches about the leg's length scale, not millimetres and not a metre.
    assert all(0.05 < v < 0.25 for v in cap.reach_by_direction.values())


def test_summary_reports_the_bound_beside_the_bisection() -> None:
    """The keys the README and the polar rings read, and fractions that are what they say."""
    from pushbench.baselines.evaluation import capturability_summary

    bis = {f"{45 * k}": 1.0 + 0.1 * k for k in range(8)}
    out = capturability_summary(bis)
    bounds = out["capturability_bound_by_direction"]
    assert set(bounds) == set(bis)
    assert all(set(b) == {"0", "1", "2"} for b in bounds.values())
    for d, f in out["max_impulse_bisection_fraction_of_one_step_by_direction"].items():
        assert f == pytest.approx(bis[d] / bounds[d]["1"])
    mean_bis = sum(bis.values()) / 8
    mean_one = sum(b["1"] for b in bounds.values()) / 8
    assert out["max_impulse_bisection_fraction_of_one_step"] == pytest.approx(mean_bis / mean_one)
    assert 0.05 < out["capturability_step_time_s"] < 0.3
