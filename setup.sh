#!/usr/bin/env bash
# Installs everything mepack needs on Debian 12: compilers and libraries from Debian's
# packages, the JavaScript side from npm with the lockfile. Safe to run again.
set -euo pipefail
cd "$(dirname "$0")"

sudo_cmd=""
[ "$(id -u)" -eq 0 ] || sudo_cmd="sudo"

packages=(
  cmake g++ make pkg-config ccache time
  libtinygltf-dev nlohmann-json3-dev
  libdraco-dev draco
  libmeshoptimizer-dev gltfpack
  libeigen3-dev zlib1g-dev liblzma-dev libgtest-dev libzopfli-dev
  libifcplusplus-dev libboost-dev libtcmalloc-minimal4
  chromium
  clang libclang-rt-14-dev
  # WebAssembly decoder (formats/wasm): clang --target=wasm32-wasi with wasm-ld, wasi-libc and libc++.
  lld-14 wasi-libc libc++-14-dev-wasm32 libc++abi-14-dev-wasm32 libclang-rt-14-dev-wasm32
)
# Node.js may come from another Debian source that bundles npm; only add what is absent.
command -v node >/dev/null 2>&1 || packages+=(nodejs)
command -v npm >/dev/null 2>&1 || packages+=(npm)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${missing[*]}" >&2
  $sudo_cmd apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo_cmd apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

# JavaScript tools (gltf-validator, three, glTF-Transform, web-ifc, playwright-core), pinned by the lockfile.
if [ ! -d node_modules ] || [ package-lock.json -nt node_modules/.package-lock.json ]; then
  echo "setup: npm ci" >&2
  npm ci --no-audit --no-fund --loglevel=error
fi
echo "setup: ok" >&2
