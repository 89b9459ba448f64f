"""Baseline planners (OMPL) behind the lazymapf planner interface."""
