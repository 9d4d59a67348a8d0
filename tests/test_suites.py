"""The published suites load, match their grids, never change, and bad files are refused.

Suites are the benchmark's fixed experiments: results are compared across papers and
versions by suite name and content hash, so a suite that silently changed, a training seed
leaking into evaluation, or a malformed file accepted with a default would all corrupt the
published numbers without any error. These tests pin each of those.
"""

from __future__ import annotations

import copy
import json
import math
import re
from collections import Counter
from importlib import resources
from itertools import accumulate, pairwise
from pathlib import Path
from typing import Any

import pytest

from pushbench.envs.disturbances.events import Collision, Push, SensorFault
from pushbench.envs.robot.motion_config import KickConfig
from pushbench.envs.suites import (
    TRAIN_SEED_START,
    canonical_json,
    content_hash,
    list_suites,
    load_suite,
    parse_suite,
    suite_names,
    suite_path,
)
from pushbench.scripts import make_suites

# sha256 of each published suite's canonical JSON. These never change: a new or changed
# suite is a new file with a new version, and gets a new line here.
PUBLISHED_HASHES = {
    "collisions-v0": "425f55b17e2d62f4e329ea764127f75b6dbb61b95aa80637f802bc4c30324ce0",
    "kick-push-v0": "4650349dbe6ab826392a3f0d800668e5af2f284549a04c3084b6a6b216a59ca7",
    "sensor-faults-v0": "18b381649e4dc4275d5c0af9264506b998b8e218eec3f2e13b9be6adfbf99891",
    "stand-push-v0": "f3ecab2ed7abf13d920eaec0e606d2525efc28d80873c9292caa34f7618b6f2c",
    "train-push-v0": "cdeeda415c545ca3ba0e8f42dbbb738125905036dbbf963019401474aa5f9f06",
    "train-undisturbed-v0": "979cfbc0adf9bfdb61cb51ab38be1cc4e7b0d1bfe178e9b4f88d04ed7291dd86",
    "walk-push-v0": "d18d604a2e95c2a56db5750c6872311b9131f2c91df44e4b82281abd93510d37",
    "walk-undisturbed-v0": "1a3e6abbb3b4217b7d9f388cf067b4fe0c6d82d29a6e67e3a0f17566308e4a60",
    "teensize-stand-push-v0": "0e4637b1e4ffe6b9974a1771dd95be8b379056c89f315c0e64a068753b90e1fa",
    "teensize-train-push-v0": "7b3df8f518f35f848f8a514ea029a1fd6c879f7e3109fda286276f07605c96d2",
    "teensize-train-undisturbed-v0": (
        "43bb262a08ed123c389246cf05fa6ab2cb922c241011bec65f4adf8bc492a233"
    ),
    "teensize-walk-push-v0": "876fcf615c5bd3c7ef8b1b1051cbf8b06e47b5d43ca4b4a1f354c3328518a3ee",
}
# name: (split, track, episodes, episode duration s)
EXPECTED = {
    "stand-push-v0": ("eval", "both", 8 * 8 * 2, 6.0),
    "walk-push-v0": ("eval", "both", 8 * 6 * 4, 8.0),
    "walk-undisturbed-v0": ("eval", "detection", 8 * 4, 20.0),
    "sensor-faults-v0": ("eval", "both", 13 * 2 * (2 + 4), 8.0),
    "collisions-v0": ("eval", "both", 2 * 8 * 3 * 3, 8.0),
    "kick-push-v0": ("eval", "both", 2 * 4 * 4 * 2, 6.0),
    "train-push-v0": ("train", "both", 512, 10.0),
    "train-undisturbed-v0": ("train", "detection", 128, 20.0),
    "teensize-stand-push-v0": ("eval", "both", 8 * 8 * 2, 6.0),
    "teensize-walk-push-v0": ("eval", "both", 8 * 6 * 4, 8.0),
    "teensize-train-push-v0": ("train", "both", 512, 10.0),
    "teensize-train-undisturbed-v0": ("train", "detection", 128, 20.0),
}
DIRECTIONS = {0.0, 45.0, 90.0, 135.0, 180.0, 225.0, 270.0, 315.0}


def _pushes(suite_name: str) -> list[tuple[dict[str, Any], Push]]:
    out = []
    for ep in load_suite(suite_name):
        (event,) = [e for e in ep.disturbances if isinstance(e, Push)]
        out.append((dict(ep.tags), event))
    return out


# ---------------------------------------------------------------------------- shipped suites
def test_the_published_set_is_exactly_the_expected_one() -> None:
    assert suite_names() == sorted(EXPECTED)
    assert set(PUBLISHED_HASHES) == set(EXPECTED)


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_suite_loads_with_its_declared_size(name: str) -> None:
    suite = load_suite(name)
    split, track, n, duration = EXPECTED[name]
    assert (suite.name, suite.version) == (name, 0)
    assert (suite.split, suite.track, len(suite), suite.episode_duration_s) == (
        split,
        track,
        n,
        duration,
    )
    assert [ep.id for ep in suite] == [f"{name}/{i:04d}" for i in range(n)]
    assert parse_suite(suite.to_dict(), name, expected_name=name) == suite  # round trip


@pytest.mark.parametrize("name", sorted(PUBLISHED_HASHES))
def test_published_suites_never_change(name: str) -> None:
    got = content_hash(load_suite(name))
    assert got == PUBLISHED_HASHES[name], (
        f"{name} changed (hash {got}); suites never change once published; make a -v1"
    )


def test_the_generator_reproduces_the_shipped_files_byte_for_byte() -> None:
    # A reviewer regenerates and diffs; this keeps the _v0 builders frozen with their files.
    for name, text in make_suites.build_all().items():
        assert suite_path(name).read_text(encoding="utf-8") == text, (
            f"{name}: the generator no longer writes the published file; suites never change "
            "once published; make a -v1"
        )


def test_list_suites_describes_every_suite() -> None:
    infos = list_suites()
    # Eval suites first, then training splits, each alphabetical.
    assert [i.name for i in infos] == sorted(EXPECTED, key=lambda n: (EXPECTED[n][0], n))
    for info in infos:
        split, track, n, duration = EXPECTED[info.name]
        assert (info.split, info.track, info.episodes, info.episode_duration_s) == (
            split,
            track,
            n,
            duration,
        )
        assert info.description


def test_suites_load_from_the_installed_package_path() -> None:
    # What a wheel install sees: package resources, not the source checkout's layout.
    for name in suite_names():
        resource = resources.files("pushbench.envs").joinpath("suite_data", f"{name}.json")
        assert resource.is_file()
        assert suite_path(name) == resource
        data = json.loads(resource.read_text(encoding="utf-8"))
        assert parse_suite(data, name, expected_name=name) == load_suite(name)
    with pytest.raises(ValueError, match=r"unknown suite 'walk-push-v9'.*stand-push-v0"):
        load_suite("walk-push-v9")


# ---------------------------------------------------------------------------- seeds
def test_seeds_unique_across_eval_suites_and_disjoint_from_train() -> None:
    eval_seeds: Counter[int] = Counter()
    train_seeds: Counter[int] = Counter()
    for name, (split, *_) in EXPECTED.items():
        (eval_seeds if split == "eval" else train_seeds).update(load_suite(name).seeds)
    assert max(eval_seeds.values()) == 1, "an eval seed is used by two episodes"
    assert max(train_seeds.values()) == 1
    assert not set(eval_seeds) & set(train_seeds)
    assert max(eval_seeds) < TRAIN_SEED_START <= min(train_seeds)


# ---------------------------------------------------------------------------- grids
def test_stand_push_grid() -> None:
    pushes = _pushes("stand-push-v0")
    cells = Counter((t["direction_deg"], t["impulse"]) for t, _ in pushes)
    impulses = sorted({t["impulse"] for t, _ in pushes})
    assert {d for d, _ in cells} == DIRECTIONS
    assert len(impulses) == 8 and set(cells.values()) == {2} and len(cells) == 64
    assert impulses[0] == 0.5 and impulses[-1] == 6.0
    ratios = [b / a for a, b in pairwise(impulses)]
    assert max(ratios) - min(ratios) < 0.01  # geometric
    for tags, p in pushes:
        assert math.isclose(p.impulse, tags["impulse"], rel_tol=1e-9)
        assert (p.duration, p.height, p.start_time, p.start_phase) == (0.1, 0.08, 2.0, None)
        assert p.direction_deg == tags["direction_deg"]


def test_walk_push_grid() -> None:
    suite = load_suite("walk-push-v0")
    assert {ep.command for ep in suite} == {(0.1, 0.0, 0.0)}
    pushes = _pushes("walk-push-v0")
    cells = Counter((t["direction_deg"], t["impulse"], t["phase"]) for t, _ in pushes)
    assert len(cells) == 8 * 6 * 4 and set(cells.values()) == {1}
    assert {t["phase"] for t, _ in pushes} == {0.0, 0.25, 0.5, 0.75}
    assert {t["direction_deg"] for t, _ in pushes} == DIRECTIONS
    for tags, p in pushes:
        assert math.isclose(p.impulse, tags["impulse"], rel_tol=1e-9)
        assert (p.start_time, p.start_phase, p.duration) == (3.0, tags["phase"], 0.1)


def test_walk_undisturbed_covers_the_commands_and_standing() -> None:
    suite = load_suite("walk-undisturbed-v0")
    assert all(not ep.disturbances for ep in suite)
    per_command = Counter((ep.motion, ep.command) for ep in suite)
    for cmd in [(0.1, 0, 0), (0.2, 0, 0), (-0.1, 0, 0), (0, 0.05, 0), (0, 0, 0.5)]:
        assert per_command["walk", tuple(float(c) for c in cmd)] == 4
    assert per_command["stand", (0.0, 0.0, 0.0)] == 4
    assert set(per_command.values()) == {4}


def test_sensor_faults_grid() -> None:
    suite = load_suite("sensor-faults-v0")
    faults = Counter()
    for ep in suite:
        sf = [e for e in ep.disturbances if isinstance(e, SensorFault)]
        pushes = [e for e in ep.disturbances if isinstance(e, Push)]
        assert len(sf) <= 1 and len(pushes) <= 1
        assert (ep.tags["fault"] == "none") == (not sf)
        assert (ep.tags["direction_deg"] is None) == (not pushes)
        if sf:
            assert (sf[0].kind, sf[0].magnitude) == (ep.tags["fault"], ep.tags["magnitude"])
            faults[sf[0].kind, sf[0].magnitude] += 1
    offsets = sorted(m for k, m in faults if k == "acc_offset")
    assert offsets == [-1.0, -0.6, -0.3, 0.3, 0.6, 1.0]
    assert ("noise", 3.0) in faults and ("dropout", 0.05) in faults
    assert any(k == "gyro_drift" for k, _ in faults)
    assert set(faults.values()) == {12}  # 2 motions x (2 undisturbed + 4 pushed)
    assert {ep.motion for ep in suite} == {"stand", "walk"}


def test_collisions_grid() -> None:
    suite = load_suite("collisions-v0")
    balls = [(ep.motion, ep.disturbances) for ep in suite]
    assert all(len(ev) == 1 and isinstance(ev[0], Collision) for _, ev in balls)
    cells = Counter((m, ev[0].direction_deg, ev[0].mass, ev[0].speed) for m, ev in balls)
    assert set(cells.values()) == {1}
    assert {c[1] for c in cells} == DIRECTIONS and {c[0] for c in cells} == {"stand", "walk"}
    assert min(c[2] for c in cells) == 0.2 and max(c[2] for c in cells) == 0.6
    assert min(c[3] for c in cells) == 2.0 and max(c[3] for c in cells) == 5.0


def test_kick_push_times_still_fall_inside_their_kick_phase() -> None:
    # The suite fixes push times, not phases; if the kick is retuned, they must still land in
    # the keyframe they are named after, or kick-push needs a -v1.
    names = ["shift", "lift", "windup", "kick", "retract", "down", "back"]
    ends = list(accumulate(kf[0] for kf in KickConfig().keyframes))
    segments = dict(zip(names, zip([0.0, *ends[:-1]], ends, strict=True), strict=True))
    suite = load_suite("kick-push-v0")
    assert Counter(ep.kick_leg for ep in suite) == {"left": 32, "right": 32}
    for tags, p in _pushes("kick-push-v0"):
        start, end = segments[tags["phase"]]
        assert start <= p.start_time and p.start_time + p.duration <= end, tags


def test_train_push_is_random_over_all_motions() -> None:
    suite = load_suite("train-push-v0")
    assert {ep.motion for ep in suite} == {"stand", "walk", "kick"}
    impulses = [e.impulse for ep in suite for e in ep.disturbances]
    assert min(impulses) < 0.5 and max(impulses) > 4.0
    assert len({ep.command for ep in suite if ep.motion == "walk"}) > 100
    assert all(1 <= len(ep.disturbances) <= 3 for ep in suite)


# ---------------------------------------------------------------------------- identity
def test_content_hash_ignores_layout_but_not_content(tmp_path: Path) -> None:
    suite = load_suite("kick-push-v0")
    data = json.loads(suite_path("kick-push-v0").read_text(encoding="utf-8"))
    path = tmp_path / "kick-push-v0.json"
    path.write_text(json.dumps(data, indent=4), encoding="utf-8")
    assert content_hash(load_suite(path)) == content_hash(suite)
    data["episodes"][0]["disturbances"][0]["force"] = 5  # int 5 == 5.0: same suite
    path.write_text(json.dumps(data), encoding="utf-8")
    assert content_hash(load_suite(path)) == content_hash(suite)
    data["episodes"][0]["disturbances"][0]["force"] = 5.5
    path.write_text(json.dumps(data), encoding="utf-8")
    assert content_hash(load_suite(path)) != content_hash(suite)
    assert '"seed":50000' in canonical_json(suite)


# ---------------------------------------------------------------------------- bad files
def _valid() -> dict[str, Any]:
    push = {"type": "push", "force": 10.0, "duration": 0.1, "direction_deg": 90.0}
    return {
        "name": "tiny-v0",
        "version": 0,
        "track": "both",
        "split": "eval",
        "description": "a small valid suite that each case breaks in one way",
        "episode_duration_s": 5.0,
        "episodes": [
            {
                "id": "tiny-v0/0",
                "motion": "stand",
                "command": [0, 0, 0],
                "kick_leg": None,
                "seed": 1,
                "disturbances": [push],
                "tags": {"impulse": 1.0},
            },
            {
                "id": "tiny-v0/1",
                "motion": "walk",
                "command": [0.1, 0.0, 0.2],
                "kick_leg": None,
                "seed": 2,
                "disturbances": [dict(push, start_phase=0.5)],
            },
            {
                "id": "tiny-v0/2",
                "motion": "kick",
                "command": [0.0, 0.0, 0.0],
                "kick_leg": "right",
                "seed": 3,
                "disturbances": [],
                "tags": {},
            },
        ],
    }


def _top(key: str, value: Any) -> Any:
    def edit(d: dict[str, Any]) -> None:
        d[key] = value

    return edit


def _ep(i: int, key: str, value: Any) -> Any:
    def edit(d: dict[str, Any]) -> None:
        d["episodes"][i][key] = value

    return edit


def _event(i: int, **changes: Any) -> Any:
    def edit(d: dict[str, Any]) -> None:
        d["episodes"][i]["disturbances"][0].update(changes)

    return edit


def _delete(i: int | None, key: str) -> Any:
    def edit(d: dict[str, Any]) -> None:
        del (d if i is None else d["episodes"][i])[key]

    return edit


EP0 = r"episode 0 \('tiny-v0/0'\): "
EP1 = r"episode 1 \('tiny-v0/1'\): "
EP2 = r"episode 2 \('tiny-v0/2'\): "
BAD_FILES = {
    "unknown suite field": (_top("author", "me"), r"field 'author': unknown fields \['author'\]"),
    "missing suite field": (_delete(None, "track"), r"field 'track': missing fields \['track'\]"),
    "bad track": (_top("track", "speed"), r"field 'track': must be one of"),
    "bad split": (_top("split", "test"), r"field 'split': must be one of"),
    "name is not the file name": (
        _top("name", "other-v0"),
        r"field 'name': 'other-v0' differs from the file name 'tiny-v0'",
    ),
    "version mismatch": (_top("version", 1), r"field 'version': 1 does not match the name"),
    "bad duration": (_top("episode_duration_s", -1), r"field 'episode_duration_s': must be"),
    "no episodes": (_top("episodes", []), r"field 'episodes': must be a non-empty list"),
    "unknown episode field": (
        _ep(1, "speed", 1),
        EP1 + r"field 'speed': unknown fields \['speed'\]",
    ),
    "missing episode field": (_delete(2, "seed"), EP2 + r"field 'seed': missing fields"),
    "bad motion": (_ep(0, "motion", "run"), EP0 + r"field 'motion': must be one of .*'run'"),
    "command beyond the limits": (
        _ep(1, "command", [0.3, 0.0, 0.0]),
        EP1 + r"field 'command': walk command vx=0.3 is outside the engine's limits",
    ),
    "yaw beyond the limits": (
        _ep(1, "command", [0.0, 0.0, -1.0]),
        EP1 + r"field 'command': walk command yaw_rate=-1.0 is outside",
    ),
    "command while standing": (
        _ep(0, "command", [0.1, 0, 0]),
        EP0 + r"field 'command': must be \[0, 0, 0\] for motion 'stand'",
    ),
    "malformed command": (_ep(1, "command", [0.1, 0.0]), EP1 + r"field 'command': must be \["),
    "kick without a leg": (
        _ep(2, "kick_leg", None),
        EP2 + r"field 'kick_leg': must be one of \('left', 'right'\) for a kick",
    ),
    "kick leg while walking": (
        _ep(1, "kick_leg", "left"),
        EP1 + r"field 'kick_leg': must be null for motion 'walk'",
    ),
    "bad id": (_ep(1, "id", "other/1"), r"episode 1 \('other/1'\): field 'id': must be"),
    "duplicate id": (
        _ep(2, "id", "tiny-v0/1"),
        r"episode 2 \('tiny-v0/1'\): field 'id': duplicate id 'tiny-v0/1', also episode 1",
    ),
    "duplicate seed": (_ep(2, "seed", 1), EP2 + r"field 'seed': duplicate seed 1, also episode 0"),
    "boolean seed": (_ep(2, "seed", True), EP2 + r"field 'seed': must be an integer"),
    "eval seed in the train range": (
        _ep(2, "seed", TRAIN_SEED_START),
        EP2 + r"field 'seed': eval seeds must be < 1000000",
    ),
    "event fails its validation": (
        _event(0, force=-1.0),
        EP0 + r"field 'disturbances\[0\]': Push.force must be a finite number > 0",
    ),
    "unknown event type": (
        _event(0, type="earthquake"),
        EP0 + r"field 'disturbances\[0\]': unknown disturbance type 'earthquake'",
    ),
    "unknown event field": (
        _event(0, angle=3),
        EP0 + r"field 'disturbances\[0\]': push event has unknown fields \['angle'\]",
    ),
    "event after the episode end": (
        _event(1, start_time=5.0),
        EP1 + r"field 'disturbances\[0\]': starts at 5.0 s, at or after the episode end",
    ),
    "gait phase while standing": (
        _event(0, start_phase=0.5),
        EP0 + r"field 'disturbances\[0\]': start_phase needs a gait phase",
    ),
    "tags not scalars": (_ep(0, "tags", {"a": [1]}), EP0 + r"field 'tags': must map names"),
}


@pytest.mark.parametrize("case", sorted(BAD_FILES))
def test_bad_file_is_rejected_naming_file_episode_field_and_reason(
    tmp_path: Path, case: str
) -> None:
    edit, message = BAD_FILES[case]
    data = copy.deepcopy(_valid())
    edit(data)
    path = tmp_path / "tiny-v0.json"
    path.write_text(json.dumps(data), encoding="utf-8")
    with pytest.raises(ValueError, match=re.escape(str(path)) + ": " + message):
        load_suite(path)


def test_the_valid_base_loads(tmp_path: Path) -> None:
    path = tmp_path / "tiny-v0.json"
    path.write_text(json.dumps(_valid()), encoding="utf-8")
    suite = load_suite(str(path))
    assert len(suite) == 3 and suite.episode("tiny-v0/2").kick_leg == "right"
    assert suite.episodes[1].disturbances[0] == Push(10.0, 0.1, 90.0, start_phase=0.5)


def test_unreadable_files_are_rejected(tmp_path: Path) -> None:
    path = tmp_path / "tiny-v0.json"
    path.write_text("{not json", encoding="utf-8")
    with pytest.raises(ValueError, match=re.escape(str(path)) + ": not valid JSON"):
        load_suite(path)
    with pytest.raises(ValueError, match="does not exist"):
        load_suite(tmp_path / "missing-v0.json")


# ---------------------------------------------------------------------------- teen-size suites
@pytest.mark.parametrize(
    ("teen", "kid"),
    [("teensize-stand-push-v0", "stand-push-v0"), ("teensize-walk-push-v0", "walk-push-v0")],
)
def test_teensize_suites_are_the_kidsize_grids_scaled_by_mass(teen: str, kid: str) -> None:
    """The teen-size suites run on the teen-size robot (their env kwargs say so, and their
    commands are within its limits) and are the kid-size grids cell by cell with the impulse
    x the robot masses' ratio (read from both models), pushed at the robot's push height: a
    push then changes either robot's velocity alike. A failure means the two robots' suites
    are not the same experiment at their sizes."""
    from pushbench.envs.robots import get_robot

    def mass(name: str) -> float:
        spec = get_robot(name).spec
        model = spec.load_model()
        return float(model.body_subtreemass[model.body(spec.trunk_body).id])

    ratio = mass("teensize") / mass("kidsize")
    teen_suite = load_suite(teen)
    assert teen_suite.robot == "teensize" and teen_suite.env_kwargs == {"robot": "teensize"}
    assert load_suite(kid).robot == "kidsize"
    height = get_robot("teensize").push_height
    for (t_tags, t_push), (k_tags, k_push) in zip(_pushes(teen), _pushes(kid), strict=True):
        assert t_tags["direction_deg"] == k_tags["direction_deg"]
        assert t_tags["phase"] == k_tags["phase"]
        assert t_push.impulse == pytest.approx(k_push.impulse * ratio, abs=2e-3)
        assert t_push.height == height and t_push.start_time == k_push.start_time
    walk = get_robot("teensize").walk
    for ep in teen_suite:
        walk.check_command(*ep.command)


def test_teensize_seeds_follow_the_seed_rule() -> None:
    """Each teen-size suite owns its block of seeds, eval below TRAIN_SEED_START and train
    above, none shared with any other suite: no agent is evaluated on a training seed."""
    seen: dict[int, str] = {}
    for name in suite_names():
        suite = load_suite(name)
        for seed in suite.seeds:
            assert seed not in seen, f"seed {seed} in {name} and {seen[seed]}"
            seen[seed] = name
        assert all((seed >= TRAIN_SEED_START) == (suite.split == "train") for seed in suite.seeds)


def test_every_robots_training_pushes_come_from_one_recipe() -> None:
    """If this fails, a robot's training pushes are no longer train-push-v0's draws at its
    scale (a copy of the recipe drifted): impulses outside the scaled range, heights above
    the scaled top, more than three pushes, or a push too late to fall from; or the
    kid-size recipe at the kid-size scale is not train-push-v0 itself."""
    ms = make_suites
    draw = ms._Draw(7)
    for motion in ("stand", "walk", "kick") * 40:
        pushes = ms.random_pushes(draw, motion, 0.6, 12.0, 0.2, 10.0)
        assert 1 <= len(pushes) <= 3
        for p in pushes:
            assert 0.6 - 1e-3 <= p.impulse <= 12.0 + 1e-3 and 0.0 <= p.height <= 0.2
            assert p.start_time < 9.0 and (motion == "walk" or p.start_phase is None)
    kid = ms.train_push_episodes(ms.SEED_BASE["train-push-v0"])
    assert kid == ms.train_push_v0()["episodes"]
