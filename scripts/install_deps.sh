#!/usr/bin/env bash
# Installs the Debian packages ocplab needs, only when one is missing.
set -euo pipefail
packages=(
  build-essential cmake ccache pkg-config
  coinor-libipopt-dev libnlopt-cxx-dev libsundials-dev libeigen3-dev libsuitesparse-dev
  libbenchmark-dev libgtest-dev libgmock-dev libyaml-cpp-dev nlohmann-json3-dev libcli11-dev
  python3-matplotlib python3-numpy
  pybind11-dev python3-dev python3-pytest  # the Python module (python/) and its tests
  clang libclang-rt-14-dev  # scripts/fuzz.sh: libFuzzer, ASan and UBSan runtimes for clang
)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install_deps: all ${#packages[@]} packages present"
  exit 0
fi
echo "install_deps: installing ${missing[*]}"
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
$SUDO apt-get update -qq
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
