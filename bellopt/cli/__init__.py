"""The ``bellopt`` command line.

One module per group of subcommands (:mod:`.simulate`, :mod:`.diagram`,
:mod:`.optimize`, :mod:`.solve`), each with a ``register(subparsers)``;
:mod:`._common` holds what they share (option types, exit codes, output
helpers). Imports point one way: this module -> command modules -> ``_common``.

Subcommands: ``simulate``, ``classify``, ``plot-motion`` (:mod:`.simulate`);
``diagram``, ``diagram-1d``, ``diagram-diff`` (:mod:`.diagram`); ``optimize``,
``compare-launch`` (:mod:`.optimize`); ``solve``, ``report`` (:mod:`.solve`). Each module's
docstring gives the usage of its commands; ``bellopt COMMAND --help`` the details.

Exit codes:

* 0 -- success;
* 1 -- the simulation stopped before the requested time (status other than
  ``ok``), or a long task did not reach its goal (no validated launch, a
  failed diagram cell): the output is still written and the reason goes to stderr;
* 2 -- a user error (bad option value, unreadable bell or launch file,
  unwritable output path, a write that failed: read-only, no permission, disk
  full): one line ``bellopt: error: ...`` on stderr, no traceback;
* 130 / 143 -- stopped by SIGINT (Ctrl-C) / SIGTERM: one line on stderr saying
  what was kept and the command that resumes (:mod:`bellopt._interrupt`).

:func:`main` takes ``argv`` (default ``sys.argv[1:]``) and *returns* the exit
code, so the CLI can be driven in-process (``bellopt.cli.main([...])``).
"""
from __future__ import annotations

import argparse
import os
import sys

from .. import _interrupt, _progress
from ..params import ParameterError
from ._common import EXIT_OK, EXIT_USAGE, PROG, UsageError, _Parser, interrupted_line, write_error

__all__ = ["main", "build_parser"]


def build_parser() -> argparse.ArgumentParser:
    # lazy: import time (a command loads only what it runs)
    from .. import __version__
    from . import bell, continuation, diagram, identify, launch, optimize, simulate, solve
    from . import compile as compile_cmd
    from . import loads as loads_cmd

    parser = _Parser(prog=PROG, description="Church-bell dynamics: simulate the yoke-bell-clapper "
                     "model, classify its ringing scheme, plot its motion. Every run starts "
                     "from rest.",
                     epilog="Exit codes: 0 success, 1 simulation stopped early, 2 user error.")
    parser.add_argument("--version", action="version", version=f"{PROG} {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for mod in (simulate, diagram, optimize, solve, launch, continuation, bell, identify, loads_cmd,
                compile_cmd):
        mod.register(sub)
    return parser


def main(argv=None) -> int:
    """Run the CLI with ``argv`` (default ``sys.argv[1:]``); return the exit code.

    Called without ``argv`` (as the ``bellopt`` program), the command runs in a
    supervised child process (:func:`bellopt._interrupt.supervise`), so SIGINT
    and SIGTERM stop it within seconds even inside native code.
    """
    if argv is None:
        argv = sys.argv[1:]
        import contextlib
        import io

        try:  # for the line printed if the child must be killed; the child reports errors
            with contextlib.redirect_stdout(io.StringIO()), \
                    contextlib.redirect_stderr(io.StringIO()):
                args = build_parser().parse_args(argv)
        except (SystemExit, UsageError, ParameterError):
            args = None
        return _interrupt.supervise(
            lambda: _main(argv), interrupted_line=lambda exc: interrupted_line(exc, args, argv))
    return _main(list(argv))


def _interrupt_cause(exc):
    """The :class:`~bellopt._interrupt.Interrupted` behind ``exc`` (its cause or context), or None."""
    seen = set()
    while exc is not None and id(exc) not in seen:
        if isinstance(exc, _interrupt.Interrupted):
            return exc
        seen.add(id(exc))
        exc = exc.__cause__ or exc.__context__
    return None


def _interrupted(exc, args, argv) -> int:
    """Print the one interrupted line (no further signal can cut it short) and return the
    exit code, 128 + signal."""
    _interrupt.reporting()
    print(interrupted_line(exc, args, argv), file=sys.stderr)
    _interrupt.reported(exc.exit_code)
    return exc.exit_code


def _main(argv) -> int:
    parser = build_parser()
    args = None
    try:
        with _interrupt.handling():
            args = parser.parse_args(argv)
            quiet = getattr(args, "quiet", False) or getattr(args, "json", False)
            with _progress.showing(None if not quiet else False):
                code = args.func(args)
            # a Ctrl-C that a library turned into an ordinary error, taken for a failure
            # by the code that called it: the run went on, but it was asked to stop
            signum = _interrupt.swallowed()
            if signum is not None:
                raise _interrupt.Interrupted(signum)
            return code
    except _interrupt.Interrupted as exc:
        return _interrupted(exc, args, argv)
    except SystemExit as exc:  # --help, --version
        return exc.code if isinstance(exc.code, int) else (0 if exc.code is None else EXIT_USAGE)
    except (UsageError, ParameterError) as exc:
        msg = " ".join(str(exc).split())  # one line
        print(f"{PROG}: error: {msg}", file=sys.stderr)
        return EXIT_USAGE
    except BrokenPipeError:  # e.g. piped into head
        try:
            sys.stdout = open(os.devnull, "w")
        except OSError:
            pass
        return EXIT_OK
    except OSError as exc:  # a write that failed after the up-front checks (e.g. disk full)
        print(f"{PROG}: error: {write_error(exc)}", file=sys.stderr)
        return EXIT_USAGE
    except Exception as exc:
        # A signal handled where Python wraps what is raised comes back as another error:
        # a SystemError from a C extension's callback (numpy asking CasADi for an array),
        # a RuntimeError from a class being built while a library is imported
        # (matplotlib's __set_name__), an ImportError from a C extension whose
        # initialisation it cut short (matplotlib's _image). Its cause is the interrupt,
        # or the handler raised one that the error no longer carries.
        intr = _interrupt_cause(exc)
        signum = _interrupt.swallowed()
        if intr is None and signum is not None:
            intr = _interrupt.Interrupted(signum)
        if intr is None:
            raise
        return _interrupted(intr, args, argv)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
