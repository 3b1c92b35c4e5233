"""Shared fixtures and helpers of the test suite.

Layout: ``tests/<part>/`` mirrors ``bellopt/<part>/`` (``sim``, ``diagram``,
``design``, ``optimize``, ``cli``); package-wide checks sit at the top.
``independent_scipy.py`` (here, so benchmarks can import it too) is the
independent reference integration, written without importing bellopt.
"""
from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest

# As in the bellopt program (bellopt._startup): one BLAS thread per process, set before
# the xdist workers start (they inherit it before their numpy loads); two workers on two
# cores with OpenBLAS's own threads each would only contend.
for _var in ("OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

from bellopt.cli import main  # noqa: E402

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
    cold, two processes compile at once: the simulator (which then runs
    :data:`CELLS_SCRIPT`, so the compiled-against-cached test needs only the cached run,
    :func:`compiled_run`) and the classifier with the loads. The installed copy of the
    package, where it is another copy than the one imported here, gets the same cache.
    """
    if hasattr(config, "workerinput"):  # an xdist worker: its controller did it
        return
    from bellopt.cli.compile import compile_kernels
    from bellopt.sim.simulator import kernel_cached

    if not kernel_cached():
        out = Path(tempfile.mkdtemp(prefix="bellopt-tests-")) / "compiled.npz"
        head = "from bellopt.cli.compile import compile_kernels\n"
        print("conftest: compiling the kernels once for every test (about 2.5-4 min) ...",
              file=sys.stderr, flush=True)
        procs = [subprocess.Popen([sys.executable, "-c", head + "compile_kernels(parts=('simulator',))\n"
                                   + CELLS_SCRIPT, str(out)]),
                 subprocess.Popen([sys.executable, "-c", head +
                                   "compile_kernels(parts=('classifier', 'loads'))"])]
        if any(p.wait() != 0 for p in procs):
            raise RuntimeError("compiling the kernels failed (see above)")
        os.environ[_COMPILED_RUN] = str(out)  # the workers inherit it
    compile_kernels()  # loads them here (and compiles any part the subprocesses did not)
    _installed_copy_cache()


def _installed_copy_cache() -> None:
    """Give the installed package the kernels compiled here, where it is another copy than
    the one imported (``python -m pytest`` in a checkout imports the checkout; the
    ``bellopt`` program and ``python -m bellopt`` run elsewhere import the installed one,
    with its own numba cache next to it). numba keys its cache on the source's content,
    so the cache files of each module whose source is byte-identical are copied; then
    ``bellopt compile`` of that copy loads them (or compiles what differs)."""
    import bellopt

    script = Path(sys.executable).with_name("bellopt")
    if not script.is_file():
        return
    where = subprocess.run([sys.executable, "-c", "import bellopt; print(bellopt.__file__)"],
                           capture_output=True, text=True, cwd=tempfile.gettempdir())
    here = Path(bellopt.__file__).resolve().parent
    other = Path(where.stdout.strip()).resolve().parent if where.returncode == 0 else None
    if other is None or other == here:
        return
    for cache in here.rglob("__pycache__"):
        folder = cache.parent.relative_to(here)
        for f in list(cache.glob("*.nbi")) + list(cache.glob("*.nbc")):
            src = cache.parent / (f.name.split(".")[0] + ".py")
            dst_src = other / folder / src.name
            if src.is_file() and dst_src.is_file() and src.read_bytes() == dst_src.read_bytes():
                (other / folder / "__pycache__").mkdir(exist_ok=True)
                shutil.copy2(f, other / folder / "__pycache__" / f.name)
    r = subprocess.run([str(script), "compile", "--quiet"], cwd=tempfile.gettempdir())
    if r.returncode != 0:
        raise RuntimeError("bellopt compile of the installed package failed")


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
