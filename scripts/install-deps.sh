#!/usr/bin/env bash
# Installs every Debian package unscene needs. Idempotent and non-interactive: when all
# packages are already present it only checks and returns. Run as root (or with sudo).
# `install-deps.sh fuzz` adds clang and libFuzzer for `make fuzz` (tests/fuzz).
set -euo pipefail

fuzz=0
case "${1:-}" in
  "") ;;
  fuzz) fuzz=1 ;;
  *) echo "install-deps: usage: install-deps.sh [fuzz]" >&2; exit 2 ;;
esac

packages=(
  build-essential cmake pkg-config git clang-format
  libeigen3-dev
  libembree-dev
  libopencv-dev
  libosmesa6-dev
  libavcodec-dev libavformat-dev libavutil-dev libswscale-dev libx264-dev
  librecast-dev
  libtorch-dev libgloo-dev libopenblas0-serial
  nlohmann-json3-dev
  libcli11-dev
  libspdlog-dev
  zlib1g-dev
  libcpp-httplib-dev
  libtinygltf-dev libstb-dev
  libgtest-dev libgmock-dev
  libbenchmark-dev
  libcairo2-dev
  fonts-dejavu-core
  ffmpeg
  chromium
  libopenmpi-dev openmpi-bin
  python3 python3-dev python3-numpy python3-torch pybind11-dev
)
if [ "$fuzz" -eq 1 ]; then
  packages+=(clang libfuzzer-14-dev)
fi

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
# Node.js and npm for the browser test; a machine may already have them from elsewhere.
command -v node > /dev/null || missing+=(nodejs)
command -v npm > /dev/null || missing+=(npm)

if [ ${#missing[@]} -gt 0 ]; then
  sudo_cmd=()
  if [ "$(id -u)" -ne 0 ]; then
    sudo_cmd=(sudo)
  fi
  echo "install-deps: installing ${missing[*]}" >&2
  export DEBIAN_FRONTEND=noninteractive
  "${sudo_cmd[@]}" apt-get update -qq
  "${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

# playwright-core for the browser test, at the version the committed lockfile pins.
e2e="$(cd "$(dirname "$0")/.." && pwd)/tests/e2e"
if [ ! -d "$e2e/node_modules/playwright-core" ]; then
  echo "install-deps: npm ci in tests/e2e" >&2
  (cd "$e2e" && npm ci --no-audit --no-fund --loglevel=error)
fi
