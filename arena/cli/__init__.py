"""The ``arena`` command line: ``compare``, ``report``, ``recover``, ``render``, ``see``,
``plan``, ``play``, ``cluster``, ``export-ompl``, ``scenarios``."""

from __future__ import annotations

import os
import sys
from collections.abc import Sequence

from arena_planners.arena.cli.commands import load_scenario, summary
from arena_planners.arena.cli.parser import build_parser

__all__ = ["announce_compiling", "build_parser", "load_scenario", "main", "summary"]


_announcing = False


def announce_compiling(stream=None) -> None:
    """Say so, once, when numba compiles a kernel in this process: the first run after an
    install compiles them (a minute or two on one core, vision the slowest) and caches
    them; later runs load the cache."""
    from numba.core import event

    global _announcing
    if _announcing:
        return
    _announcing = True
    pid, said = os.getpid(), []

    class Notice(event.Listener):
        def on_start(self, ev: event.Event) -> None:
            if not said and os.getpid() == pid:  # not once per forked trial
                said.append(True)
                print(
                    "arena: compiling its kernels with numba on first use (once, a minute or "
                    "two; later runs load them from numba's cache)",
                    file=stream or sys.stderr,
                    flush=True,
                )

        def on_end(self, ev: event.Event) -> None:
            pass

    event.register("numba:compile", Notice())


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``arena`` console script."""
    args = build_parser().parse_args(argv)
    if args.command not in ("scenarios", "cluster", "export-ompl", "recover"):
        announce_compiling()
    if args.command in ("compare", "play", "cluster"):  # long runs: Ctrl-C twice quits
        from arena_planners.core.isolation import interrupt_once

        interrupt_once()
    try:
        return args.func(args)
    except BrokenPipeError:  # the reader went away (arena scenarios | head): not an error
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())  # so the interpreter's last flush is silent
        return 0
    except (ValueError, OSError) as e:  # ConfigError is a ValueError
        print(f"arena {args.command}: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        from arena_planners.core.isolation import quit_on_next_interrupt

        quit_on_next_interrupt()
        print(f"arena {args.command}: interrupted; what was stored is kept", file=sys.stderr)
        return 130
