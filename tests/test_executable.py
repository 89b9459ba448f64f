"""Executable answers end to end: `lazymapf plan` and `lazymapf.plan` shortcut, time and write them."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest
from independent import dense_contacts

import lazymapf
from lazymapf.cli import main
from lazymapf.metric import path_length
from lazymapf.scene import load_scene

# Two facing Pandas 1 m apart sweeping through the space between them (one has to wait).
SCENE = """
[[arms]]
robot = "panda"
base = [-0.5, 0.0, 0.0]
start = [1.3, 0.6, 0.0, -1.6, 0.0, 2.2, 0.8]
goal = [-1.3, 0.6, 0.0, -1.6, 0.0, 2.2, 0.8]

[[arms]]
robot = "panda"
base = [0.5, 0.0, 0.0]
base_rpy = [0.0, 0.0, 3.141592653589793]
start = [1.3, 0.6, 0.0, -1.6, 0.0, 2.2, 0.8]
goal = [-1.3, 0.6, 0.0, -1.6, 0.0, 2.2, 0.8]

[[obstacles]]
type = "box"
size = [2.0, 1.0, 0.04]
position = [0.0, 0.0, -0.03]

[roadmap]
n = 300
"""

TRAJECTORY_KEYS = {"times", "arms", "duration_s", "velocity_limits", "acceleration_limits"}


@pytest.fixture
def scene_file(tmp_path, monkeypatch):
    monkeypatch.setenv("LAZYMAPF_CACHE", str(tmp_path / "cache"))
    path = tmp_path / "swap.toml"
    path.write_text(SCENE)
    return path


def _plan_json(scene_file, tmp_path, *flags) -> tuple[int, dict]:
    out = tmp_path / "out.json"
    code = main(["plan", str(scene_file), "--json", str(out), "-q", *flags])
    return code, json.loads(out.read_text())


def test_solved_json_has_trajectory_and_raw_cost(scene_file, tmp_path):
    code, payload = _plan_json(scene_file, tmp_path, "--csv", str(tmp_path / "traj.csv"))
    assert code == 0 and payload["status"] == "solved"
    paths = [np.array(a["path"]) for a in payload["arms"]]
    # one line per configuration and per trajectory sample: a readable file
    lines = (tmp_path / "out.json").read_text().splitlines()
    first = json.dumps(payload["arms"][0]["path"][0])
    assert any(line.strip().rstrip(",") == first for line in lines)
    assert len(lines) < 4 * len(payload["trajectory"]["times"]) + 200
    stats = payload["stats"]
    assert payload["cost"] == pytest.approx(sum(path_length(p) for p in paths))
    assert payload["cost"] <= stats["raw_cost"] + 1e-9
    assert stats["shortcuts"] >= 0 and stats["shortcut_time_s"] >= 0
    traj = payload["trajectory"]
    assert set(traj) == TRAJECTORY_KEYS
    times = np.array(traj["times"])
    assert times[0] == 0.0 and np.all(np.diff(times) > 0) and traj["duration_s"] == times[-1]
    assert len(traj["arms"]) == 2
    for arm, path in zip(traj["arms"], paths):
        pos, vel = np.array(arm["positions"]), np.array(arm["velocities"])
        assert pos.shape == vel.shape == (len(times), 7)
        np.testing.assert_array_equal(pos[0], path[0])
        np.testing.assert_array_equal(pos[-1], path[-1])
    np.testing.assert_allclose(traj["velocity_limits"][0], [2.175] * 4 + [2.61] * 3)
    np.testing.assert_allclose(traj["acceleration_limits"][0], [15, 7.5, 10, 12.5, 15, 20, 20])
    # the sampled trajectory, read as a path, is collision-free
    scene = load_scene(scene_file)
    positions = [np.array(a["positions"]) for a in traj["arms"]]
    assert not dense_contacts(scene.world, positions, 0.05, factor=4)
    # the CSV: time, then every arm's joints, one row per sample
    rows = list(csv.reader((tmp_path / "traj.csv").open()))
    assert rows[0] == ["time_s"] + [f"arm{i}/panda_joint{j}" for i in range(2) for j in range(1, 8)]
    table = np.array(rows[1:], dtype=float)
    np.testing.assert_array_equal(table[:, 0], times)
    np.testing.assert_array_equal(table[:, 1:], np.hstack(positions))


def test_json_text_is_json_with_rows_on_one_line():
    from lazymapf.cli import json_text

    payload = {"q": [1.0, -2.5e20, 1e-300], "empty": [],
               "rows": [[1, 2], [3.5, float("inf")]], "flags": [True, False], "mixed": [1, "x"],
               "odd": [float("nan"), np.float64(0.1)], "deep": {"t": [0.0, 0.5]}}
    text = json_text(payload)
    assert json.dumps(json.loads(text)) == json.dumps(payload)
    assert '"q": [1.0, -2.5e+20, 1e-300]' in text and '"t": [0.0, 0.5]' in text
    assert "[3.5, Infinity]" in text and "[NaN, 0.1]" in text
    # a string that looks like a row placeholder is kept as it is
    trap = {"name": "\u0091row0\u0092", **payload}
    assert json.dumps(json.loads(json_text(trap))) == json.dumps(trap)


def test_no_shortcut_returns_the_planner_path(scene_file, tmp_path):
    code, raw = _plan_json(scene_file, tmp_path, "--no-shortcut")
    assert code == 0
    assert raw["stats"]["raw_cost"] == raw["cost"] and "shortcuts" not in raw["stats"]
    assert "trajectory" in raw  # still timed
    plan = lazymapf.plan(scene_file, shortcut=False)  # the library's default planner is the CLI's
    for a, p in zip(raw["arms"], plan.paths):
        np.testing.assert_array_equal(np.array(a["path"]), p)
    _, short = _plan_json(scene_file, tmp_path)
    assert short["stats"]["raw_cost"] == pytest.approx(raw["cost"])
    assert short["cost"] <= raw["cost"]


def test_library_defaults_match_the_command_line(scene_file, tmp_path):
    _, payload = _plan_json(scene_file, tmp_path)
    plan = lazymapf.plan(scene_file)
    assert plan.trajectory is not None and plan.raw_cost == pytest.approx(payload["stats"]["raw_cost"])
    for a, p in zip(payload["arms"], plan.paths):
        np.testing.assert_array_equal(np.array(a["path"]), p)


def test_scales_slow_the_trajectory(scene_file, tmp_path):
    _, fast = _plan_json(scene_file, tmp_path)
    _, slow = _plan_json(scene_file, tmp_path, "--velocity-scale", "0.5", "--acceleration-scale", "0.25")
    assert slow["trajectory"]["duration_s"] == pytest.approx(2 * fast["trajectory"]["duration_s"], rel=1e-3)
    np.testing.assert_allclose(slow["trajectory"]["velocity_limits"][0],
                               0.5 * np.array(fast["trajectory"]["velocity_limits"][0]))


def test_unsolved_json_has_no_trajectory(scene_file, tmp_path):
    code, payload = _plan_json(scene_file, tmp_path, "--time-limit", "1e-6",
                               "--csv", str(tmp_path / "traj.csv"))
    assert code == 1 and payload["status"] == "timeout"
    assert "trajectory" not in payload and "raw_cost" not in payload["stats"]
    rows = list(csv.reader((tmp_path / "traj.csv").open()))  # no samples: the header alone
    assert len(rows) == 1 and rows[0][0] == "time_s" and len(rows[0]) == 15


@pytest.mark.parametrize("flag", ["--velocity-scale", "--acceleration-scale"])
@pytest.mark.parametrize("value", ["0", "-1", "1.5", "nan"])
def test_bad_scale_exits_2(scene_file, tmp_path, capsys, flag, value):
    assert main(["plan", str(scene_file), "-q", flag, value]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and flag in err and "Traceback" not in err


def test_scene_planner_keys(scene_file, tmp_path):
    text = scene_file.read_text() + "\n[planner]\nshortcut = false\nvelocity_scale = 0.5\n"
    scene_file.write_text(text)
    _, payload = _plan_json(scene_file, tmp_path)
    assert "shortcuts" not in payload["stats"]
    np.testing.assert_allclose(payload["trajectory"]["velocity_limits"][0], [1.0875] * 4 + [1.305] * 3)
    scene_file.write_text(text.replace("velocity_scale = 0.5", "velocity_scale = 2.0"))
    assert main(["plan", str(scene_file), "-q"]) == 2


def test_every_planner_is_post_processed(scene_file, tmp_path):
    _, payload = _plan_json(scene_file, tmp_path, "--planner", "rrtconnect")
    assert payload["status"] == "solved" and "trajectory" in payload
    assert payload["cost"] <= payload["stats"]["raw_cost"]
