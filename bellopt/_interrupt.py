"""Stopping cleanly on SIGINT (Ctrl-C) and SIGTERM.

One mechanism for every long task:

* :func:`handling` (used by :func:`bellopt.cli.main`) turns both signals into
  :class:`Interrupted`, a :class:`KeyboardInterrupt` that knows its signal,
  so the CLI exits ``128 + signal`` (130 or 143) with one line.
* Native code that swallows Python exceptions (CasADi catches the
  ``KeyboardInterrupt`` raised inside IPOPT and reports an ordinary failed
  solve, ``NonIpopt_Exception_Thrown``) runs inside :func:`native`: there a
  signal only sets a flag, IPOPT's iteration callback
  (:func:`ipopt_callback`) asks IPOPT to stop at the next iteration, and the
  flag is raised as :class:`Interrupted` when the block ends -- so an
  interrupted solve never comes back as a result.
* Where Python ignores what is raised (a finalizer, a weakref callback run by the
  garbage collector, an at-fork hook) the handler's :class:`Interrupted` is not
  printed as "Exception ignored": it becomes pending again and is raised once
  ordinary code runs.
* Worker processes ignore SIGINT (:func:`worker_init`); the parent stops them
  when it is interrupted (:func:`stop_pool`).
* The ``bellopt`` program runs each command in a child process
  (:func:`supervise`): the parent forwards the signal, and if the child has not
  stopped within :data:`GRACE` seconds (busy in native code that does not look
  at signals), kills it (its workers die with it) and prints the line itself.
  Every file is written atomically and every cache entry after its result, so
  a killed child leaves finished results only.

The pending signal is process-wide state by nature (a signal reaches the
process, not an object); it lives here and nowhere else.
"""
from __future__ import annotations

import contextlib
import os
import signal
import sys
import threading
import time

from . import _progress

__all__ = ["Interrupted", "handling", "native", "pending", "check", "swallowed", "worker_init",
           "stop_pool", "ipopt_callback", "deferred", "supervise", "reported", "GRACE"]

#: Seconds a supervised command has to stop by itself after a signal before its
#: process group is killed (native code such as CasADi's symbolic algebra can
#: hold the interpreter for seconds without looking at signals).
GRACE = 1.2

_SIGNALS = (signal.SIGINT, signal.SIGTERM)
_NAMES = {signal.SIGINT: "SIGINT", signal.SIGTERM: "SIGTERM"}


class Interrupted(KeyboardInterrupt):
    """The run was stopped by a signal.

    Parameters
    ----------
    signum : int
        The signal (``signal.SIGINT`` or ``signal.SIGTERM``).
    """

    def __init__(self, signum: int = signal.SIGINT):
        super().__init__(_NAMES.get(signum, f"signal {signum}"))
        self.signum = int(signum)

    @property
    def exit_code(self) -> int:
        """``128 + signum``: 130 for SIGINT, 143 for SIGTERM."""
        return 128 + self.signum

    @property
    def name(self) -> str:
        return _NAMES.get(self.signum, f"signal {self.signum}")


class _State:
    signum: int | None = None  # the signal received and not raised yet
    quiet = 0  # > 0 inside native() or deferred(): record, do not raise
    child_flag = None  # in a supervised child: the byte shared with the parent
    before_reporting = None  # the handlers that reporting() replaced, restored by reported()
    recheck = False  # inside handling(): SIGALRM raises a signal the compiler kept (_recheck)
    raised = None  # the signal of the Interrupted raised inside handling(): stopping, so
    # repeated signals are ignored


_state = _State()


#: Where an exception raised by the handler would be swallowed by a C callback and leave
#: the process broken (numba compiling through llvmlite's ctypes callbacks: a segfault).
_NO_RAISE = ("/llvmlite/", "/numba/core/")


def _in_compiler(frame) -> bool:
    while frame is not None:
        if any(part in frame.f_code.co_filename for part in _NO_RAISE):
            return True
        frame = frame.f_back
    return False


#: Seconds between the looks at a signal recorded inside the compiler (SIGALRM).
_RECHECK = 0.05
_CAN_RECHECK = hasattr(signal, "setitimer") and hasattr(signal, "SIGALRM")


def _raising_handler(signum, frame):
    if _state.raised is not None:  # a repeat (Ctrl-C reaches the group, and the parent
        # forwards it)
        return
    _state.signum = signum
    if not _state.quiet and not _in_compiler(frame):
        _state.signum = None
        _state.raised = signum
        raise Interrupted(signum)
    # inside native code: recorded, raised when the block ends. Inside the compiler:
    # recorded, and raised as soon as the compiler returns (_recheck); a compilation
    # that outlasts the grace period is stopped by the supervising parent. Without the
    # recheck a compilation that ended within it let the command run to its end.
    if not _state.quiet and _state.recheck:
        signal.setitimer(signal.ITIMER_REAL, _RECHECK)


def _recheck(signum, frame):
    """SIGALRM: raise a signal recorded inside the compiler once the compiler returned."""
    if _state.signum is None or _state.raised is not None or _state.quiet:
        return  # nothing pending, already stopping, or a block that raises it at its end
    if _in_compiler(frame):
        signal.setitimer(signal.ITIMER_REAL, _RECHECK)
        return
    check()


def _unraisable(hook, unraisable) -> None:
    """``sys.unraisablehook`` inside :func:`handling`: the handler's :class:`Interrupted`
    raised inside a finalizer, a weakref callback or an at-fork hook, where Python ignores
    what is raised and prints "Exception ignored ... Traceback". It is pending again
    instead, and raised once ordinary code runs (:func:`_recheck`): without that the run
    printed a traceback and went on to its end. Anything else goes to ``hook``."""
    exc = unraisable.exc_value
    if not isinstance(exc, Interrupted):
        hook(unraisable)
        return
    if _state.raised == exc.signum and _state.signum is None:
        _state.raised = None
        _state.signum = exc.signum
        if _state.recheck and not _state.quiet:
            signal.setitimer(signal.ITIMER_REAL, _RECHECK)


def _main_thread() -> bool:
    return threading.current_thread() is threading.main_thread()


@contextlib.contextmanager
def handling():
    """SIGINT and SIGTERM raise :class:`Interrupted` inside the block (main thread only)."""
    if not _main_thread():
        yield
        return
    old = {s: signal.getsignal(s) for s in _SIGNALS}
    _state.signum = None
    _state.raised = None
    for s in _SIGNALS:
        signal.signal(s, _raising_handler)
    # the recheck's SIGALRM only where nobody else uses it
    _state.recheck = _CAN_RECHECK and signal.getsignal(signal.SIGALRM) == signal.SIG_DFL
    if _state.recheck:
        old[signal.SIGALRM] = signal.signal(signal.SIGALRM, _recheck)
    hook = sys.unraisablehook
    sys.unraisablehook = lambda unraisable: _unraisable(hook, unraisable)
    try:
        yield
    finally:
        sys.unraisablehook = hook
        if _state.recheck:
            signal.setitimer(signal.ITIMER_REAL, 0)
            _state.recheck = False
        for s, h in old.items():
            signal.signal(s, h)


def pending() -> int | None:
    """The signal received inside :func:`native` / :func:`deferred` and not raised yet."""
    return _state.signum


def check() -> None:
    """Raise :class:`Interrupted` if a signal is pending."""
    s = _state.signum
    if s is not None:
        _state.signum = None
        _state.raised = s
        raise Interrupted(s)


def swallowed() -> int | None:
    """The signal of an :class:`Interrupted` raised inside :func:`handling` although the
    block went on: something between the handler and the command caught it (CasADi turns
    an exception raised inside one of its calls into an ordinary error, which a caller may
    take for a failed step). The command must still stop; None if nothing was raised.
    A signal still pending (one swallowed where no recheck can raise it) counts too."""
    return _state.raised if _state.raised is not None else _state.signum


@contextlib.contextmanager
def _recording():
    """Inside the block a signal is only recorded; raised when the outermost block ends."""
    if not _main_thread():
        yield
        return
    installed = {}
    # Outside handling() (library use) SIGINT still has Python's default handler:
    # record it here too, so an interrupted solve is never taken for a failed one.
    if signal.getsignal(signal.SIGINT) is signal.default_int_handler:
        installed[signal.SIGINT] = signal.signal(signal.SIGINT, _raising_handler)
    _state.quiet += 1
    try:
        yield
    finally:
        _state.quiet -= 1
        for s, h in installed.items():
            signal.signal(s, h)
    if not _state.quiet:
        check()


def native():
    """Context manager around native calls that swallow exceptions (IPOPT via CasADi).

    A signal received inside sets a flag (seen by :func:`pending` and by the
    IPOPT callback, which stops the solve); :class:`Interrupted` is raised
    when the block ends.
    """
    return _recording()


def deferred():
    """Context manager around a group of writes that belong together: a signal
    received inside is raised when the block ends, so the group is written whole."""
    return _recording()


def reporting() -> None:
    """The command is stopping on a signal and is about to print its interrupted line: a
    further signal (a supervising parent forwards the one the process group also got)
    must not kill it between the line and :func:`reported`, or the parent would print
    the line a second time."""
    if _main_thread():
        _state.before_reporting = {s: signal.signal(s, signal.SIG_IGN) for s in _SIGNALS}


def reported(code: int) -> None:
    """The interrupted line is printed: tell a supervising parent, and (in a
    supervised child) exit at once -- every file is already closed, and the
    interpreter's shutdown could outlast the parent's patience."""
    sys.stdout.flush()
    sys.stderr.flush()
    if _state.child_flag is not None:
        _state.child_flag[0] = 1
        os._exit(code)
    for s, h in (_state.before_reporting or {}).items():  # in-process: as it was
        signal.signal(s, h)
    _state.before_reporting = None


def worker_init() -> None:
    """Initializer of worker processes: the parent decides when they stop, and they
    do not outlive it."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    _die_with_parent(os.getppid())


def _die_with_parent(parent: int) -> None:
    """Linux: get SIGKILL when the parent process dies (a killed run leaves no orphans)."""
    if not sys.platform.startswith("linux"):
        return
    try:
        import ctypes

        ctypes.CDLL(None, use_errno=True).prctl(1, int(signal.SIGKILL), 0, 0, 0)  # PDEATHSIG
    except (OSError, AttributeError):
        return
    if os.getppid() != parent:  # it died before prctl took effect
        os._exit(128 + int(signal.SIGKILL))


def stop_pool(executor) -> None:
    """Stop a :class:`concurrent.futures.ProcessPoolExecutor` now: terminate its workers.

    ``shutdown(cancel_futures=True)`` would wait for the running tasks (whole
    diagram chunks); an interrupted run must stop within seconds.
    """
    procs = list((getattr(executor, "_processes", None) or {}).values())
    for p in procs:
        try:
            p.terminate()
        except (OSError, AttributeError):
            pass
    executor.shutdown(wait=False, cancel_futures=True)
    for p in procs:
        try:
            p.join(2.0)
        except (OSError, AttributeError, AssertionError):
            pass


_CALLBACK = None


def ipopt_callback():
    """A CasADi iteration callback that stops IPOPT once a signal is pending.

    Returns
    -------
    casadi.Callback
        Pass it as the ``iteration_callback`` option of ``casadi.nlpsol``
        (one shared instance: it holds no state of its own).
    """
    global _CALLBACK
    if _CALLBACK is None:
        _CALLBACK = _make_callback()
    return _CALLBACK


def _make_callback():
    import casadi as ca

    class _Stop(ca.Callback):
        def __init__(self):
            ca.Callback.__init__(self)
            self.construct("bellopt_interrupt", {})

        def get_n_in(self):
            return ca.nlpsol_n_out()

        def get_n_out(self):
            return 1

        def get_name_in(self, i):
            return ca.nlpsol_out(i)

        def get_name_out(self, i):
            return "ret"

        def get_sparsity_in(self, i):
            return ca.Sparsity(0, 0)

        def eval(self, arg):
            _progress.ipopt_iteration()
            return [1 if _state.signum is not None else 0]

    return _Stop()


class _Forwarded(Exception):
    pass


def supervise(run, *, interrupted_line, grace: float = GRACE) -> int:
    """Run ``run()`` (returns an exit code) in a forked child; stop it on SIGINT/SIGTERM.

    Parameters
    ----------
    run : callable
        The command; called in the child, which returns its result as the exit code.
    interrupted_line : callable
        ``interrupted_line(Interrupted)`` -> the line to print when the child had to be killed.
    grace : float, optional
        Seconds the child has to stop by itself; default :data:`GRACE`.

    Returns
    -------
    int
        The child's exit code, or ``128 + signal`` if it was killed.
    """
    if not hasattr(os, "fork") or not _main_thread():
        return run()
    import mmap

    sys.stdout.flush()
    sys.stderr.flush()
    flag = mmap.mmap(-1, 1)  # shared with the child: 1 once it printed its interrupted line
    parent = os.getpid()
    pid = os.fork()
    if pid == 0:  # the child: in the parent's process group, so group signals reach it
        _die_with_parent(parent)
        _state.child_flag = flag
        code = run()
        # every file is closed and every pool stopped: skip the interpreter's shutdown,
        # which (numba and llvmlite tearing down) takes half a second after the last line
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(code)

    code = _parent(pid, interrupted_line, grace, flag)
    # the parent has nothing to clean up: skip the interpreter's slow shutdown
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)


def _parent(pid, interrupted_line, grace, flag) -> int:
    got = []

    def handler(signum, frame):
        got.append(signum)
        raise _Forwarded

    def ended(status):
        code = os.waitstatus_to_exitcode(status)
        code = code if code >= 0 else 128 - code
        if os.WIFSIGNALED(status) and code - 128 in _SIGNALS and flag[0] == 0:
            # killed by the signal without its line (where its handler was the default
            # one, e.g. inside a native library): say it here. A child that exited with
            # 128 + signal itself has said it.
            print(interrupted_line(Interrupted(code - 128)), file=sys.stderr)
        return code

    old = {s: signal.signal(s, handler) for s in _SIGNALS}
    try:
        while True:
            try:
                _, status = os.waitpid(pid, 0)
                return ended(status)
            except _Forwarded:
                break
            except ChildProcessError:
                return 1
        for s in old:  # a second signal must not interrupt the stopping
            signal.signal(s, lambda *a: got.append(a[0]))
        signum = got[0]
        try:
            os.kill(pid, signum)
        except ProcessLookupError:
            pass
        deadline = time.monotonic() + grace
        try:
            while time.monotonic() < deadline:
                done, status = os.waitpid(pid, os.WNOHANG)
                if done:
                    return ended(status)
                time.sleep(0.02)
            os.kill(pid, signal.SIGKILL)  # its workers die with it (_die_with_parent)
            os.waitpid(pid, 0)
        except (ChildProcessError, ProcessLookupError):
            # reaped already: the signal came as the first waitpid returned, so its
            # status was lost with the _Forwarded raised before it could be kept
            pass
        if flag[0] == 0:  # the child did not get to say it
            print(interrupted_line(Interrupted(signum)), file=sys.stderr)
        return 128 + signum
    finally:
        for s, h in old.items():
            signal.signal(s, h)
