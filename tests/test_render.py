"""Rendering a world and a multi-arm motion to one offline HTML file."""

from __future__ import annotations

import base64
import re
import shutil
import subprocess

import numpy as np
import pytest

from lazymapf.render import render_html, render_plan
from lazymapf.render.html import ARM_COLORS
from lazymapf.result import Plan, Status
from lazymapf.world import World, make_obstacle, se3
from robots import load_robot

umsgpack = pytest.importorskip("umsgpack")

Q0 = [0.0, -0.8, 0.0, -2.3, 0.0, 1.6, 0.8]
Q1 = [0.8, 0.2, 0.0, -1.5, 0.0, 1.9, 0.8]
Q2 = [-0.6, 0.0, 0.3, -2.0, 0.0, 2.2, 0.8]


@pytest.fixture(scope="module")
def world() -> World:
    panda = load_robot("panda")
    box = make_obstacle("box", se3([0.35, 0.55, 0.3]), size=[0.3, 0.2, 0.6])
    return World([(panda, se3([0.0, 0.0, 0.0])), (panda, se3([0.7, 0.0, 0.0]))], [box])


@pytest.fixture(scope="module")
def paths() -> list[np.ndarray]:
    return [np.array([Q0, Q1, Q2]), np.array([Q2, Q0, Q1])]


@pytest.fixture(scope="module")
def html_file(world, paths, tmp_path_factory):
    return render_html(world, paths, tmp_path_factory.mktemp("render") / "plan.html")


def _commands(text: str) -> list[dict]:
    blobs = re.findall(r'^"([A-Za-z0-9+/=]+)",?$', text, re.MULTILINE)
    return [umsgpack.unpackb(base64.b64decode(b)) for b in blobs]


def test_file_is_small_offline_and_animated(html_file):
    assert html_file.exists()
    assert html_file.stat().st_size < 5_000_000
    text = html_file.read_text(encoding="utf-8")
    # nothing that a browser would fetch from the network to show the page
    loads = re.findall(r"""(?:src|href)\s*=\s*["']?\s*(?:https?:)?//|url\(\s*["']?https?:|"""
                       r"""fetch\(\s*["']https?:|import\s*\(?\s*["']https?:|<link\b""", text, re.IGNORECASE)
    assert loads == []
    commands = _commands(text)
    anims = [c for c in commands if c["type"] == "set_animation"]
    assert len(anims) == 1 and commands[-1] is anims[0]  # applied after every object exists
    tracks = {a["path"] for a in anims[0]["animations"]}
    for i in range(2):
        assert any(p.startswith(f"/meshcat/lazymapf/arm{i}/") for p in tracks)
    keys = anims[0]["animations"][0]["clip"]["tracks"][0]["keys"]
    assert len(keys) == 2 * 15 + 1  # 2 steps x 15 frames (30 fps, 0.5 s/step), endpoints included
    objects = {c["path"] for c in commands if c["type"] == "set_object"}
    assert any("obstacles" in p for p in objects)
    assert any("arm0_start" in p for p in objects) and any("arm1_goal" in p for p in objects)


def test_options_and_render_plan(world, paths, tmp_path):
    plan = Plan(Status.SOLVED, "test", 1.0, paths, cost=0.0, time_s=0.0)
    out = render_plan(world, plan, tmp_path / "p.html", show_start_goal=False, title="two pandas")
    text = out.read_text(encoding="utf-8")
    assert "<title>two pandas</title>" in text
    assert not any("_start" in c["path"] for c in _commands(text))
    still = render_html(world, [p[:1] for p in paths], tmp_path / "still.html")
    still_commands = _commands(still.read_text(encoding="utf-8"))
    assert not any(c["type"] == "set_animation" for c in still_commands)
    with pytest.raises(ValueError):
        render_html(world, [paths[0], paths[1][:2]], tmp_path / "bad.html")
    with pytest.raises(ValueError):
        render_html(world, paths, tmp_path / "bad.html", geometry="wireframe")


# --------------------------------------------------------------------------- headless browser


def _read_png(path) -> np.ndarray:
    """The screenshot as an (H, W, 3) uint8 array (Pillow: meshcat depends on it)."""
    from PIL import Image

    with Image.open(path) as im:
        return np.asarray(im.convert("RGB"))


def _near_color(img: np.ndarray, color: int) -> int:
    """Pixels whose hue matches ``color``: its dominant channel clearly above the others.

    Shading changes brightness, so compare chromaticity, not exact RGB.
    """
    target = np.array([(color >> 16) & 255, (color >> 8) & 255, color & 255], dtype=float)
    px = img.reshape(-1, 3).astype(float)
    bright = px.sum(axis=1) > 60
    chroma = px / np.maximum(px.sum(axis=1, keepdims=True), 1.0)
    want = target / target.sum()
    close = np.abs(chroma - want).max(axis=1) < 0.08
    saturated = px.max(axis=1) - px.min(axis=1) > 60
    return int(np.count_nonzero(bright & close & saturated))


@pytest.mark.slow
def test_headless_chromium_shows_the_robots(html_file, tmp_path):
    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    if chromium is None:
        pytest.skip("chromium is not on PATH (apt-get install chromium): "
                    "cannot screenshot the page")
    shot = tmp_path / "shot.png"
    # A headless start that hangs (seen once in hundreds of runs) is the browser's,
    # not the page's: one more try, with a fresh profile.
    for attempt in range(2):
        cmd = [chromium, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
               "--no-first-run", "--disable-background-networking", "--disable-component-update",
               "--disable-sync",
               "--enable-unsafe-swiftshader", f"--user-data-dir={tmp_path / f'profile{attempt}'}",
               "--window-size=1024,768", "--virtual-time-budget=5000", f"--screenshot={shot}",
               html_file.resolve().as_uri()]
        try:
            subprocess.run(cmd, capture_output=True, timeout=60, check=False)
            break
        except subprocess.TimeoutExpired:
            if attempt:
                pytest.fail("headless chromium did not finish within 60 s, twice")
    assert shot.exists(), "chromium wrote no screenshot"
    img = _read_png(shot)
    assert img.shape[:2] == (768, 1024)
    assert img.reshape(-1, 3).std(axis=0).max() > 10, "blank screenshot"
    for i in range(2):  # each arm in its own colour, clearly visible
        assert _near_color(img, ARM_COLORS[i]) > 2000, f"arm {i} colour not on the screenshot"
    assert _near_color(img, ARM_COLORS[2]) < 200  # no third arm: the check is not trivially true


def test_trajectory_plays_in_real_time_with_clock_and_legend(world, paths, tmp_path):
    from lazymapf.trajectory import time_parameterize

    traj = time_parameterize(world, paths, resolution=0.05)
    plan = Plan(Status.SOLVED, "test", 1.0, paths, cost=0.0, time_s=0.0)
    plan.trajectory = traj
    text = render_plan(world, plan, tmp_path / "timed.html", fps=25).read_text(encoding="utf-8")
    anim = [c for c in _commands(text) if c["type"] == "set_animation"][0]["animations"][0]
    keys = anim["clip"]["tracks"][0]["keys"]
    assert anim["clip"]["fps"] == 25
    # keyed 25 times a second over the trajectory's duration, the last key at its end
    assert len(keys) == int(np.ceil(traj.duration_s * 25 - 1e-9)) + 1
    assert keys[-1]["time"] / 25 == pytest.approx(traj.duration_s, rel=1e-6)
    assert keys[1]["time"] / 25 == pytest.approx(1 / 25, rel=1e-6)
    # legend: one swatch per arm in its colour, what the ghosts are, the obstacles; a clock
    for i in range(2):  # numbered from 1, like the scene-file errors
        assert f"background:#{ARM_COLORS[i]:06x}" in text and f"arm {i + 1}: panda" in text
    assert "start (fainter) and goal" in text and "obstacles</div>" in text
    assert 'id="lazymapf-clock"' in text and "(real time)" in text
    untimed = render_html(world, paths, tmp_path / "untimed.html").read_text(encoding="utf-8")
    assert "0.5 s per step, untimed" in untimed
    still = render_html(world, [p[:1] for p in paths], tmp_path / "still.html").read_text("utf-8")
    assert 'id="lazymapf-clock"' not in still
