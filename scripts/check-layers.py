#!/usr/bin/env python3
"""Checks every #include of the project against its layers.

The layers and what each may use are declared once, in CMakeLists.txt: a
`horde_layer(NAME DEPS a b ...)` line per library and a
`horde_layer_tests(DIR LAYER...)` line per test binary. A file of layer L
(include/horde/L/, src/L/, tests/L/) may include the headers of L and of the
layers L declares; bench/ is the benchmark library's, src/cli/ and src/python/
may use every layer. The linker catches a call upward; this catches what it
cannot see: an upward include of a header-only template or inline function.

Exit 0 when every include is allowed; else 1, with one line per offending
include: file:line: what it includes, and what its layer may use.
"""
import pathlib
import re
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parents[1]


def declared_layers(cmake_text):
    """{layer: set of layers it may use, itself included}."""
    layers = {}
    for m in re.finditer(r"^horde_layer\((\w+)([^)]*)\)", cmake_text, re.M):
        name, rest = m.group(1), m.group(2)
        words = rest.split()
        deps = set()
        if "DEPS" in words:
            i = words.index("DEPS") + 1
            while i < len(words) and words[i] != "LIBS":
                deps.add(words[i])
                i += 1
        layers[name] = deps | {name}
    return layers


def declared_tests(cmake_text):
    """{test folder: set of layers its test binary links}."""
    tests = {}
    for m in re.finditer(r"^\s*horde_layer_tests\((\w+)([^)]*)\)", cmake_text, re.M):
        tests[m.group(1)] = set(m.group(2).split())
    return tests


def closure(layers, names):
    out = set()
    pending = list(names)
    while pending:
        n = pending.pop()
        if n in out:
            continue
        out.add(n)
        pending.extend(layers.get(n, ()))
    return out


def layer_of_include(path):
    """The layer an #include "..." names, or None for a non-project header."""
    parts = path.split("/")
    if parts[0] == "horde" and len(parts) > 2:
        return parts[1]
    if parts[0] == "bench":
        return "benchlib"
    if parts[0] in ("support",):
        return "support"
    if len(parts) > 1:
        return parts[0]
    return None


def main():
    cmake = (ROOT / "CMakeLists.txt").read_text()
    layers = declared_layers(cmake)
    tests = declared_tests(cmake)
    if not layers:
        print("check-layers: no horde_layer() lines in CMakeLists.txt")
        return 1
    # The benchmark library: what CMakeLists.txt links it to.
    m = re.search(r"target_link_libraries\(horde_benchlib([^)]*)\)", cmake)
    bench = {w[len("horde_"):] for w in m.group(1).split() if w.startswith("horde_")}
    layers["benchlib"] = bench | {"benchlib"}
    files = subprocess.check_output(["git", "ls-files", "include", "src", "tests", "bench"],
                                    cwd=ROOT, text=True).split()
    problems = []
    for f in files:
        if not f.endswith((".h", ".cc")) or not (ROOT / f).exists():
            continue  # not C++, or deleted in the working tree
        parts = f.split("/")
        if parts[0] == "include":
            owner = parts[2]
            allowed = closure(layers, layers.get(owner, {owner}))
        elif parts[0] == "src":
            owner = parts[1]
            if owner in ("cli", "python"):
                continue  # the top: may use every layer
            allowed = closure(layers, layers.get(owner, {owner}))
        elif parts[0] == "bench":
            owner = "benchlib"
            allowed = closure(layers, layers["benchlib"])
        elif parts[0] == "tests":
            owner = parts[1]
            if owner in ("support", "layering"):
                continue
            linked = tests.get(owner)
            if linked is None:
                problems.append(f"{f}: tests/{owner}/ has no horde_layer_tests() line")
                continue
            allowed = closure(layers, linked) | {"support", owner}
        else:
            continue
        if owner not in layers and parts[0] != "tests":
            problems.append(f"{f}: folder {owner} is not a layer of CMakeLists.txt")
            continue
        for n, line in enumerate((ROOT / f).read_text().splitlines(), 1):
            im = re.match(r'\s*#\s*include\s+"([^"]+)"', line)
            if not im:
                continue
            target = layer_of_include(im.group(1))
            if target is None or target in allowed:
                continue
            if parts[0] == "tests" and target == owner:
                continue
            problems.append(f"{f}:{n}: includes {im.group(1)} (layer {target}); "
                            f"{owner} may use {', '.join(sorted(allowed))}")
    for p in problems:
        print(p)
    if problems:
        print(f"check-layers: {len(problems)} include(s) against the layers")
        return 1
    print(f"check-layers: {len(files)} files, every include within its layer")
    return 0


if __name__ == "__main__":
    sys.exit(main())
