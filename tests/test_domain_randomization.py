"""Tests for envs/domain_randomization.py: model draws, nominal restore, latency buffers."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from pushbench.envs.disturbances.events import DomainRandomization
from pushbench.envs.disturbances.manager import PROJECTILE_BODY, load_model_with_projectile
from pushbench.envs.domain_randomization import DomainRandomizer, LatencyBuffer
from pushbench.envs.robot.motion_engine import MotionEngine
from pushbench.envs.robots.kidsize import SPEC

DR = DomainRandomization(
    mass_scale=(0.8, 1.2),
    friction_scale=(0.5, 1.5),
    servo_gain_scale=(0.7, 1.3),
    action_latency_steps=(0, 3),
    sensor_latency_steps=(1, 2),
)


def _arrays(model: mujoco.MjModel) -> dict[str, np.ndarray]:
    """Every numeric array of the model, copied (to compare whole models)."""
    out = {}
    for name in dir(model):
        if name.startswith("_"):
            continue
        value = getattr(model, name)
        if isinstance(value, np.ndarray) and value.dtype.kind in "fiub":
            out[name] = value.copy()
    return out


@pytest.fixture
def model() -> mujoco.MjModel:
    return load_model_with_projectile(SPEC)


def test_apply_none_restores_the_compiled_model_exactly(model: mujoco.MjModel) -> None:
    """Else one episode's draw would leak into the next (or into a nominal evaluation)."""
    before = _arrays(model)
    dr = DomainRandomizer.from_spec(model, SPEC)
    dr.apply(np.random.default_rng(0), DR)
    assert not np.array_equal(model.body_mass, before["body_mass"])
    rng = np.random.default_rng(1)
    state = rng.bit_generator.state
    assert dr.apply(rng, None) == (0, 0)
    assert rng.bit_generator.state == state  # None draws nothing
    after = _arrays(model)
    for name, value in before.items():
        np.testing.assert_array_equal(after[name], value, err_msg=name)


def test_draws_stay_in_range_and_keep_the_model_consistent(model: mujoco.MjModel) -> None:
    """Else DR would leave its ranges, or break inertia/servo/subtree-mass consistency."""
    dr = DomainRandomizer.from_spec(model, SPEC)
    bodies, geoms, servos = dr.body_ids, dr.friction_geom_ids, dr.servo_ids
    assert model.body(PROJECTILE_BODY).id not in bodies and 0 not in bodies
    assert len(servos) == model.nu  # every kid-size actuator is a position servo
    for seed in range(5):
        action, sensor = dr.apply(np.random.default_rng(seed), DR)
        assert isinstance(action, int) and 0 <= action <= 3
        assert isinstance(sensor, int) and 1 <= sensor <= 2
        mass = model.body_mass[bodies] / dr.nominal("body_mass")[bodies]
        assert np.all((mass >= 0.8) & (mass <= 1.2))
        inertia = model.body_inertia[bodies] / dr.nominal("body_inertia")[bodies]
        np.testing.assert_allclose(inertia, np.repeat(mass[:, None], 3, axis=1), rtol=1e-12)
        friction = model.geom_friction[geoms] / dr.nominal("geom_friction")[geoms]
        assert np.ptp(friction) < 1e-12 and 0.5 <= friction[0, 0] <= 1.5
        others = np.setdiff1d(np.arange(model.ngeom), geoms)
        np.testing.assert_array_equal(
            model.geom_friction[others], dr.nominal("geom_friction")[others]
        )
        kp = model.actuator_gainprm[servos, 0] / dr.nominal("actuator_gainprm")[servos, 0]
        assert np.all((kp >= 0.7) & (kp <= 1.3))
        np.testing.assert_array_equal(
            model.actuator_biasprm[servos, 1], -model.actuator_gainprm[servos, 0]
        )
        trunk = model.body(SPEC.trunk_body).id
        assert model.body_subtreemass[trunk] == pytest.approx(model.body_mass[bodies].sum())


def test_same_seed_same_model(model: mujoco.MjModel) -> None:
    """Else a seeded suite episode would run on a different robot each time."""
    dr = DomainRandomizer.from_spec(model, SPEC)
    out = []
    for seed in (4, 4, 5):
        lat = dr.apply(np.random.default_rng(seed), DR)
        out.append((lat, _arrays(model)))
    for name in ("body_mass", "body_inertia", "geom_friction", "actuator_gainprm"):
        np.testing.assert_array_equal(out[0][1][name], out[1][1][name])
        assert not np.array_equal(out[0][1][name], out[2][1][name])
    assert out[0][0] == out[1][0]


def test_randomized_robot_still_stands(model: mujoco.MjModel) -> None:
    """Else the DR ranges would make the undisturbed robot fall (a useless training set)."""
    dr = DomainRandomizer.from_spec(model, SPEC)
    dr.apply(np.random.default_rng(2), DR)
    data = mujoco.MjData(model)
    engine = MotionEngine(model, SPEC)
    mujoco.mj_resetDataKeyframe(model, data, 0)
    for _ in range(100):
        data.ctrl[:] = engine.step()
        mujoco.mj_step(model, data, nstep=engine.n_substeps)
    assert data.xpos[model.body(SPEC.trunk_body).id, 2] > 0.25
    assert data.xmat[model.body(SPEC.trunk_body).id, 8] > 0.95


def test_randomizer_refuses_bad_input(model: mujoco.MjModel) -> None:
    """Else a mistyped name or config would silently randomize nothing."""
    with pytest.raises(ValueError, match="trunk_body"):
        DomainRandomizer(model, trunk_body="torso")
    with pytest.raises(ValueError, match="foot_geoms"):
        DomainRandomizer(model, foot_geoms=("left_shoe",))
    dr = DomainRandomizer.from_spec(model, SPEC)
    with pytest.raises(ValueError, match="dr"):
        dr.apply(np.random.default_rng(0), {"mass_scale": (1, 2)})  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="rng"):
        dr.apply(0, DR)  # type: ignore[arg-type]


def test_latency_buffer_delays_by_n_periods() -> None:
    """Else the drawn latency would not be the delay the policy actually sees."""
    buf = LatencyBuffer(2, initial=np.zeros(2))
    out = [buf.push(np.full(2, k)) for k in range(1, 6)]
    np.testing.assert_array_equal([o[0] for o in out], [0, 0, 1, 2, 3])
    x = np.ones(2)
    zero = LatencyBuffer(0, initial=None)
    y = zero.push(x)
    x[:] = 5.0  # the caller reuses its buffer
    np.testing.assert_array_equal(y, [1.0, 1.0])
    buf.reset(-1.0)
    assert [buf.push(float(k)) for k in range(3)] == [-1.0, -1.0, 0.0]
    for bad in (-1, 1.5, True):
        with pytest.raises(ValueError, match="n_steps"):
            LatencyBuffer(bad, initial=0.0)  # type: ignore[arg-type]
