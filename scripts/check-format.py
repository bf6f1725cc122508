#!/usr/bin/env python3
"""Checks that every C++ file git tracks is formatted as .clang-format says.

Runs Debian's clang-format (`clang-format --dry-run --Werror`) over every
tracked and untracked-but-not-ignored .h and .cc file. Exit 0 when all are
formatted; else 1, naming each file that differs and how to fix it:
`clang-format -i FILE`.
"""
import pathlib
import shutil
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parents[1]


def main():
    tool = shutil.which("clang-format")
    if tool is None:
        print("check-format: clang-format is not installed (scripts/install-deps.sh installs it)")
        return 1
    out = subprocess.check_output(
        ["git", "ls-files", "--cached", "--others", "--exclude-standard", "-z", "*.h", "*.cc"],
        cwd=ROOT)
    files = [f for f in out.decode().split("\0") if f and (ROOT / f).is_file()]
    differ = []
    for i in range(0, len(files), 50):
        batch = files[i:i + 50]
        r = subprocess.run([tool, "--dry-run", "--Werror", *batch], cwd=ROOT,
                           capture_output=True, text=True)
        if r.returncode != 0:
            for f in batch:
                one = subprocess.run([tool, "--dry-run", "--Werror", f], cwd=ROOT,
                                     capture_output=True, text=True)
                if one.returncode != 0:
                    differ.append(f)
    for f in differ:
        print(f"{f}: not formatted (clang-format -i {f})")
    if differ:
        print(f"check-format: {len(differ)} of {len(files)} files differ from .clang-format")
        return 1
    print(f"check-format: {len(files)} files formatted")
    return 0


if __name__ == "__main__":
    sys.exit(main())
