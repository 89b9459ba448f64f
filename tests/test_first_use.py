"""The rough edges a new user hit on the command line, each pinned by a test."""

from __future__ import annotations

import json
import tomllib
from importlib.metadata import version
from pathlib import Path

import pytest

from lazymapf.cli import main

ROOT = Path(__file__).parent.parent
DEMO = ROOT / "lazymapf" / "scenes" / "three_pandas.toml"
N = 80  # a small roadmap: these tests are about what the command line says and writes


@pytest.fixture
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("LAZYMAPF_CACHE", str(tmp_path / "cache"))
    return tmp_path / "cache"


def test_version(capsys):
    with pytest.raises(SystemExit) as exit_:
        main(["--version"])
    assert exit_.value.code == 0
    assert capsys.readouterr().out.strip() == f"lazymapf {version('lazymapf')}"


def test_license_is_an_spdx_string_the_build_backend_accepts():
    """A TOML-table license makes setuptools >= 77 warn on every install."""
    meta = tomllib.loads((ROOT / "pyproject.toml").read_text())
    assert meta["project"]["license"] == "BSD-3-Clause"
    assert "setuptools>=77" in meta["build-system"]["requires"]  # first to take SPDX strings


def test_summary_names_the_files_written_and_no_ct_nodes_for_rrtconnect(tmp_path, cache, capsys):
    out = tmp_path / "plan.json"
    code = main(["plan", str(DEMO), "--planner", "rrtconnect", "--time-limit", "5",
                 "--json", str(out)])
    line = capsys.readouterr().out.strip()
    assert code in (0, 1) and out.is_file()
    assert line.startswith("rrtconnect: ") and "CT nodes" not in line
    assert line.endswith(f"; wrote {out}")
    if code == 1:
        assert "cost" not in line  # an unsolved plan has no cost to report


def test_unsolved_html_replaces_a_stale_file_and_says_so(tmp_path, cache, capsys):
    html = tmp_path / "plan.html"
    html.write_text("an animation from an earlier run")
    code = main(["plan", str(DEMO), "--n", str(N), "--time-limit", "1e-6", "--html", str(html),
                 "--json", str(tmp_path / "plan.json")])
    assert code == 1
    out = capsys.readouterr()
    line = out.out.strip()
    assert line.startswith("cbls: timeout after ") and "cost" not in line
    assert f"wrote {tmp_path / 'plan.json'}, {html} (the scene only: no motion" in line
    reason = json.loads((tmp_path / "plan.json").read_text())["reason"]
    assert f"cbls: not solved: {reason}" in out.err.splitlines()
    text = html.read_text()
    assert "earlier run" not in text and "<html" in text.lower()
    assert json.loads((tmp_path / "plan.json").read_text())["status"] == "timeout"


def test_roadmap_build_says_so_without_a_terminal(tmp_path, capsys):
    assert main(["roadmap", "build", "--robot", "panda", "--n", "40", "--out",
                 str(tmp_path / "rm.npz")]) == 0
    err = capsys.readouterr().err  # pytest's capture is not a terminal
    assert "building panda roadmap N=40 (" in err
    assert main(["roadmap", "build", "--robot", "panda", "--n", "40", "--no-progress", "--out",
                 str(tmp_path / "rm2.npz")]) == 0
    assert "building" not in capsys.readouterr().err


# -- lazymapf check -----------------------------------------------------------
ARM = """[[arms]]
robot = "panda"
base = [{x}, 0.0, 0.0]
start = {start}
goal = [0.5, -0.3, 0.2, -1.8, 0.1, 2.0, 0.3]
"""
FREE = "[0.0, -0.5, 0.0, -2.0, 0.0, 1.6, 0.8]"


def test_check_a_good_scene(tmp_path, capsys):
    html = tmp_path / "scene.html"
    assert main(["check", str(DEMO), "--html", str(html)]) == 0
    out = capsys.readouterr().out.strip()
    assert out.startswith(f"{DEMO}: 3 arms [panda (7 joints), panda (7 joints), panda (7 joints)], "
                          f"5 obstacles; ok: starts and goals free of collision")
    assert f"wrote {html}" in out and html.read_text().lower().count("<html") == 1


def test_check_reports_every_problem_and_renders_anyway(tmp_path, capsys):
    scene = tmp_path / "bad.toml"
    # arm 2 stands in arm 1's base; arm 3 has a wrong joint count; the planner name is unknown
    scene.write_text(ARM.format(x=0.0, start=FREE) + ARM.format(x=0.05, start=FREE)
                     + ARM.format(x=2.0, start="[0.0, 0.0]") + '[planner]\nname = "magic"\n')
    assert main(["check", str(scene)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[:2] == [f"lazymapf: error: {scene}: [[arms]] #3 .start: 2 values given, panda has 7 "
                       f"joints (panda_joint1, panda_joint2, panda_joint3, panda_joint4, "
                       f"panda_joint5, panda_joint6, panda_joint7)",
                       f"lazymapf: error: {scene}: [planner] .name: unknown planner 'magic'; "
                       f"expected one of astar, cbls, cbs, lazysp, leastar, rrtconnect"]
    assert err[2] == f"{scene}: 2 problems"
    # fixed structure: now the collisions, all of them, and the HTML to look at them
    scene.write_text(ARM.format(x=0.0, start=FREE) + ARM.format(x=0.05, start=FREE))
    html = tmp_path / "bad.html"
    assert main(["check", str(scene), "--html", str(html)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[0].startswith(f"lazymapf: error: {scene}: [[arms]] #2 .start: arm 2 collides with "
                             f"arm 1 at their starts (arm 1 panda_link0_0 / arm 2 panda_link0_0")
    assert err[1].startswith(f"lazymapf: error: {scene}: [[arms]] #2 .goal: arm 2 collides")
    assert "2 problems; wrote" in err[2] and html.is_file()
