"""Rendering of worlds and plans to self-contained, offline HTML (meshcat)."""

from .html import render_html, render_plan

__all__ = ["render_html", "render_plan"]
