"""The sweep runner: planners x scenes x queries x parameters as independent runs.

Every run is a pure function of its :class:`Run` record and its scene text
(:func:`execute`): it parses the scene and plans it through a fresh
:class:`~lazymapf.session.Session` (roadmaps from the on-disk cache, a new
Evaluator), so any
``concurrent.futures.Executor`` (a local process pool, a dask cluster's
``Client.get_executor()``) gives the same rows. Roadmaps are built once in
the parent before dispatching; remote workers must share the cache directory
($LAZYMAPF_CACHE) and the output directory's ``scenes/``.

Results are appended to a CSV as they arrive and flushed, one row per run; a
rerun skips every run whose key (planner, scene, query, n, eps, seed,
certified) already has a row, so an interrupted sweep resumes where it
stopped.

``certified`` runs prove motions free by conservative advancement instead
of checking samples (the ``certified`` setting). With
the suite's ``recheck`` on, every solved plan is re-checked by the
independent :func:`lazymapf.validate.dense_contacts` (full URDF collision
meshes, four times the planner's resolution) and ``recheck_contacts`` is
its number of contact samples (0: clean; empty: unsolved or not rechecked).
"""

from __future__ import annotations

import csv
import math
import multiprocessing
import os
import tomllib
from concurrent.futures import Executor, Future, ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path

from tqdm import tqdm

from robots import Robot

from ..planners import needs_roadmap, planner_class
from ..roadmap import RoadmapParams, cache_path, get_roadmap
from ..scene import Scene, SceneError, load_scene, parse_scene
from ..scenegen import generate, write_scenes
from ..session import Session
from ..settings import SearchSettings
from ..validate import dense_contacts
from .suite import SceneSpec, Suite, SuiteError

COLUMNS = ["planner", "robots", "arms", "scene", "query", "n", "eps", "seed", "status", "time_s",
           "cost", "edge_evaluations", "cache_hits", "vertex_expansions", "ct_nodes", "pair_checks",
           "certified", "recheck_contacts"]
KEY_COLUMNS = ("planner", "scene", "query", "n", "eps", "seed", "certified")
TIME_COLUMNS = ("time_s",)
ERROR = "error"


@dataclass(frozen=True)
class Case:
    """One planning problem of the suite: a scene (environment) and a query index in it."""

    scene: str
    query: int
    path: Path
    robots: str
    arms: int
    planners: tuple[str, ...] | None = None  # per-entry overrides of the suite's lists
    n: tuple[int, ...] | None = None
    eps: tuple[float, ...] | None = None
    seeds: tuple[int, ...] | None = None


@dataclass(frozen=True)
class Run:
    """One planner run; ``n == 0`` marks a planner without roadmap (eps and n unused)."""

    planner: str
    scene: str
    query: int
    n: int
    eps: float
    seed: int
    robots: str
    arms: int
    time_limit: float
    resolution: float
    path: str
    certified: bool = False
    recheck: bool = False
    heuristic: str = SearchSettings.heuristic  # the roadmap planners' default

    def key(self) -> tuple[str, ...]:
        return run_key({"planner": self.planner, "scene": self.scene, "query": self.query,
                        "n": self.n, "eps": self.eps, "seed": self.seed,
                        "certified": self.certified})


def _fmt_eps(eps: float | str) -> str:
    return f"{float(eps):g}"


def fmt_bool(v: bool | str) -> str:
    """A boolean as the CSV writes it: ``true`` / ``false``."""
    if isinstance(v, str):
        if v not in ("true", "false"):
            raise ValueError(f"not a CSV boolean: {v!r}")
        return v
    return "true" if v else "false"


def run_key(row: dict) -> tuple[str, ...]:
    """The identity of a run, from a Run's fields or a CSV row (formatted alike)."""
    return (str(row["planner"]), str(row["scene"]), str(int(row["query"])), str(int(row["n"])),
            _fmt_eps(row["eps"]), str(int(row["seed"])), fmt_bool(row["certified"]))


# ---------------------------------------------------------------- scenes

def generate_scenes(spec: SceneSpec) -> list[Scene]:
    """The queries of a generated ``[[scenes]]`` entry (:func:`lazymapf.scenegen.generate`)."""
    return generate(spec.generate, spec.robot, spec.queries, spec.seed, arms=spec.arms,
                    boxes=spec.boxes, spacing=spec.spacing)


def _robots_label(scene: Scene) -> str:
    return "+".join(dict.fromkeys(scene.robot_names))


def _overrides(spec: SceneSpec) -> dict:
    return {"planners": spec.planners, "n": spec.n, "eps": spec.eps, "seeds": spec.seeds}


def materialise_scenes(suite: Suite, out_dir: Path) -> list[Case]:
    """Every problem of the suite; generated scenes are written to ``out_dir/scenes``.

    Workers read the written files, so generated and globbed scenes are run alike.
    """
    cases: list[Case] = []
    for k, spec in enumerate(suite.scenes):
        if spec.glob is not None:
            paths = sorted(suite.base_dir.glob(spec.glob))
            if not paths:
                raise SuiteError(f"[[scenes]] #{k + 1} .glob: no file matches {spec.glob!r} "
                                 f"in {suite.base_dir}")
            for p in paths:
                try:
                    scene = load_scene(p)
                except SceneError as exc:
                    raise SuiteError(str(exc)) from None
                rel = p.relative_to(suite.base_dir) if p.is_relative_to(suite.base_dir) else p
                cases.append(Case(str(rel.with_suffix("")), 0, p.resolve(),
                                  _robots_label(scene), scene.problem.num_arms,
                                  **_overrides(spec)))
            continue
        try:
            scenes = generate_scenes(spec)
        except (RuntimeError, SceneError) as exc:
            raise SuiteError(f"[[scenes]] #{k + 1} ({spec.id}): {exc}") from None
        header = f"lazymapf bench: {spec.generate} scene {spec.id}, generated with seed {spec.seed}"
        paths = write_scenes(scenes, out_dir / "scenes", spec.id, header=header)
        cases += [Case(spec.id, q, p.resolve(), _robots_label(s), s.problem.num_arms,
                       **_overrides(spec))
                  for q, (s, p) in enumerate(zip(scenes, paths))]
    return cases


def expand_runs(suite: Suite, cases: list[Case]) -> list[Run]:
    """planners x problems x (n, eps) for roadmap planners, x seeds for the others,
    each x certified.

    A [[scenes]] entry's own planners / n / eps / seeds replace the suite's
    for its scenes. Roadmap planners are deterministic and run once (with
    the first seed); one-arm searches are skipped on multi-arm scenes.
    """
    def of(c: Case, name: str) -> list:
        own = getattr(c, name)
        return list(own) if own is not None else getattr(suite, name)

    planners = dict.fromkeys(p for c in cases for p in of(c, "planners"))
    runs: list[Run] = []
    for planner in planners:
        for c in cases:
            max_arms = planner_class(planner).max_arms
            if planner not in of(c, "planners") or (max_arms is not None and c.arms > max_arms):
                continue
            common = {"planner": planner, "scene": c.scene, "query": c.query,
                      "robots": c.robots, "arms": c.arms, "time_limit": suite.time_limit,
                      "resolution": suite.resolution, "path": str(c.path),
                      "recheck": suite.recheck, "heuristic": suite.heuristic}
            for cert in suite.certified:
                if needs_roadmap(planner):
                    runs += [Run(n=n, eps=e, seed=of(c, "seeds")[0], certified=cert, **common)
                             for n in of(c, "n") for e in of(c, "eps")]
                else:
                    runs += [Run(n=0, eps=1.0, seed=s, certified=cert, **common)
                             for s in of(c, "seeds")]
    return runs


# ---------------------------------------------------------------- one run

def run_settings(run: Run) -> dict:
    """The run's planner settings (keyword settings of :meth:`Session.plan`)."""
    # The paper's tables compare the planners' own paths: no shortcutting.
    out = {"time_limit": run.time_limit, "seed": run.seed, "resolution": run.resolution,
           "certified": run.certified, "shortcut": False}
    if needs_roadmap(run.planner):
        out.update(n=run.n, eps=run.eps, heuristic=run.heuristic)
    return out


def _read_scene(path: str) -> Scene:
    p = Path(path)
    # Endpoints were checked when the suite was expanded.
    return parse_scene(tomllib.loads(p.read_text(encoding="utf-8")), base_dir=p.parent, source=p,
                       check=False)


def execute(run: Run) -> dict:
    """Run one planner on one problem from scratch and return its CSV row.

    A failure becomes a row with status ``error`` (and ``message``), which a
    resumed sweep runs again.
    """
    row: dict = {"planner": run.planner, "robots": run.robots, "arms": run.arms,
                 "scene": run.scene, "query": run.query, "n": run.n, "eps": _fmt_eps(run.eps),
                 "seed": run.seed, "certified": fmt_bool(run.certified), "recheck_contacts": ""}
    try:
        scene = _read_scene(run.path)
        plan = Session(scene).plan(run.planner, **run_settings(run))
        if run.recheck and plan.solved:
            # After planning, outside time_s: the judge's cost, not the planner's.
            row["recheck_contacts"] = len(dense_contacts(scene.world, plan.paths,
                                                         run.resolution))
    except Exception as exc:  # noqa: BLE001 -- one broken run must not end a sweep of thousands
        return {**row, "status": ERROR, "message": f"{type(exc).__name__}: {exc}"}
    s = plan.stats
    return {**row, "status": str(plan.status), "time_s": f"{plan.time_s:.6f}",
            "cost": f"{plan.cost:.6f}" if math.isfinite(plan.cost) else "",
            "edge_evaluations": s.edge_evaluations, "cache_hits": s.cache_hits,
            "vertex_expansions": s.vertex_expansions, "ct_nodes": s.ct_nodes,
            "pair_checks": s.pair_checks}


# ---------------------------------------------------------------- the sweep

def read_results(csv_path: Path) -> list[dict]:
    """The CSV's rows; for a key given twice (a rerun error) the last row wins."""
    if not csv_path.exists() or csv_path.stat().st_size == 0:
        return []
    with open(csv_path, newline="", encoding="utf-8") as fh:
        reader = csv.DictReader(fh)
        if reader.fieldnames != COLUMNS:
            raise SuiteError(f"{csv_path}: not a results file of this harness "
                             f"(columns {reader.fieldnames})")
        # A sweep killed mid-write leaves a short last line; drop it, it reruns.
        rows = [r for r in reader if r["status"] == ERROR or (
            r.get("pair_checks") not in (None, "") and r.get("certified") in ("true", "false")
            and r.get("recheck_contacts") is not None)]
    return list({run_key(r): r for r in rows}.values())


def prebuild_roadmaps(runs: list[Run], executor: Executor | None = None,
                      progress: bool = True) -> None:
    """Build (or verify) every roadmap the runs need, once, before any run starts."""
    needed: dict[Path, tuple[Robot, RoadmapParams]] = {}
    seen: set[tuple[str, int, int]] = set()
    for run in runs:
        if not needs_roadmap(run.planner) or (run.path, run.n, run.seed) in seen:
            continue
        seen.add((run.path, run.n, run.seed))
        session = Session(_read_scene(run.path))
        _, settings = session.settings(run.planner, run_settings(run))
        for robot, params in session.roadmap_params(settings):
            needed.setdefault(cache_path(robot, params), (robot, params))
    for robot, params in needed.values():
        get_roadmap(robot, params, executor=executor, progress=progress)


def _ends_with_newline(path: Path) -> bool:
    with open(path, "rb") as fh:
        fh.seek(-1, os.SEEK_END)
        return fh.read(1) == b"\n"


def default_executor(jobs: int | None = None) -> ProcessPoolExecutor:
    """A local process pool; spawned workers, since forking a process that holds
    Pinocchio/Coal state and tqdm's monitor thread is not safe."""
    return ProcessPoolExecutor(max_workers=jobs or os.cpu_count() or 1,
                               mp_context=multiprocessing.get_context("spawn"))


def run_suite(suite: Suite, out_dir: str | Path, executor: Executor | None = None,
              jobs: int | None = None, progress: bool = True) -> Path:
    """Run every run of the suite not yet in ``out_dir/results.csv``; returns the CSV path."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    csv_path = out_dir / "results.csv"
    done = {run_key(r) for r in read_results(csv_path) if r["status"] != ERROR}
    runs = expand_runs(suite, materialise_scenes(suite, out_dir))
    todo = [r for r in runs if r.key() not in done]
    if not todo:
        return csv_path
    prebuild_roadmaps(todo, executor=executor, progress=progress)
    own = executor is None
    pool = default_executor(jobs) if own else executor
    new_file = not csv_path.exists() or csv_path.stat().st_size == 0
    futures: dict[Future, Run] = {}
    try:
        with open(csv_path, "a", newline="", encoding="utf-8") as fh, \
                tqdm(total=len(runs), initial=len(runs) - len(todo), unit="run",
                     desc=suite.name, disable=not progress) as bar:
            writer = csv.DictWriter(fh, fieldnames=COLUMNS, extrasaction="ignore")
            if new_file:
                writer.writeheader()
            elif not _ends_with_newline(csv_path):
                fh.write("\n")  # end a line cut short by a killed sweep
            futures = {pool.submit(execute, r): r for r in todo}
            for fut in as_completed(futures):
                row = fut.result()
                if row["status"] == ERROR:
                    bar.write(f"lazymapf: {row['planner']} on {row['scene']} #{row['query']} "
                              f"failed: {row['message']}")
                writer.writerow(row)
                fh.flush()
                bar.update()
    finally:
        for fut in futures:
            fut.cancel()
        if own:
            pool.shutdown(wait=True, cancel_futures=True)
    return csv_path
