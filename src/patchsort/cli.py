"""The ``patchsort`` command line: one subcommand per module in ``patchsort.commands``.

Bad input (flags, config files, result folders) ends with one line naming the problem and
exit status 2, never a traceback. A run that cannot finish for another reason (pool workers
that keep dying) ends with one line and exit status 1; ``verify`` exits 1 when it finds a
problem.
"""

from __future__ import annotations

import argparse
import importlib
import signal
import sys
import threading
from collections.abc import Sequence
from typing import NoReturn

from patchsort.camera.threads import wanted_threads
from patchsort.config import ConfigError
from patchsort.outputs import OutputError, RunError

#: subcommand name -> module in patchsort.commands
COMMANDS = {
    "run": "run",
    "snapshot": "snapshot",
    "reproduce": "reproduce",
    "sweep": "sweep",
    "compare": "compare",
    "report": "report",
    "verify": "verify",
    "view": "view",
    "bench": "bench",
    "evolve": "evolve",
    "perceive": "perceive",
    "drive": "drive",
    "fit-colours": "fit_colours",
}


class UsageError(Exception):
    """Raised by the parser instead of printing usage and exiting."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:
        raise UsageError(f"{self.prog}: {message}")


def build_parser(only: str | None = None) -> argparse.ArgumentParser:
    """The parser; with ``only``, just that subcommand's module is imported (start-up time:
    the experiment and report modules pull in matplotlib and scipy.stats)."""
    parser = _Parser(prog="patchsort", description="Patch sorting by a swarm of camera robots.")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for name, module_name in COMMANDS.items():
        if only is not None and name != only:
            continue
        module = importlib.import_module(f"patchsort.commands.{module_name}")
        p = sub.add_parser(name, help=module.HELP, description=module.HELP)
        module.add_arguments(p)
        p.set_defaults(handler=module.run)
    return parser


class Terminated(KeyboardInterrupt):
    """SIGTERM (``kill``, a batch scheduler's time limit), raised where the program is, so
    it stops as on Ctrl-C: finished trials kept, pool workers stopped, no half file."""


def _on_sigterm(signum: int, frame: object) -> None:
    raise Terminated


def main(argv: Sequence[str] | None = None) -> int:
    """Run a command; SIGTERM is handled as Ctrl-C while it runs (in the main thread)."""
    if threading.current_thread() is not threading.main_thread():
        return _main(argv)
    previous = signal.signal(signal.SIGTERM, _on_sigterm)
    try:
        return _main(argv)
    finally:
        signal.signal(signal.SIGTERM, previous)


def _main(argv: Sequence[str] | None) -> int:
    args_list = list(sys.argv[1:] if argv is None else argv)
    first = next((a for a in args_list if not a.startswith("-")), None)
    parser = build_parser(first if first in COMMANDS else None)
    try:
        args = parser.parse_args(args_list)
        if not getattr(args, "handler", None):
            parser.print_help()
            return 2
        wanted_threads()  # a bad PATCHSORT_THREADS stops here, before anything is written
        return int(args.handler(args) or 0)
    except UsageError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    except (ConfigError, OutputError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    except RunError as err:
        print(f"error: {err}", file=sys.stderr)
        return 1
    except Terminated:
        print("terminated", file=sys.stderr)
        return 128 + signal.SIGTERM
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
