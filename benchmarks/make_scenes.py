"""Write the multi-arm benchmark scenes shipped in benchmarks/scenes/.

Section VI-B's settings: 2-5 Pandas in a work cell (bases 0.7 m apart, a line
for 2-3 arms, a ring for 4-5) among random boxes, and 4 Pandas in front of a
shelf; 20 queries each, every start and goal jointly collision-free.
``benchmarks/suites/multiarm.toml`` runs them. Deterministic: rerunning
rewrites the same files.

    .venv/bin/python benchmarks/make_scenes.py
"""

from __future__ import annotations

from pathlib import Path

from lazymapf.bench.runner import generate_scenes
from lazymapf.bench.suite import SceneSpec
from lazymapf.scenegen import write_scenes

HERE = Path(__file__).parent
SPECS = [SceneSpec(generate="workcell", robot="panda", arms=arms, boxes=4, spacing=0.7, queries=20,
                   seed=300 + arms) for arms in (2, 3, 4, 5)]
SPECS.append(SceneSpec(generate="shelf", robot="panda", arms=4, spacing=0.7, queries=20, seed=404))


def main() -> None:
    for spec in SPECS:
        scenes = generate_scenes(spec)
        header = (f"{spec.id}: {spec.arms} x {spec.robot}, {spec.generate} scene, one of "
                  f"{spec.queries} queries; written by benchmarks/make_scenes.py.")
        paths = write_scenes(scenes, HERE / "scenes" / spec.id, "scene",
                             extra={"roadmap": {"n": 5000}, "planner": {"name": "cbls", "eps": 2.0}},
                             header=header)
        print(f"{spec.id}: {len(paths)} scenes")


if __name__ == "__main__":
    main()
