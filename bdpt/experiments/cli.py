"""``bdpt reproduce``: the experiments from the command line.

``add_parser(subparsers)`` registers the ``reproduce`` subcommand on the ``bdpt`` command
line; ``python -m bdpt.experiments [options]`` runs the same thing directly.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys

from .cluster import SchedulerUnreachableError
from .grid import SETTINGS
from .run import TaskFailedError

__all__ = ["add_arguments", "add_parser", "main", "parser", "run", "setting_of"]


def _positive(text):
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive integer; got {text!r}") from None
    if v < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer; got {v}")
    return v


def _size(text):
    try:
        w, h = (int(t) for t in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected WIDTHxHEIGHT, e.g. 64x48; got {text!r}") \
            from None
    if w < 1 or h < 1:
        raise argparse.ArgumentTypeError(f"width and height must be positive; got {text!r}")
    return w, h


def _names(text):
    return [t for t in text.split(",") if t]


def add_arguments(p: argparse.ArgumentParser) -> argparse.ArgumentParser:
    size = p.add_mutually_exclusive_group()
    size.add_argument("--quick", dest="setting", action="store_const", const="quick",
                      help="the reduced grid of `make demo` (default)")
    size.add_argument("--full", dest="setting", action="store_const", const="full",
                      help="the whole grid of the paper")
    p.set_defaults(setting="quick")
    p.add_argument("--out", default="results", help="results directory (default: results)")
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help="address of a running Dask scheduler (default: a local cluster)")
    p.add_argument("--timeout", type=float, default=5.0, metavar="SECONDS",
                   help="how long to wait for --scheduler before giving up (default: 5)")
    p.add_argument("--workers", type=_positive, default=2,
                   help="local worker processes (default: 2)")
    p.add_argument("--scenes", type=_names, metavar="A,B", help="only these scenes")
    p.add_argument("--samplers", type=_names, metavar="A,B", help="only these samplers")
    p.add_argument("--seeds", type=_positive, help="seeds per sampler and n")
    p.add_argument("--size", type=_size, metavar="WxH", help="image resolution")
    p.add_argument("--n-max", type=_positive, metavar="N",
                   help="largest samples per pixel and technique of the grid")
    p.add_argument("--master-spp", type=_positive,
                   help="master samples per pixel and technique (at least 1024 advised)")
    p.add_argument("--cache", help="master image cache (default: OUT/cache)")
    p.add_argument("--masters-only", action="store_true",
                   help="only build the missing master images")
    p.add_argument("--no-progress", dest="progress", action="store_false",
                   help="no progress bars")
    return p


def add_parser(subparsers):
    """Register ``reproduce`` on a ``bdpt`` command line's subparsers; returns the parser."""
    p = subparsers.add_parser(
        "reproduce", help="run the paper's experiments on Dask and write the report",
        description="Render master images and the experiment grid (scene x sampler x n x "
                    "seed) on Dask, storing every finished image, then write the report. "
                    "A rerun computes only what is missing.")
    add_arguments(p)
    p.set_defaults(func=run)
    return p


def setting_of(args):
    """The :class:`~bdpt.experiments.grid.Setting` the parsed arguments ask for."""
    setting = SETTINGS[args.setting]
    changes = {}
    if args.seeds:
        changes["seeds"] = args.seeds
    if args.size:
        changes["width"], changes["height"] = args.size
    if args.n_max:
        changes["n_max"] = args.n_max
    if args.master_spp:
        if args.master_spp % setting.master_replications:
            raise ValueError(f"--master-spp must be a multiple of {setting.master_replications} "
                             f"(the master's replications); got {args.master_spp}")
        changes["master_spp"] = args.master_spp
    return dataclasses.replace(setting, **changes)


def run(args, got=None) -> int:
    """Run parsed arguments; errors a user can fix become one message and exit status 2.

    SIGINT or SIGTERM (inside :func:`lowdisc.files.stop_on_signals`, as the command lines
    run it) stops the run: every finished task is stored, and the same command resumes
    from them; the status is 130 (143 for SIGTERM).
    """
    from lowdisc.files import exit_status

    from .pipeline import reproduce

    try:
        done = reproduce(setting_of(args), args.out, scheduler=args.scheduler,
                         timeout=args.timeout, workers=args.workers, scenes=args.scenes,
                         samplers=args.samplers, cache=args.cache, masters_only=args.masters_only,
                         progress=args.progress)
    except (ValueError, SchedulerUnreachableError) as exc:
        print(f"bdpt reproduce: error: {exc}", file=sys.stderr)
        return 2
    except TaskFailedError as exc:
        print(f"bdpt reproduce: error: {exc}\nthe other results are stored; rerun to retry "
              "the failed ones", file=sys.stderr)
        return 1
    except KeyboardInterrupt as exc:
        print(f"\nbdpt reproduce: interrupted: every finished image is stored in {args.out}; "
              "the same command resumes from them and computes only the rest", file=sys.stderr)
        return exit_status(exc)
    if done.report is not None:
        print(f"The report is at {done.report}")
    return 0


def parser() -> argparse.ArgumentParser:
    """The parser of ``python -m bdpt.experiments``."""
    p = argparse.ArgumentParser(prog="python -m bdpt.experiments",
                                description="Run the paper's experiments and write the report.")
    return add_arguments(p)


def main(argv=None, *, program: bool = False) -> int:
    """Run ``python -m bdpt.experiments`` with ``argv`` (default ``sys.argv[1:]``); return
    the exit status. ``program=True`` (run as ``python -m``) ignores SIGINT and SIGTERM once
    the run is over, so that a signal sent as it exits cannot replace its status."""
    from lowdisc.files import exit_status, stop_on_signals

    with stop_on_signals(program=program):
        try:
            return run(parser().parse_args(argv))
        except KeyboardInterrupt as exc:  # while starting: nothing to keep yet
            print("bdpt reproduce: interrupted before any task started", file=sys.stderr)
            return exit_status(exc)
