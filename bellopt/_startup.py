"""What the ``bellopt`` program sets before it imports its libraries.

Imported first by the package. Only when the process is the ``bellopt``
program (``bellopt ...`` or ``python -m bellopt``):

* Ctrl-C while it is still importing: where SIGINT / SIGTERM still have their
  default handlers (or are ignored), a signal received before the command starts ends the process
  at once with the one line every interrupted command prints (nothing has been
  written yet). :func:`bellopt._interrupt.handling` replaces these handlers when
  the command starts.
* One BLAS thread (:data:`BLAS_THREADS`), unless the environment says otherwise:
  bellopt's dense algebra is small (an identification's Jacobian is 9000 x 9), where
  more threads only wait on each other. With three identifications side by side on
  two cores, OpenBLAS's default threads made each take 6 s instead of 2 s.

Library imports are not affected.
"""
from __future__ import annotations

import os
import signal
import sys

__all__ = []

#: Environment variables the program sets to 1 where they are unset (the BLAS libraries
#: numpy and scipy may be built with read them when they load).
BLAS_THREADS = ("OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")


def _is_program() -> bool:
    # while "python -m bellopt" imports the package, sys.argv[0] is "-m"
    name = os.path.basename(sys.argv[0]) if sys.argv and sys.argv[0] else ""
    return name in ("bellopt", "-m")


def _stop(signum, frame):
    import shlex

    name = "SIGINT" if signum == signal.SIGINT else "SIGTERM"
    args = shlex.join(sys.argv[1:])
    # the real stderr: the signal may come while the program parses its arguments with
    # sys.stderr redirected (bellopt.cli.main)
    err = sys.__stderr__ or sys.stderr
    # in a supervised child that has not started its command yet: tell the parent the
    # line is said (bellopt._interrupt.supervise), or it would say it again
    mod = sys.modules.get("bellopt._interrupt")
    flag = getattr(getattr(mod, "_state", None), "child_flag", None)
    if flag is not None:
        flag[0] = 1
    try:
        err.write(f"bellopt: interrupted ({name}): nothing was written (stopped while "
                  f"starting); to run it again: bellopt {args}\n")
        err.flush()
    finally:
        os._exit(128 + signum)


if _is_program():
    for _var in BLAS_THREADS:
        os.environ.setdefault(_var, "1")
    try:
        # an ignored signal too (inherited from the process that started this one): the
        # command's own handlers take both signals once it runs, so ignoring them only
        # while it starts would lose a signal sent then, and the run would go on to its end
        if signal.getsignal(signal.SIGINT) in (signal.default_int_handler, signal.SIG_IGN):
            signal.signal(signal.SIGINT, _stop)
        if signal.getsignal(signal.SIGTERM) in (signal.SIG_DFL, signal.SIG_IGN):
            signal.signal(signal.SIGTERM, _stop)
    except ValueError:  # not the main thread
        pass
