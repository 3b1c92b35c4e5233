"""The package, tests, benchmarks and examples are ruff-clean (rules in pyproject.toml)."""
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def test_ruff_clean():
    ruff = shutil.which("ruff") or str(Path(sys.executable).with_name("ruff"))
    if not Path(ruff).exists():
        pytest.skip("ruff is not installed (pip install '.[test]' installs it)")
    targets = [str(ROOT / d) for d in ("bellopt", "tests", "benchmarks", "examples")
               if (ROOT / d).exists()]
    out = subprocess.run([ruff, "check", "--no-cache", *targets], capture_output=True, text=True)
    assert out.returncode == 0, out.stdout + out.stderr
