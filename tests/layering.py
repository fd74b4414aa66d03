#!/usr/bin/env python3
"""The include layering of docs/design.md, checked on every source file.

    core <- integrators <- problems <- backends <- control <- apps
    sim beside control, below it: sim may use core, integrators, problems.

A folder includes only itself and the folders it may use (`#include "<folder>/..."`).
Benchmarks and fuzz targets sit beside apps and may use every library but apps.
Exit 0 when every include is allowed; 1 with one line per violation.
`--self-test` checks that the checker catches a violation and accepts a clean tree.
"""
import pathlib
import re
import sys
import tempfile

LIBRARIES = ["core", "integrators", "problems", "backends", "sim", "control"]
ALLOWED = {
    "core": {"core"},
    "integrators": {"core", "integrators"},
    "problems": {"core", "integrators", "problems"},
    "backends": {"core", "integrators", "problems", "backends"},
    "sim": {"core", "integrators", "problems", "sim"},
    "control": {"core", "integrators", "problems", "backends", "sim", "control"},
    "apps": set(LIBRARIES) | {"apps"},
    "benchmarks": set(LIBRARIES) | {"benchmarks"},
    "fuzz": set(LIBRARIES) | {"fuzz"},
}
INCLUDE = re.compile(r'^\s*#\s*include\s+"([a-z_]+)/')


def violations(root: pathlib.Path):
    out = []
    for folder, allowed in ALLOWED.items():
        for path in sorted((root / folder).rglob("*")):
            if path.suffix not in {".hpp", ".cpp", ".h", ".in"}:
                continue
            for n, line in enumerate(path.read_text(errors="replace").splitlines(), 1):
                m = INCLUDE.match(line)
                if m and m.group(1) in ALLOWED and m.group(1) not in allowed:
                    out.append(f"{path.relative_to(root)}:{n}: {folder}/ may not include {m.group(1)}/ ({line.strip()})")
    return out


def self_test() -> int:
    with tempfile.TemporaryDirectory() as d:
        root = pathlib.Path(d)
        (root / "backends").mkdir()
        (root / "control").mkdir()
        (root / "control" / "ok.hpp").write_text('#include "backends/solver.hpp"\n#include "sim/system.hpp"\n')
        if violations(root):
            print("self-test: a clean tree was rejected")
            return 1
        (root / "backends" / "bad.cpp").write_text('#include "core/x.hpp"\n  #include "control/mpc_controller.hpp"\n')
        found = violations(root)
        if len(found) != 1 or "backends/bad.cpp:2" not in found[0]:
            print("self-test: the upward include was not caught:", found)
            return 1
    print("self-test: ok")
    return 0


def main() -> int:
    if "--self-test" in sys.argv:
        return self_test()
    root = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else pathlib.Path(__file__).resolve().parent.parent)
    found = violations(root)
    for v in found:
        print(v)
    print(f"layering: {len(found)} violation(s)")
    return 1 if found else 0


if __name__ == "__main__":
    sys.exit(main())
