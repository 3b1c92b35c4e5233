"""Shared fixtures and helpers of the test suite.

Layout: ``tests/<part>/`` mirrors ``bellopt/<part>/`` (``sim``, ``diagram``,
``design``, ``optimize``, ``cli``); package-wide checks sit at the top.
``independent_scipy.py`` (here, so benchmarks can import it too) is the
independent reference integration, written without importing bellopt.
"""
from __future__ import annotations

import pytest

from bellopt.cli import main


@pytest.fixture
def run_cli(capsys):
    """Run ``bellopt ARGV...`` in-process; return ``(exit_code, stdout, stderr)``."""

    def run(*argv):
        code = main([str(a) for a in argv])
        out, err = capsys.readouterr()
        return code, out, err

    return run
