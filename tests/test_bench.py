"""The benchmark harness: suite parsing, sweep rows, resume, report, dask executor, CLI errors."""

from __future__ import annotations

import argparse
import csv
import shutil
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest

from lazymapf.bench import SuiteError, load_suite, run_suite, write_report
from lazymapf.bench.commands import add_bench_commands
from lazymapf.bench.runner import COLUMNS, KEY_COLUMNS, TIME_COLUMNS

TINY = """
[suite]
name = "tiny"
planners = ["leastar", "astar"]
n = [200]
eps = [1.0, 2.0]
time_limit = 20.0

[[scenes]]
generate = "tabletop"
robot = "panda"
boxes = 4
queries = 2
seed = 3

[quick]
eps = [2.0]
"""
EXPECTED_RUNS = 2 * 2 * 2  # planners x queries x eps


@pytest.fixture(scope="module")
def cache_dir(tmp_path_factory):
    """A private roadmap cache; spawned workers inherit the environment variable."""
    with pytest.MonkeyPatch.context() as mp:
        path = tmp_path_factory.mktemp("lzcache")
        mp.setenv("LAZYMAPF_CACHE", str(path))
        yield path


@pytest.fixture(scope="module")
def suite_file(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("suite") / "tiny.toml"
    path.write_text(TINY)
    return path


def _rows(csv_path: Path) -> list[dict]:
    with open(csv_path, newline="") as fh:
        return list(csv.DictReader(fh))


def _comparable(rows: list[dict]) -> list[tuple]:
    return sorted(tuple(r[c] for c in COLUMNS if c not in TIME_COLUMNS) for r in rows)


@pytest.fixture(scope="module")
def local_run(cache_dir, suite_file, tmp_path_factory) -> Path:
    """The tiny suite swept once on the default local process pool."""
    out = tmp_path_factory.mktemp("local")
    run_suite(load_suite(suite_file), out, jobs=2, progress=False)
    return out


def test_quick_overrides(suite_file):
    assert load_suite(suite_file).eps == [1.0, 2.0]
    assert load_suite(suite_file).certified == [True]  # what `lazymapf plan` does
    assert load_suite(suite_file, quick=True).eps == [2.0]


def test_sweep_writes_one_row_per_run(local_run):
    rows = _rows(local_run / "results.csv")
    assert len(rows) == EXPECTED_RUNS
    assert list(rows[0]) == COLUMNS
    keys = {tuple(r[c] for c in KEY_COLUMNS) for r in rows}
    assert len(keys) == EXPECTED_RUNS
    assert {r["planner"] for r in rows} == {"leastar", "astar"}
    assert {r["query"] for r in rows} == {"0", "1"}
    assert {r["eps"] for r in rows} == {"1", "2"}
    assert all(r["n"] == "200" and r["robots"] == "panda" and r["arms"] == "1" for r in rows)
    assert all(r["status"] in ("solved", "timeout", "no_solution") for r in rows)
    # Generated scenes are kept next to the results, deterministic per seed.
    assert sorted(p.name for p in (local_run / "scenes").iterdir()) == [
        "tabletop-panda-b4-s3_q00.toml", "tabletop-panda-b4-s3_q01.toml"]


def test_resume_redoes_only_missing_runs(local_run, suite_file, tmp_path):
    out = tmp_path / "resume"
    shutil.copytree(local_run, out)
    rows = _rows(out / "results.csv")
    dropped, kept = rows[3], rows[:3] + rows[4:]
    with open(out / "results.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=COLUMNS)
        w.writeheader()
        w.writerows(kept)
    # Any concurrent.futures executor will do; a thread pool keeps the test fast.
    with ThreadPoolExecutor(1) as pool:
        run_suite(load_suite(suite_file), out, executor=pool, progress=False)
    after = _rows(out / "results.csv")
    assert len(after) == EXPECTED_RUNS
    assert after[:-1] == kept  # finished rows untouched, not rerun
    assert _comparable([after[-1]]) == _comparable([dropped])


def test_report_writes_tables_and_plots(local_run, tmp_path):
    written = write_report(local_run / "results.csv", tmp_path, title="tiny")
    md = (tmp_path / "tables.md").read_text()
    # The suite does not say: certified checks, the planners' default.
    assert "| leastar+cert | 1 |" in md and "| astar+cert | 2 |" in md
    assert "LEA*/A* edge evaluations" in md
    pngs = [p for p in written if p.suffix == ".png"]
    assert pngs and all(p.stat().st_size > 1000 for p in pngs)


def test_dask_executor_gives_the_same_rows(local_run, suite_file, tmp_path):
    distributed = pytest.importorskip("distributed", reason="dask.distributed is not installed "
                                                            "(pip install 'lazymapf[bench]')")
    # In-process worker, but a real TCP scheduler on loopback, as a remote one would be.
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                                  protocol="tcp", host="127.0.0.1",
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        run_suite(load_suite(suite_file), tmp_path, executor=client.get_executor(),
                  progress=False)
    assert _comparable(_rows(tmp_path / "results.csv")) == \
        _comparable(_rows(local_run / "results.csv"))


def _bench(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(prog="lazymapf")
    add_bench_commands(parser.add_subparsers(dest="command", required=True))
    args = parser.parse_args(["bench", *argv])
    return args.func(args)


@pytest.mark.parametrize("text, needle", [
    ("[suite]\nname = 'x'\nplanners = ['nope']\n[[scenes]]\nglob = '*.toml'\n", "unknown planner"),
    ("[suite]\nname = 'x'\nplanners = ['astar']\neps = [0.5]\n[[scenes]]\nglob = '*.toml'\n",
     ".eps"),
    ("[suite]\nname = 'x'\nplanners = ['astar']\n[[scenes]]\ngenerate = 'moon'\n",
     "unknown generator"),
    ("[suite]\nname = 'x'\nplanners = ['astar']\n", "[[scenes]]"),
    ("[suite\n", "not valid TOML"),
])
def test_bad_suite_exits_2_with_one_line(tmp_path, capsys, text, needle):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    assert _bench([str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and needle in err and "Traceback" not in err
    assert not (tmp_path / "out").exists()


def test_glob_matching_nothing_is_a_suite_error(tmp_path):
    path = tmp_path / "s.toml"
    path.write_text("[suite]\nname = 'x'\nplanners = ['astar']\n[[scenes]]\nglob = 'none/*.toml'\n")
    with pytest.raises(SuiteError, match="no file matches"):
        run_suite(load_suite(path), tmp_path / "out", progress=False)


CERTIFIED = """
[suite]
name = "tiny-certified"
planners = ["leastar"]
n = [200]
eps = [2.0]
certified = [false, true]
recheck = true
time_limit = 20.0

[[scenes]]
generate = "tabletop"
robot = "panda"
boxes = 4
queries = 2
seed = 3

[[scenes]]
generate = "workcell"
robot = "panda"
arms = 2
boxes = 2
queries = 1
seed = 5
planners = ["cbls"]
"""


@pytest.fixture(scope="module")
def certified_run(cache_dir, tmp_path_factory) -> Path:
    """The certified tiny suite, swept in-process (a thread pool)."""
    root = tmp_path_factory.mktemp("certified")
    (root / "tiny.toml").write_text(CERTIFIED)
    with ThreadPoolExecutor(2) as pool:
        run_suite(load_suite(root / "tiny.toml"), root / "out", executor=pool, progress=False)
    return root / "out"


def test_certified_axis_and_recheck(certified_run):
    rows = _rows(certified_run / "results.csv")
    assert list(rows[0]) == COLUMNS and COLUMNS[-2:] == ["certified", "recheck_contacts"]
    assert "certified" in KEY_COLUMNS
    # leastar on the 2 tabletop queries, cbls (the entry's own planners) on the workcell,
    # each plain and certified.
    assert sorted((r["planner"], r["arms"], r["certified"]) for r in rows) == sorted(
        [("leastar", "1", c) for c in ("false", "true") for _ in range(2)]
        + [("cbls", "2", c) for c in ("false", "true")])
    for r in rows:
        if r["status"] == "solved":
            assert r["recheck_contacts"].isdigit()
        else:
            assert r["recheck_contacts"] == ""
    certified = [r for r in rows if r["certified"] == "true" and r["status"] == "solved"]
    assert certified and all(r["recheck_contacts"] == "0" for r in certified)


def test_certified_report_labels_and_recheck_table(certified_run, tmp_path):
    write_report(certified_run / "results.csv", tmp_path, title="tiny")
    md = (tmp_path / "tables.md").read_text()
    assert "| leastar | 2 |" in md and "| leastar+cert | 2 |" in md
    assert "| cbls | 2 |" in md and "| cbls+cert | 2 |" in md
    assert "| planner | solved | re-checked | rejected |" in md
    rows = _rows(certified_run / "results.csv")
    solved = sum(r["status"] == "solved" and r["planner"] == "leastar" and r["certified"] == "true"
                 for r in rows)
    assert f"| leastar+cert | {solved} | {solved} | 0 |" in md
    assert "leastar+cert/leastar time" in md


def test_resume_keeps_certified_runs_apart(certified_run, tmp_path):
    out = tmp_path / "resume"
    shutil.copytree(certified_run, out)
    rows = _rows(out / "results.csv")
    kept = [r for r in rows if not (r["certified"] == "true" and r["planner"] == "leastar")]
    with open(out / "results.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=COLUMNS)
        w.writeheader()
        w.writerows(kept)
    path = certified_run.parent / "tiny.toml"
    with ThreadPoolExecutor(1) as pool:
        run_suite(load_suite(path), out, executor=pool, progress=False)
    after = _rows(out / "results.csv")
    assert after[:len(kept)] == kept
    assert sorted((r["planner"], r["certified"]) for r in after[len(kept):]) == \
        [("leastar", "true")] * 2


@pytest.mark.parametrize("field, value, needle", [
    ("certified", "true", "list of booleans"),
    ("certified", "[1, 0]", "list of booleans"),
    ("recheck", "1", "true or false"),
    ("heuristic", "'euclid'", "roadmap, l1"),
])
def test_bad_certified_fields(tmp_path, field, value, needle):
    path = tmp_path / "s.toml"
    path.write_text(f"[suite]\nname = 'x'\nplanners = ['astar']\n{field} = {value}\n"
                    f"[[scenes]]\nglob = '*.toml'\n")
    with pytest.raises(SuiteError, match=needle):
        load_suite(path)


def test_suite_heuristic_reaches_the_roadmap_planners(suite_file, tmp_path):
    from lazymapf.bench.runner import expand_runs, materialise_scenes, run_settings
    assert load_suite(suite_file).heuristic == "roadmap"  # what `lazymapf plan` does
    path = tmp_path / "paper.toml"
    path.write_text(suite_file.read_text().replace("time_limit = 20.0",
                                                   "time_limit = 20.0\nheuristic = 'l1'"))
    suite = load_suite(path)
    runs = expand_runs(suite, materialise_scenes(suite, tmp_path / "out"))
    assert runs and all(run_settings(r)["heuristic"] == "l1" for r in runs)


def test_scene_entry_overrides(tmp_path):
    path = tmp_path / "s.toml"
    path.write_text("[suite]\nname = 'x'\nplanners = ['astar']\n"
                    "[[scenes]]\nglob = '*.toml'\nplanners = ['cbls']\nn = [5000]\neps = [2]\n"
                    "[[scenes]]\nglob = '*.toml'\nplanners = ['nope']\n")
    with pytest.raises(SuiteError, match=r"#2 \.planners: unknown planner"):
        load_suite(path)
    path.write_text("[suite]\nname = 'x'\nplanners = ['astar']\n"
                    "[[scenes]]\nglob = '*.toml'\nrobot = 'panda'\n")
    with pytest.raises(SuiteError, match="a glob entry takes no other field"):
        load_suite(path)


def test_dense_contacts_names_step_fraction_and_pair():
    import numpy as np

    from lazymapf.validate import PairwiseChecker, dense_contacts
    from lazymapf.world import World, make_obstacle, se3
    from robots import load_robot

    robot = load_robot("panda")
    q0 = robot.neutral
    world0 = World([(robot, se3([0, 0, 0]))])
    hand = world0.arms[0].frame_pose(q0, "panda_hand").translation
    # A box around the hand at q0, and a free configuration away from it.
    box = make_obstacle("box", se3(hand), size=[0.3, 0.3, 0.3], name="block")
    world = World([(robot, se3([0, 0, 0]))], [box])
    checker = PairwiseChecker(world)
    assert not checker.free(q0)
    rng = np.random.default_rng(0)
    for _ in range(200):
        q1 = rng.uniform(robot.lower, robot.upper)
        if checker.free(q1):
            break
    assert checker.free(q1)
    path = np.stack([q1, q0, q1])
    contacts = dense_contacts(world, [path], resolution=0.05)
    assert contacts
    assert all(c.step in (0, 1) and 0.0 <= c.fraction <= 1.0 for c in contacts)
    assert any(c.step == 0 and c.fraction == 1.0 for c in contacts)  # the waypoint q0, once
    assert not any(c.step == 1 and c.fraction == 0.0 for c in contacts)
    assert all("block" in c.pair or all(n.startswith("arm0/") for n in c.pair) for c in contacts)
    assert any("block" in c.pair for c in contacts)
    # Denser sampling finds at least as many contact samples; a path that stays put has none.
    assert len(dense_contacts(world, [path], 0.05, factor=8)) >= len(contacts)
    assert dense_contacts(world, [np.stack([q1, q1])], 0.05) == []
