"""The facade (lazymapf.plan, Session), the planner registry, typed settings and the planner base."""

from __future__ import annotations

import json
from importlib import resources

import numpy as np
import pytest
from independent import assert_dense_valid, assert_plan_shape

import lazymapf
from lazymapf import session as session_module
from lazymapf.cli import main
from lazymapf.evaluator import Evaluator
from lazymapf.planners import make_planner, planner_class, planner_names
from lazymapf.problem import Outcome, Planner, PlannerError, Problem
from lazymapf.result import Status
from lazymapf.scene import SceneError, load_scene, parse_scene
from lazymapf.settings import CBSSettings, PlannerSettings, SearchSettings, SettingsError
from lazymapf.world import World, make_obstacle, se3

DEMO = resources.files("lazymapf") / "scenes" / "three_pandas.toml"
N = 150  # small roadmaps: a few hundred vertices at most in tests

TWO_PANDAS = """
[[arms]]
robot = "panda"
base = [0.0, 0.0, 0.0]
start = [1.3, 0.6, 0.0, -1.6, 0.0, 2.2, 0.8]
goal = [-1.3, 0.6, 0.0, -1.6, 0.0, 2.2, 0.8]

[[arms]]
robot = "panda"
base = [1.2, 0.0, 0.0]
start = [-1.3, 0.6, 0.0, -1.6, 0.0, 2.2, 0.8]
goal = [1.3, 0.6, 0.0, -1.6, 0.0, 2.2, 0.8]

[[obstacles]]
type = "box"
size = [3.0, 2.0, 0.04]
position = [0.6, 0.0, -0.03]

[roadmap]
n = 150

[planner]
name = "cbls"
eps = 1.5
"""


@pytest.fixture
def cache(tmp_path, monkeypatch):
    """A private roadmap cache for lazymapf.plan and the CLI."""
    monkeypatch.setenv("LAZYMAPF_CACHE", str(tmp_path / "cache"))
    return tmp_path / "cache"


@pytest.fixture
def two_pandas(tmp_path):
    path = tmp_path / "two_pandas.toml"
    path.write_text(TWO_PANDAS, encoding="utf-8")
    return path


def _without_times(payload: dict) -> dict:
    out = json.loads(json.dumps(payload))
    out.pop("time_s")
    out["stats"].pop("time_s")
    out["stats"].pop("shortcut_time_s", None)
    return out


# ---------------------------------------------------------------- the facade

def test_package_exports_the_facade():
    assert lazymapf.__version__ and lazymapf.__version__ != "0+unknown"
    assert set(lazymapf.__all__) == set(lazymapf._EXPORTS) | {"__version__"}
    for name in ("plan", "Session", "Plan", "Status", "PlannerSettings", "CBSSettings",
                 "SearchSettings", "load_scene", "planner_names"):
        assert name in lazymapf.__all__
        assert getattr(lazymapf, name) is not None
    with pytest.raises(AttributeError):
        _ = lazymapf.no_such_name


def test_one_call_plans_a_scene_file_certified(cache, two_pandas):
    plan = lazymapf.plan(two_pandas)
    assert isinstance(plan, lazymapf.Plan)
    assert plan.planner == "cbls" and plan.eps == 1.5  # the scene's [planner] table
    assert plan.certified is True and plan.resolution == 0.05  # the CLI's defaults
    assert plan.solved, plan.status
    scene = load_scene(two_pandas)
    assert_plan_shape(scene.problem, plan)
    assert assert_dense_valid(scene.world, plan, plan.resolution) > 0  # samples checked, none in contact
    # Roadmaps are the scene's size, built in the cache.
    assert len(list(cache.glob("panda-*-n150-*.npz"))) == 1


def test_library_default_is_the_cli_default(cache, two_pandas, tmp_path):
    out = tmp_path / "cli.json"
    code = main(["plan", str(two_pandas), "--json", str(out), "-q"])
    library = lazymapf.plan(two_pandas).to_json(load_scene(two_pandas).robot_names)
    cli = json.loads(out.read_text())
    assert code == 0
    assert _without_times(library) == _without_times(cli)
    assert cli["stats"]["certified"] is True


def test_one_call_reports_building_only_when_asked(cache, two_pandas, capfd):
    lazymapf.plan(two_pandas, shortcut=False)  # builds the roadmap, quietly
    assert capfd.readouterr().err == ""
    for f in cache.glob("*.npz"):
        f.unlink()
    lazymapf.plan(two_pandas, progress=True, shortcut=False)
    assert "panda" in capfd.readouterr().err  # the build's progress line names the robot


def test_overrides_reach_the_planner(cache, two_pandas):
    plan = lazymapf.plan(two_pandas, "cbs", eps=1.0, certified=False, wait_cost=0.5)
    assert plan.planner == "cbs" and plan.eps == 1.0 and plan.certified is False
    assert plan.extra["wait_cost"] == 0.5


def test_session_keeps_roadmaps_and_evaluator(two_pandas, tmp_path, monkeypatch):
    loads = []
    real = session_module.get_roadmap

    def counting(robot, params, **kw):
        loads.append(params)
        return real(robot, params, **kw)

    monkeypatch.setattr(session_module, "get_roadmap", counting)
    session = lazymapf.Session(two_pandas, cache_dir=tmp_path / "cache")
    first = session.plan()
    again = session.plan()  # the same query: every motion is in the evaluator's cache
    back = session.plan(starts=session.problem.goals, goals=session.problem.starts)
    assert first.solved and again.solved and back.solved
    assert len(loads) == 1  # two arms of one model, three queries: one roadmap
    assert again.stats.edge_evaluations == 0 and again.stats.cache_hits > 0
    for p, q in zip(first.paths, again.paths):
        np.testing.assert_array_equal(p, q)
    np.testing.assert_array_equal(back.paths[0][0], session.problem.goals[0])
    np.testing.assert_array_equal(back.paths[0][-1], session.problem.starts[0])
    _, settings = session.settings()
    assert session.evaluator(settings) is session.evaluator(settings)
    # Another checking mode is another evaluator; another size another roadmap.
    assert session.evaluator(settings.replace(certified=False)) is not session.evaluator(settings)
    session.roadmaps(settings.replace(n=120))
    assert len(loads) == 2


def test_session_checks_given_endpoints(two_pandas, tmp_path):
    session = lazymapf.Session(two_pandas, cache_dir=tmp_path / "cache")
    # Arm 1 reaching down into the table
    below = np.array([0.0, 1.7, 0.0, -0.2, 0.0, 0.5, 0.0])
    with pytest.raises(SceneError, match="in collision"):
        session.plan(starts=[below, session.problem.starts[1]])
    with pytest.raises(PlannerError, match="starts: 1 configurations for 2 arms"):
        session.plan(starts=[below])


# ---------------------------------------------------------------- the registry

def test_registry_names_every_planner():
    assert set(planner_names()) == {"cbls", "cbs", "leastar", "astar", "lazysp", "rrtconnect"}
    for name in planner_names():
        cls = planner_class(name)
        assert issubclass(cls, Planner) and cls.name == name


def test_unknown_planner_is_one_clear_error(two_pandas, capsys):
    with pytest.raises(PlannerError, match="unknown planner 'nope'; known: astar, cbls"):
        make_planner("nope")
    assert main(["plan", str(two_pandas), "--planner", "nope", "-q"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "unknown planner 'nope'" in err[0]


def test_scene_validation_asks_the_registry():
    data = {"arms": [{"robot": "panda", "start": [0.0, -0.8, 0.0, -2.3, 0.0, 1.6, 0.8],
                      "goal": [0.5, -0.8, 0.0, -2.3, 0.0, 1.6, 0.8]}],
            "planner": {"name": "nope"}}
    with pytest.raises(SceneError, match="expected one of astar, cbls, cbs, lazysp, leastar, rrtconnect"):
        parse_scene(data, check=False)


def test_cbs_without_roadmaps_fails_early():
    with pytest.raises(PlannerError, match="'cbs' plans on roadmaps"):
        make_planner("cbs")
    with pytest.raises(PlannerError, match="'cbls' plans on roadmaps"):
        make_planner("cbls", [])


def test_wrong_roadmap_count_fails_before_planning(two_panda_world, panda):
    from lazymapf.roadmap.graph import Roadmap

    q = np.zeros(panda.dof)
    rm = Roadmap.from_edges(np.zeros((1, panda.dof)), np.zeros((0, 2), dtype=int))
    planner = make_planner("cbs", [rm])
    with pytest.raises(PlannerError, match="one roadmap per arm: 2 arms, 1 roadmaps"):
        planner.plan(Problem(two_panda_world, [q, q], [q, q]), Evaluator(two_panda_world))


def test_single_arm_planner_on_three_arms_is_one_clear_error(capsys):
    with pytest.raises(PlannerError, match="'leastar' plans at most 1 arm; the problem has 3"):
        lazymapf.Session(DEMO).settings("leastar")
    assert main(["plan", str(DEMO), "--planner", "lazysp", "-q"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "plans at most 1 arm" in err[0]


def test_replanning_needs_a_planner_for_moving_obstacles():
    from lazymapf.replan import simulate

    scene = load_scene(resources.files("lazymapf") / "scenes" / "crossing_box.toml")
    with pytest.raises(PlannerError, match="'rrtconnect' cannot plan around moving obstacles; "
                                           "use cbls or cbs"):
        simulate(scene, 1, planner="rrtconnect")


# ---------------------------------------------------------------- settings

def test_settings_are_typed_and_checked():
    s = CBSSettings(eps=2, max_ct_nodes=10)
    assert s.eps == 2.0 and isinstance(s.eps, float) and s.certified is True
    assert s.n == SearchSettings().n == lazymapf.settings.DEFAULT_N
    with pytest.raises(SettingsError, match="eps must be a finite number >= 1, got 0.5"):
        CBSSettings(eps=0.5)
    with pytest.raises(SettingsError, match="max_ct_nodes must be an integer >= 1, got 0"):
        CBSSettings(max_ct_nodes=0)
    with pytest.raises(SettingsError, match="certified must be true or false"):
        PlannerSettings(certified="yes")
    with pytest.raises(SettingsError, match="time_limit must be positive"):
        s.replace(time_limit=0)
    with pytest.raises(TypeError):
        PlannerSettings(eps=2.0)  # not a setting of every planner
    with pytest.raises(SettingsError, match="eps: not a setting of PlannerSettings"):
        PlannerSettings().replace(eps=2.0)


@pytest.mark.parametrize("argv, needle", [
    (["--simplify"], "--simplify does not apply to planner 'cbls'"),
    (["--planner", "rrtconnect", "--n", "50"], "--n does not apply to planner 'rrtconnect'"),
    (["--planner", "rrtconnect", "--focal-w", "1.5"], "--focal-w does not apply"),
    (["--planner", "rrtconnect", "--eps", "2"], "--eps does not apply"),
    (["--eps", "0.5"], "--eps must be a finite number >= 1, got 0.5"),
    (["--n", "0"], "--n must be an integer >= 1, got 0"),
    (["--max-ct-nodes", "0"], "--max-ct-nodes must be an integer >= 1, got 0"),
])
def test_inapplicable_or_bad_options_are_rejected(argv, needle, capsys):
    assert main(["plan", str(DEMO), *argv, "-q"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and needle in err[0], err


def test_inapplicable_keyword_is_rejected():
    with pytest.raises(SettingsError, match="simplify does not apply to planner 'cbls'"):
        lazymapf.plan(DEMO, simplify=True)


@pytest.mark.parametrize("scene", [3, None, ["scene.toml"]])
def test_a_scene_that_is_neither_a_scene_nor_a_path_is_named(scene):
    with pytest.raises(TypeError, match="scene: a Scene or the path of a scene file, got "):
        lazymapf.plan(scene)


def test_scene_settings_of_another_planner(tmp_path, two_pandas):
    # A [planner] key the scene's own planner does not take is an error naming the file ...
    bad = tmp_path / "bad.toml"
    bad.write_text(TWO_PANDAS.replace('name = "cbls"', 'name = "rrtconnect"'), encoding="utf-8")
    with pytest.raises(SettingsError, match=r"bad.toml: \[planner\] .eps does not apply to "
                                            r"planner 'rrtconnect'"):
        lazymapf.Session(bad).settings()
    # ... and ignored when another planner is chosen over the scene's.
    name, settings = lazymapf.Session(two_pandas).settings("rrtconnect")
    assert name == "rrtconnect" and not hasattr(settings, "eps")


def test_scene_tables_give_the_defaults(two_pandas, tmp_path):
    text = TWO_PANDAS.replace("n = 150", "n = 120\nseed = 4").replace(
        "eps = 1.5", "eps = 1.5\nwait_cost = 0.25\nmax_ct_nodes = 50")
    path = tmp_path / "tables.toml"
    path.write_text(text, encoding="utf-8")
    session = lazymapf.Session(path)
    _, s = session.settings()
    assert (s.eps, s.n, s.seed, s.wait_cost, s.max_ct_nodes) == (1.5, 120, 4, 0.25, 50)
    _, s = session.settings(None, {"eps": 3.0, "n": 130, "seed": 1})
    assert (s.eps, s.n, s.seed, s.wait_cost) == (3.0, 130, 1, 0.25)
    params = session.roadmap_params(s)
    assert params[0][1].n == 130 and params[0][1].seed == 1


# ---------------------------------------------------------------- the planner base

class _Toy(Planner):
    """Checks a fixed number of motions, then answers a straight start-goal path."""

    name = "toy"
    checks = 3

    def _setup(self, problem, evaluator, settings):
        evaluator.motion_valid(0, problem.starts[0], problem.starts[0] + 0.01)  # not counted

    def _solve(self, problem, evaluator, settings, deadline):
        for k in range(self.checks):
            evaluator.motion_valid(0, problem.starts[0], problem.starts[0] + 0.1 * (k + 2))
        paths = [np.stack([s, g]) for s, g in zip(problem.starts, problem.goals)]
        return Outcome(self.status, paths if self.status is Status.SOLVED else [])

    status = Status.SOLVED


@pytest.fixture(scope="module")
def one_panda_problem(panda):
    world = World([(panda, se3([0.0, 0.0, 0.0]))],
                  [make_obstacle("box", se3([0.0, 0.0, -0.03]), size=[2.0, 2.0, 0.04])])
    q = np.array([0.0, -0.8, 0.0, -2.3, 0.0, 1.6, 0.8])
    return Problem(world, [q], [q + 0.3])


class _FailsItsCertificate(Planner):
    """Answers a motion into the table, then, searching again, runs out of time."""

    name = "fails"
    settings_type = SearchSettings

    def __init__(self):
        super().__init__()
        self.rounds = 0

    def _solve(self, problem, evaluator, settings, deadline):
        self.rounds += 1
        if self.rounds == 1:
            down = np.array([0.0, 1.7, 0.0, -0.1, 0.0, 1.6, 0.8])  # the hand in the table
            return Outcome(Status.SOLVED, [np.stack([problem.starts[0], down])])
        return Outcome(Status.TIMEOUT, extra={"reason": "the time limit ran out"})


def test_a_timeout_after_failed_certificates_says_in_which_round(one_panda_problem):
    ev = Evaluator(one_panda_problem.world, certified=True)
    plan = _FailsItsCertificate().plan(one_panda_problem, ev, SearchSettings())
    assert not plan.solved and plan.extra["certification_rounds"] == 2
    assert plan.extra["reason"] == ("the time limit ran out (certification round 2, after 1 "
                                    "screened answer failed its certificate)")


def test_base_owns_clock_counters_and_plan(one_panda_problem):
    ev = Evaluator(one_panda_problem.world)
    ev.motion_valid(0, one_panda_problem.starts[0], one_panda_problem.goals[0])  # earlier work
    plan = _Toy().plan(one_panda_problem, ev)
    assert plan.solved and plan.planner == "toy" and plan.eps == 1.0
    assert plan.stats.edge_evaluations == _Toy.checks  # neither set-up nor earlier work
    assert plan.time_s > 0 and plan.stats.time_s == plan.time_s
    assert plan.cost == pytest.approx(0.3 * 7)
    assert plan.resolution == ev.resolution and plan.certified is False


def test_base_assembles_failures(one_panda_problem):
    toy = _Toy()
    toy.status = Status.TIMEOUT
    plan = toy.plan(one_panda_problem, Evaluator(one_panda_problem.world))
    assert plan.status is Status.TIMEOUT and plan.paths == [] and plan.cost == float("inf")
    assert plan.stats.edge_evaluations == _Toy.checks
    payload = plan.to_json(["panda"])
    assert payload["cost"] is None and payload["arms"] == [{"robot": "panda", "path": []}]


def test_base_rejects_settings_of_another_planner(one_panda_problem):
    from baselines.rrtconnect import RRTConnectSettings

    planner = make_planner("rrtconnect")
    with pytest.raises(PlannerError, match="'rrtconnect' takes RRTConnectSettings, got CBSSettings"):
        planner.plan(one_panda_problem, Evaluator(one_panda_problem.world), CBSSettings())
    assert isinstance(planner.settings_type(), RRTConnectSettings)


def test_a_real_planner_s_stats_are_the_base_s_difference(one_panda_problem):
    ev = Evaluator(one_panda_problem.world)
    ev.motion_valid(0, one_panda_problem.starts[0], one_panda_problem.goals[0] + 0.2)
    before = ev.counters.edge_evaluations
    plan = make_planner("rrtconnect").plan(one_panda_problem, ev)
    assert plan.solved and plan.stats.time_s == plan.time_s
    # The query's work only: not the earlier check, not the guard run after the clock.
    guard = plan.extra["guard_edge_evaluations"]
    assert guard >= 1
    assert plan.stats.edge_evaluations == ev.counters.edge_evaluations - before - guard


def test_scene_planner_keys_are_the_registered_settings(tmp_path):
    from lazymapf.scene import planner_keys

    keys = planner_keys()
    assert {"eps", "focal_w", "wait_cost", "max_ct_nodes", "simplify", "range", "certified",
            "step_time", "name"} <= keys and "n" not in keys  # the size is [roadmap] n
    path = tmp_path / "rrt.toml"
    path.write_text(TWO_PANDAS.replace('name = "cbls"\neps = 1.5', 'name = "rrtconnect"\nrange = 2.0'),
                    encoding="utf-8")
    _, settings = lazymapf.Session(path).settings()
    assert settings.range == 2.0
    path.write_text(TWO_PANDAS.replace("eps = 1.5", "epsilon = 1.5"), encoding="utf-8")
    with pytest.raises(SceneError, match=r"\[planner\]: unknown field\(s\) epsilon"):
        load_scene(path)
