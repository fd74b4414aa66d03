#!/usr/bin/env python3
"""The include layering of docs/design.md, checked on every source file.

    core <- integrators <- problems <- backends <- control <- apps
    sim beside control, below it: sim may use core, integrators, problems.

A folder includes only itself and the folders it may use (`#include "<folder>/..."`).
Benchmarks and fuzz targets sit beside apps and may use every library but apps; the
Python module (python/) sits above apps and may use everything.
Exit 0 when every include is allowed; 1 with one line per violation.

`--core-group-names` checks instead that core/ knows no model's state group: no
string literal in core/ is exactly one of the free-flyer's group names p, v, q, w
(comments are not code; the input "u" is core's own).  Model-specific builders
live with their model (problems/freeflyer/costs.hpp).
`--self-test` checks that both checkers catch a violation and accept a clean tree.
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
    "python": set(LIBRARIES) | {"apps", "python"},
}
INCLUDE = re.compile(r'^\s*#\s*include\s+"([a-z_]+)/')
MODEL_GROUP_NAMES = {"p", "v", "q", "w"}
IDENTIFIER = re.compile(r"[A-Za-z0-9_.]")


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


def string_literals(text: str):
    """(line, contents) of every string literal in C++ source, escapes left as
    written; skips comments and character literals, knows raw strings and digit
    separators (1'000)."""
    out = []
    i, line, n = 0, 1, len(text)
    while i < n:
        c = text[i]
        if c == "\n":
            line += 1
            i += 1
        elif text.startswith("//", i):
            i = text.find("\n", i)
            i = n if i < 0 else i
        elif text.startswith("/*", i):
            end = text.find("*/", i + 2)
            end = n if end < 0 else end + 2
            line += text.count("\n", i, end)
            i = end
        elif c == "'":
            start = i
            while start > 0 and IDENTIFIER.match(text[start - 1]):
                start -= 1
            if start < i and text[start].isdigit():  # a digit separator
                i += 1
                continue
            i += 1
            while i < n and text[i] != "'":
                i += 2 if text[i] == "\\" else 1
            i += 1
        elif c == '"':
            prefix = re.search(r"(?:u8|[uUL])?R$", text[max(0, i - 3):i])
            if prefix and (i - len(prefix.group(0)) == 0 or not IDENTIFIER.match(text[i - len(prefix.group(0)) - 1])):
                open_paren = text.find("(", i)
                delimiter = ")" + text[i + 1:open_paren] + '"'
                end = text.find(delimiter, open_paren)
                end = n if end < 0 else end
                out.append((line, text[open_paren + 1:end]))
                line += text.count("\n", i, end)
                i = end + len(delimiter)
                continue
            j = i + 1
            while j < n and text[j] not in '"\n':
                j += 2 if text[j] == "\\" else 1
            out.append((line, text[i + 1:j]))
            i = j + 1
        else:
            i += 1
    return out


def core_group_names(root: pathlib.Path):
    out = []
    for path in sorted((root / "core").rglob("*")):
        if path.suffix not in {".hpp", ".cpp", ".h"}:
            continue
        for n, literal in string_literals(path.read_text(errors="replace")):
            if literal in MODEL_GROUP_NAMES:
                out.append(f'{path.relative_to(root)}:{n}: core/ names the model state group "{literal}"')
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
        (root / "core").mkdir()
        (root / "core" / "ok.cpp").write_text(
            '// A group ("p", "q") in a comment.\n/* "v" */ int a = 1\'000\'000;\n'
            'const char* s = "initial_state.q"; char c = \'"\'; auto t = "\\"w\\"";\n'
            'auto r = R"x(")x"; auto g = group("u");\n')
        if core_group_names(root):
            print("self-test: core literals that name no group were rejected:", core_group_names(root))
            return 1
        (root / "core" / "bad.cpp").write_text('int x = 1\'0;\nauto s = {{"u", 1.0},\n {"q", 2.0}};\n')
        found = core_group_names(root)
        if len(found) != 1 or "core/bad.cpp:3" not in found[0] or '"q"' not in found[0]:
            print("self-test: the group literal in core/ was not caught:", found)
            return 1
    print("self-test: ok")
    return 0


def main() -> int:
    if "--self-test" in sys.argv:
        return self_test()
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    root = pathlib.Path(args[0] if args else pathlib.Path(__file__).resolve().parent.parent)
    groups = "--core-group-names" in sys.argv
    found = core_group_names(root) if groups else violations(root)
    for v in found:
        print(v)
    print(f"{'core group names' if groups else 'layering'}: {len(found)} violation(s)")
    return 1 if found else 0


if __name__ == "__main__":
    sys.exit(main())
