"""The benchmark harness: suite files, a resumable sweep runner and paper-style reports."""

from .report import write_report
from .runner import Run, expand_runs, run_suite
from .suite import SceneSpec, Suite, SuiteError, load_suite

__all__ = ["Run", "SceneSpec", "Suite", "SuiteError", "expand_runs", "load_suite", "run_suite",
           "write_report"]
