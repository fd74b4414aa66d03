#!/usr/bin/env bash
# Installs the build into a temporary prefix, builds tests/install/consumer (a project
# outside the tree) against the installed CMake package and runs it; then runs the
# installed `ocplab` on the installed data files only (OCPLAB_DATA_DIR), and imports the
# installed Python module when it was built.  Usage: test_install.sh BUILD_DIR [PYTHON]
set -euo pipefail
build="$1"
python="${2:-}"
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
tmp="$(mktemp -d "${TMPDIR:-/tmp}/ocplab_install.XXXXXX")"
trap 'rm -rf "$tmp"' EXIT
prefix="$tmp/prefix"
cmake --install "$build" --prefix "$prefix" >"$tmp/install.log"
for f in bin/ocplab lib/libocplab_core.a lib/cmake/ocplab/ocplabConfig.cmake include/ocplab/core/ocp.hpp \
         share/ocplab/problems/freeflyer/scenarios/step.yaml share/ocplab/problems/models/scenarios/planar_slalom.yaml \
         share/ocplab/reports/ocplab_report.py; do
  [ -e "$prefix/$f" ] || { echo "test_install: $f not installed" >&2; exit 1; }
done
# The consumer is configured without the source tree's include path: only the package's.
cmake -S "$here/consumer" -B "$tmp/consumer" -DCMAKE_PREFIX_PATH="$prefix" -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$tmp/consumer" -j 2 >/dev/null
OCPLAB_DATA_DIR="$prefix/share/ocplab" "$tmp/consumer/consumer"
# The installed tool with the installed data: a shipped scenario by name.
OCPLAB_DATA_DIR="$prefix/share/ocplab" "$prefix/bin/ocplab" model step --json >"$tmp/model.json"
grep -q '"mass"' "$tmp/model.json" || { echo "test_install: ocplab model printed no mass" >&2; exit 1; }
if [ -n "$python" ]; then
  site="$(find "$prefix" -name 'ocplab' -type d -path '*-packages/ocplab' | head -1)"
  [ -n "$site" ] || { echo "test_install: the Python package was not installed" >&2; exit 1; }
  (cd "$tmp" && OCPLAB_DATA_DIR="$prefix/share/ocplab" PYTHONPATH="$(dirname "$site")" "$python" -c \
    'import ocplab, sys; s = ocplab.Scenario.load("step"); print("python:", ocplab.__file__, s["horizon.knots"]); sys.exit(0 if s["horizon.knots"] == 1001 else 1)')
fi
echo "test_install: ok"
