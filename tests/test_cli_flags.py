"""The command line's planner flags are the planner settings: one set of defaults.

``lazymapf plan`` builds a flag for every setting of every registered planner
(``lazymapf.cli.planner_settings``); these tests hold the help text and the
manual (docs/cli.rst) to the defaults the settings classes declare, so the
three cannot drift apart.
"""

from __future__ import annotations

import contextlib
import dataclasses
import io
import re
from pathlib import Path

import pytest

from lazymapf.cli import SIMULATE_FLAGS, build_parser, flag, planner_settings
from lazymapf.planners import planner_class, planner_names

DOCS = Path(__file__).resolve().parents[1] / "docs" / "cli.rst"
NUMBER = re.compile(r"(?<![\w.])\d+(?:\.\d+)?(?![\w.])")


def _help(command: str) -> str:
    out = io.StringIO()
    with contextlib.redirect_stdout(out), pytest.raises(SystemExit):
        build_parser().parse_args([command, "--help"])
    # argparse folds lines to the terminal width: compare with whitespace collapsed.
    return " ".join(out.getvalue().split())


def _doc_blocks(path: Path = DOCS) -> dict[str, str]:
    """Each option paragraph of the manual (a line opening with ``--...``, then its indented
    lines), keyed by every flag its heading names; a flag no heading names is keyed to the
    first paragraph whose text names it (``--prioritized-ct-nodes`` in ``--prioritized``'s)."""
    paragraphs: list[tuple[str, str]] = []
    lines = path.read_text().splitlines() + [""]
    for line, after in zip(lines, lines[1:]):
        # A definition-list term: ``--flag ...`` over an indented definition.
        if line.startswith("``--") and after.startswith(" "):
            paragraphs.append((line, ""))
        elif paragraphs and (not line or line.startswith(" ")):
            heading, body = paragraphs[-1]
            paragraphs[-1] = (heading, body + "\n" + line)
        elif line:
            paragraphs.append(("", ""))  # the paragraph ended
    blocks: dict[str, str] = {}
    for heading, body in paragraphs:
        for name in re.findall(r"``(--[a-z-]+)", heading):
            blocks.setdefault(name, heading + body)
    for heading, body in paragraphs:
        for name in re.findall(r"``(--[a-z-]+)", body):
            blocks.setdefault(name, heading + body)
    return blocks


def _shown_default(f: dataclasses.Field):
    return None if isinstance(f.default, bool) or f.default is None else f.default


def test_every_setting_is_a_plan_flag_with_its_default():
    settings = planner_settings()
    every = {f.name for name in planner_names()
             for f in dataclasses.fields(planner_class(name).settings_type)}
    assert set(settings) == every
    text = _help("plan").split(" options: ", 1)[1]  # past the usage line
    for name, (f, users) in settings.items():
        found = re.search(re.escape(flag(name)) + r"[ ,]", text)
        assert found, name
        default = _shown_default(f)
        if default is None:
            continue
        shown = f"{default:g}" if isinstance(default, float) else str(default)
        # The help of each flag ends with its default, e.g. "(default 0.25)".
        segment = text[found.end():found.end() + 400]
        assert f"else {shown})" in segment or f"(default {shown})" in segment, (name, segment)
        for user in users:
            assert user in segment, (name, user)


def test_simulate_takes_its_settings_only():
    text = _help("simulate")
    for name in SIMULATE_FLAGS:
        assert flag(name) in text
    assert "--shortcut" not in text and "--simplify" not in text


def test_flags_reach_the_settings():
    args = build_parser().parse_args(
        ["plan", "s.toml", "--shortcut-share", "0.5", "--no-shortcut", "--n", "300",
         "--high-level", "bypass", "--fallback", "off"])
    given = {k: getattr(args, k) for k in args.setting_names if getattr(args, k) is not None}
    assert given == {"shortcut_share": 0.5, "shortcut": False, "n": 300,
                     "high_level": "bypass", "fallback": "off"}
    with pytest.raises(SystemExit):  # a choice setting offers its names only
        build_parser().parse_args(["plan", "s.toml", "--high-level", "fancy"])


@pytest.mark.parametrize("name", sorted(planner_settings()))
def test_the_manual_states_each_flag_and_its_default(name):
    f, _ = planner_settings()[name]
    blocks = _doc_blocks()
    assert flag(name) in blocks, f"docs/cli.rst has no paragraph for {flag(name)}"
    default = _shown_default(f)
    if default is None:
        return
    block = blocks[flag(name)]
    if isinstance(default, str):
        assert default in block, (name, block)
    else:
        numbers = {float(x) for x in NUMBER.findall(block)}
        assert float(default) in numbers, f"docs/cli.rst {flag(name)}: default {default} not stated"


def test_the_manual_check_sees_a_stale_default(tmp_path):
    # The check above must be able to fail: a manual stating the old roadmap size.
    stale = tmp_path / "cli.rst"
    stale.write_text("``--n N``\n   Roadmap size (default: the scene's ``[roadmap] n``, else 1000).\n")
    block = _doc_blocks(stale)["--n"]
    default = planner_settings()["n"][0].default
    assert float(default) not in {float(x) for x in NUMBER.findall(block)}
