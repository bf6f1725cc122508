#!/usr/bin/env python3
"""Checks that the repository stands alone and speaks of the project alone.

Over every file git tracks (and untracked files git does not ignore):

1. No path that leads outside the repository: a relative path whose `../`
   climbs above the repository root from the file's folder (or, in CMake, from
   the project's root), and no absolute path into a developer's checkout.
   A user clones the repository with nothing beside it.
2. No word of how the project was made: issue numbers, sessions, leads,
   reviewers, helpers' measurements, or the file names of source documents.
   Papers are cited by authors, year, section and equation; the learner
   contract is docs/learners.md.

Exit 0 when clean; else 1, with file:line: what was found.
"""
import os
import pathlib
import re
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parents[1]

# Binary and data files whose bytes are not prose or code.
SKIP_SUFFIXES = {".png", ".jpg", ".jpeg", ".gif", ".ico", ".pdf", ".ckpt", ".bin", ".npz"}
SKIP_FILES = {"tests/data/tiles3_reference.json"}
# This file names the patterns it forbids.
SELF = "scripts/check-repository.py"

FORBIDDEN = [
    (re.compile(r"\bissues?\s*#?\s*\d+", re.I), "an issue number"),
    (re.compile(r"\bthe issue(?:'s)?\b", re.I), "\"the issue\""),
    (re.compile(r"\bthe lead\b|\blead's\b", re.I), "a lead"),
    (re.compile(r"\b(?:this|earlier|previous|next|later|a new) session\b", re.I),
     "a working session"),
    (re.compile(r"\breviewer'?s?\b|\bindependent review\b", re.I), "a reviewer"),
    (re.compile(r"\bhelper's\b|\(helpers?\)", re.I), "a helper"),
    (re.compile(r"\bseeds?\s+0\d\d\b", re.I), "a source document's file name"),
    (re.compile(r"\b00[0-4]_[0-9a-f]{16}\b"), "a source document's file name"),
    (re.compile(r"ALGORITHMS\.md"), "a reference file outside the repository"),
    (re.compile(r"\.\./shared\b|/work/main\b|/work/shared\b"), "a path outside the repository"),
]

RELATIVE = re.compile(r"(?<![\w.\-/])((?:\.\./)+)[\w\-]")


def tracked_files():
    out = subprocess.check_output(
        ["git", "ls-files", "--cached", "--others", "--exclude-standard", "-z"], cwd=ROOT)
    return [f for f in out.decode().split("\0") if f]


def escapes(file, match):
    """Whether the relative path `match` leads above the repository root."""
    base = ROOT if file.endswith(("CMakeLists.txt", ".cmake")) else (ROOT / file).parent
    target = os.path.normpath(os.path.join(base, match))
    return not (target == str(ROOT) or target.startswith(str(ROOT) + os.sep))


def main():
    problems = []
    files = tracked_files()
    for f in files:
        path = ROOT / f
        if f in SKIP_FILES or f == SELF or path.suffix.lower() in SKIP_SUFFIXES:
            continue
        if not path.is_file():
            continue
        try:
            text = path.read_text()
        except UnicodeDecodeError:
            continue
        for n, line in enumerate(text.splitlines(), 1):
            for pattern, what in FORBIDDEN:
                m = pattern.search(line)
                if m:
                    problems.append(f"{f}:{n}: {what}: \"{m.group(0)}\"")
            for m in RELATIVE.finditer(line):
                if escapes(f, m.group(1)):
                    problems.append(f"{f}:{n}: a path outside the repository: "
                                    f"\"{line.strip()[:80]}\"")
    for p in problems:
        print(p)
    if problems:
        print(f"check-repository: {len(problems)} problem(s) in {len(files)} files")
        return 1
    print(f"check-repository: {len(files)} files stand alone and speak of the project alone")
    return 0


if __name__ == "__main__":
    sys.exit(main())
