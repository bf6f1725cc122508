"""What the Python tests share: where the repository, the `horde` binary and
the shared reference files are, and a helper to run the binary.

ctest sets PYTHONPATH to the build's python/ folder and HORDE_BINARY to the
built `horde`; run by hand:

    PYTHONPATH=build/python HORDE_BINARY=build/horde /usr/bin/python3 -m pytest tests/python -q
"""
import json
import os
import pathlib
import subprocess

import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]


def horde_binary():
    """The `horde` binary, or None when it is not built."""
    path = pathlib.Path(os.environ.get("HORDE_BINARY", REPO / "build" / "horde"))
    return path if path.exists() else None


def shared_path(relative):
    """A file under ../shared (HORDE_SHARED_DIR overrides), as the C++ tests find it."""
    base = pathlib.Path(os.environ.get("HORDE_SHARED_DIR", REPO.parent / "shared"))
    return base / relative


@pytest.fixture
def cli():
    """Runs `horde ARGS...`; returns (exit code, stdout, stderr). Skips without the binary."""
    binary = horde_binary()
    if binary is None:
        pytest.skip("the horde binary is not built (set HORDE_BINARY)")

    def run(*args, stdin=None):
        p = subprocess.run([str(binary), *map(str, args)], input=stdin, capture_output=True,
                           text=True, timeout=120)
        return p.returncode, p.stdout, p.stderr

    return run


def write_jsonl(path, lines):
    path.write_text("".join(json.dumps(line) + "\n" for line in lines))
    return path
