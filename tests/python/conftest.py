"""Shared helpers of the Python package's tests: the project's paths and the CLI."""

import json
import math
import os
import struct
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
CLI = Path(os.environ.get("WALKCYCLE_CLI", ROOT / "target" / "release" / "walkcycle"))


def cli(*args, check=True):
    """Run the CLI from the project root; (exit code, stdout, stderr)."""
    p = subprocess.run([str(CLI), *map(str, args)], cwd=ROOT, capture_output=True, text=True)
    if check and p.returncode != 0:
        raise AssertionError(f"walkcycle {' '.join(map(str, args))}: {p.stderr}")
    return p.returncode, p.stdout, p.stderr


def cli_json(*args):
    return json.loads(cli(*args)[1])


def assert_same_document(a, b, where="$"):
    """Equal field by field, every float bit for bit (0.0 and -0.0 differ)."""
    assert type(a) is type(b), f"{where}: {type(a).__name__} vs {type(b).__name__}"
    if isinstance(a, dict):
        assert sorted(a) == sorted(b), f"{where}: keys {sorted(a)} vs {sorted(b)}"
        for k in a:
            assert_same_document(a[k], b[k], f"{where}.{k}")
    elif isinstance(a, list):
        assert len(a) == len(b), f"{where}: {len(a)} vs {len(b)} items"
        for i, (x, y) in enumerate(zip(a, b)):
            assert_same_document(x, y, f"{where}[{i}]")
    elif isinstance(a, float):
        assert not math.isnan(a), f"{where}: NaN in a result"
        assert struct.pack("<d", a) == struct.pack("<d", b), f"{where}: {a!r} vs {b!r}"
    else:
        assert a == b, f"{where}: {a!r} vs {b!r}"


@pytest.fixture(autouse=True)
def _in_root(monkeypatch):
    # The documents name the data by the path given: give the same relative paths.
    monkeypatch.chdir(ROOT)
