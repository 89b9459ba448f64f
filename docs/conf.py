"""Sphinx configuration of the lazymapf documentation (``make docs``)."""

from __future__ import annotations

import os
import sys
from pathlib import Path

DOCS = Path(__file__).resolve().parent
ROOT = DOCS.parent
sys.path.insert(0, str(ROOT))

# Examples that render an animation write it here; html_static_path copies it
# into the built site, where the example pages embed it in an iframe.
GENERATED = DOCS / "_static" / "generated"
GENERATED.mkdir(parents=True, exist_ok=True)
os.environ["LAZYMAPF_DOCS_STATIC"] = str(GENERATED)
os.environ.setdefault("MPLBACKEND", "agg")

project = "lazymapf"
author = "the lazymapf developers"
copyright = "the lazymapf developers"
release = "0.1.0"

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.napoleon",
    "sphinx.ext.mathjax",
    "sphinx.ext.viewcode",
    "sphinx_gallery.gen_gallery",
    "sphinxarg.ext",
    "myst_parser",
]
source_suffix = {".rst": "restructuredtext"}
myst_heading_anchors = 3
# Links in an included Markdown file resolve in these domains only (sphinx-argparse's
# domain cannot resolve "any" references and would warn).
myst_ref_domains = ["std", "py"]

exclude_patterns = ["_build", "examples", "Thumbs.db", ".DS_Store", "auto_examples/*.ipynb",
                    "auto_examples/*.py", "auto_examples/*.zip", "auto_examples/*.json",
                    "auto_examples/*.md5"]
templates_path: list[str] = []

html_theme = "furo"
html_title = "lazymapf"
html_static_path = ["_static"]

# -- autodoc -----------------------------------------------------------------
autodoc_default_options = {
    "members": True,
    "undoc-members": False,
    "show-inheritance": True,
    "member-order": "bysource",
}
autodoc_typehints = "description"
autodoc_typehints_format = "short"
autodoc_class_signature = "mixed"
autodoc_preserve_defaults = True
napoleon_google_docstring = True
napoleon_numpy_docstring = True
python_use_unqualified_type_names = True

# -- sphinx-gallery ----------------------------------------------------------
sphinx_gallery_conf = {
    "examples_dirs": ["examples"],
    "gallery_dirs": ["auto_examples"],
    "filename_pattern": r"/plot_",
    "capture_repr": ("_repr_html_",),
    "download_all_examples": False,
    "remove_config_comments": True,
    "within_subsection_order": "FileNameSortKey",
    "matplotlib_animations": False,
    "show_memory": False,
    "abort_on_example_error": False,
    "only_warn_on_example_error": False,
    "plot_gallery": "True",
}


# -- "Reproducing the paper" includes benchmarks/README.md once it exists ----
BENCH_README = ROOT / "benchmarks" / "README.md"
suppress_warnings = ["myst.xref_missing", "myst.header"]


def _include_bench_readme(app, docname, source):
    if docname == "reproducing" and BENCH_README.is_file():
        source[0] += ("\n\nbenchmarks/README.md\n--------------------\n\n"
                      ".. include:: ../benchmarks/README.md\n"
                      "   :parser: myst_parser.sphinx_\n")


def setup(app):
    app.connect("source-read", _include_bench_readme)
