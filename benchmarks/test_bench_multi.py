"""Multi-arm planning: CBS, CBLS and RRT-Connect on shipped 3-arm work cells.

Five queries of benchmarks/scenes/workcell-3xpanda-b4-s303 on an N = 1000
Panda roadmap; each round plans all of them with fresh evaluators.

Run: ``make bench`` or ``.venv/bin/python -m pytest benchmarks/test_bench_multi.py --benchmark-enable``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from lazymapf.evaluator import Evaluator
from lazymapf.planners import make_planner
from lazymapf.roadmap import RoadmapParams, get_roadmap
from lazymapf.scene import load_scene
from lazymapf.settings import CBSSettings
from robots import load_robot

SCENES = sorted((Path(__file__).parent / "scenes" / "workcell-3xpanda-b4-s303").glob("*.toml"))[:5]


@pytest.fixture(scope="module")
def setup(tmp_path_factory):
    robot = load_robot("panda")
    roadmap = get_roadmap(robot, RoadmapParams.for_robot(robot, n=1000),
                          cache_dir=tmp_path_factory.mktemp("rm"), progress=False)
    return roadmap, [load_scene(p) for p in SCENES]


@pytest.mark.parametrize("name,eps", [("cbs", 2.0), ("cbls", 1.0), ("cbls", 2.0), ("rrtconnect", 1.0)])
def test_multi_arm(benchmark, setup, name, eps):
    roadmap, scenes = setup
    planner = make_planner(name, [roadmap] * 3)
    # Each planner takes its own settings class (RRT-Connect has no eps).
    settings = (CBSSettings(eps=eps, time_limit=10.0, seed=0) if planner.needs_roadmaps
                else planner.settings_type(time_limit=10.0, seed=0))

    def run():
        return [planner.plan(s.problem, Evaluator(s.world), settings) for s in scenes]
    plans = benchmark.pedantic(run, rounds=2, iterations=1)
    benchmark.extra_info["solved"] = sum(p.solved for p in plans)
    benchmark.extra_info["edge_evaluations"] = float(np.mean([p.stats.edge_evaluations for p in plans]))
