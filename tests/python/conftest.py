"""What the Python tests share: where the repository, the `horde` binary and
the reference data (tests/data/) are, and a fixture that runs the binary.

ctest sets PYTHONPATH to the build's python/ folder and HORDE_BINARY to the
built `horde`; run by hand:

    PYTHONPATH=build/python HORDE_BINARY=build/horde /usr/bin/python3 -m pytest tests/python -q
"""
import json
import os
import pathlib
import subprocess
import sys

import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]


def horde_binary():
    """The `horde` binary, or None when it is not built."""
    path = pathlib.Path(os.environ.get("HORDE_BINARY", REPO / "build" / "horde"))
    return path if path.exists() else None


def reference_data_path(relative):
    """A file of tests/data/ (its README.md says where each came from)."""
    return REPO / "tests" / "data" / relative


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


def run_python(code, timeout=120):
    """Runs `code` in a fresh interpreter (the one running the tests, with this
    environment): for what may crash the process, so that a crash fails one
    test instead of ending the run. Returns the CompletedProcess (text)."""
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=timeout, env=dict(os.environ))


# The body of the thread tests: calls each of `calls` (source text of calls on
# `obj`) in a loop, one thread each, for SECONDS; prints what was raised as
# JSON: {"busy": n, "other": ["TypeName: message", ...]}.
HAMMER = """
import json, threading, time
busy, other = [], []
stop = time.monotonic() + SECONDS
# On a loaded machine the threads may not overlap in SECONDS: go on (up to
# 30 s) until one of them has been refused, so that the test cannot flake.
give_up = time.monotonic() + 30.0
def run(call):
    while time.monotonic() < stop or (not busy and time.monotonic() < give_up):
        try:
            call()
        except RuntimeError as e:
            (busy if "in use by another thread" in str(e) else other).append(str(e))
        except Exception as e:
            other.append(f"{type(e).__name__}: {e}")
threads = [threading.Thread(target=run, args=(c,)) for c in CALLS]
for t in threads:
    t.start()
for t in threads:
    t.join()
print(json.dumps({"busy": len(busy), "other": other[:5]}))
"""
