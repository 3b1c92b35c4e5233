"""Shared fixtures and helpers of the test suite.

Layout: ``tests/<part>/`` mirrors ``bellopt/<part>/`` (``sim``, ``diagram``,
``design``, ``optimize``, ``cli``); package-wide checks sit at the top.
``independent_scipy.py`` (here, so benchmarks can import it too) is the
independent reference integration, written without importing bellopt.
"""
from __future__ import annotations

import os
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest

from bellopt.cli import main

#: Two chaotic-enough cells run for 1200 s; their events, saved to ``argv[1]`` (npz), are
#: compared bit for bit between a process that compiled the kernel and one that loaded it.
CELLS_SCRIPT = """
import sys, numpy as np, bellopt
out = []
for lr, torque in ((-0.5, 400.0), (0.1, 300.0)):
    r = bellopt.simulate(lr=lr, torque=torque, t_end=1200.0)
    out.append(np.c_[r.events.t, r.events.x_after, r.events.energy_dissipated])
np.savez(sys.argv[1], *out)
"""
_COMPILED_RUN = "BELLOPT_TESTS_COMPILED_RUN"


def pytest_configure(config):
    """Compile the kernels once, before any test (and before xdist starts its workers).

    Without it, every worker and every command-line test's subprocess finding a cold cache
    compiles the kernel at the same time (about 2.5 min of a core each). Where the cache is
    cold, the compiling process also runs :data:`CELLS_SCRIPT`: the compiled-against-cached
    test then needs only the cached run (:func:`compiled_run`).
    """
    if hasattr(config, "workerinput"):  # an xdist worker: its controller did it
        return
    from bellopt.cli.compile import compile_kernels
    from bellopt.sim.simulator import kernel_cached

    installed = _installed_copy_compile()

    if not kernel_cached():
        out = Path(tempfile.mkdtemp(prefix="bellopt-tests-")) / "compiled.npz"
        script = "from bellopt.cli.compile import compile_kernels\ncompile_kernels()\n" + CELLS_SCRIPT
        print("conftest: compiling the kernels once for every test (about 2.5-4 min) ...",
              file=sys.stderr, flush=True)
        subprocess.run([sys.executable, "-c", script, str(out)], check=True)
        os.environ[_COMPILED_RUN] = str(out)  # the workers inherit it
    compile_kernels()  # loads them here (and compiles any part the subprocess did not)
    if installed is not None and installed.wait() != 0:
        raise RuntimeError("bellopt compile of the installed package failed")


def _installed_copy_compile():
    """Start ``bellopt compile`` of the installed package when it is another copy than the one
    imported here (``python -m pytest`` in a checkout imports the checkout; the ``bellopt``
    program and ``python -m bellopt`` run elsewhere import the installed one, with its own
    numba cache). Returns the process, or None."""
    import bellopt

    script = Path(sys.executable).with_name("bellopt")
    if not script.is_file():
        return None
    where = subprocess.run([sys.executable, "-c", "import bellopt; print(bellopt.__file__)"],
                           capture_output=True, text=True, cwd=tempfile.gettempdir())
    other = where.stdout.strip()
    if where.returncode != 0 or not other or Path(other).resolve() == Path(bellopt.__file__).resolve():
        return None
    return subprocess.Popen([str(script), "compile", "--quiet"], cwd=tempfile.gettempdir())


@pytest.fixture(scope="session")
def compiled_run():
    """The npz of :data:`CELLS_SCRIPT` from the process that compiled the package's kernel
    in this test session, or None if the cache was warm when the session started."""
    path = os.environ.get(_COMPILED_RUN)
    return Path(path) if path and Path(path).is_file() else None


@pytest.fixture
def run_cli(capsys):
    """Run ``bellopt ARGV...`` in-process; return ``(exit_code, stdout, stderr)``."""

    def run(*argv):
        code = main([str(a) for a in argv])
        out, err = capsys.readouterr()
        return code, out, err

    return run
