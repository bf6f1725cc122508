#!/usr/bin/env bash
# Installs every Debian package horde needs to build, test and run.
# Idempotent: packages already present are skipped by apt, so it is safe to rerun.
set -euo pipefail

packages=(
  build-essential g++ cmake ninja-build pkg-config clang-format git
  libtomlplusplus-dev nlohmann-json3-dev libcli11-dev libmuparser-dev libeigen3-dev
  libfmt-dev libspdlog-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  libmujoco-dev libqhull-dev libgl-dev libopengl-dev
  pybind11-dev python3-dev python3-numpy python3-matplotlib python3-pytest
  python3-venv python3-pip python3-setuptools jupyter-nbconvert python3-ipykernel
  python3-rosbag python3-std-msgs python3-geometry-msgs
  libopenmpi-dev openmpi-bin libcpp-httplib-dev
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi

SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
echo "install-deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
