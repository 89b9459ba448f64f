"""The ``bench`` subcommand: run a suite, then write its tables and figures."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def add_bench_commands(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Add ``bench SUITE.toml [--quick] [--out DIR] [--jobs K] [--scheduler ADDRESS]``."""
    p = subparsers.add_parser("bench", help="run a benchmark suite and report paper-style tables")
    p.add_argument("suite", help="suite file (TOML)")
    p.add_argument("--quick", action="store_true", help="apply the suite's [quick] overrides")
    p.add_argument("--out", metavar="DIR",
                   help="output directory (default bench-<suite name>[-quick])")
    p.add_argument("--jobs", type=int, metavar="K",
                   help="local worker processes (default: all cores)")
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help="run on a dask.distributed scheduler (workers must share the roadmap "
                        "cache and DIR)")
    p.add_argument("--report-only", action="store_true", help="only rewrite tables and figures")
    p.add_argument("--no-progress", action="store_true", help="no progress bars")
    p.set_defaults(func=_cmd_bench)
    return p


def _error(message: str) -> int:
    print(f"lazymapf: error: {message}", file=sys.stderr)
    return 2


def _cmd_bench(args: argparse.Namespace) -> int:
    from .report import write_report
    from .runner import run_suite
    from .suite import SuiteError, load_suite

    if args.jobs is not None and args.jobs < 1:
        return _error(f"--jobs must be at least 1, got {args.jobs}")
    try:
        suite = load_suite(args.suite, quick=args.quick)
    except SuiteError as exc:
        return _error(str(exc))
    out = Path(args.out or f"bench-{suite.name}{'-quick' if args.quick else ''}")
    client = executor = None
    try:
        if not args.report_only:
            if args.scheduler:
                try:
                    from dask.distributed import Client
                except ImportError:
                    return _error("--scheduler needs dask.distributed "
                                  "(pip install 'lazymapf[bench]')")
                try:
                    client = Client(args.scheduler, timeout=30)
                except OSError as exc:
                    return _error(f"cannot reach scheduler {args.scheduler}: {exc}")
                executor = client.get_executor()
            csv_path = run_suite(suite, out, executor=executor, jobs=args.jobs,
                                 progress=not args.no_progress)
        else:
            csv_path = out / "results.csv"
            if not csv_path.exists():
                return _error(f"{csv_path}: no results to report")
        title = f"{suite.name}{' (quick)' if args.quick else ''}"
        written = write_report(csv_path, out, title=title)
    except SuiteError as exc:
        return _error(str(exc))
    finally:
        if client is not None:
            client.close()
    print(f"wrote {csv_path} and {', '.join(str(p) for p in written)}")
    return 0
