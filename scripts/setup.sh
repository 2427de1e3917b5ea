#!/usr/bin/env bash
# Installs everything lutao needs on a fresh Debian 12 machine (Python 3.11, Rust, apt assumed).
# Idempotent: each step checks first, so a second run takes a few seconds.
set -euo pipefail
cd "$(dirname "$0")/.."

NAGA_VERSION=30.0.1
APT_PACKAGES=(glslang-tools spirv-cross libegl1 libegl-mesa0 libgl1-mesa-dri libgles2
              mesa-vulkan-drivers libvulkan1 chromium)

missing=()
for p in "${APT_PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: apt-get install ${missing[*]}"
  SUDO=""; [ "$(id -u)" -eq 0 ] || SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

# naga-cli goes into lutao's folder of the user's cache, where an installed lutao looks too (harness/assets.py).
TOOLS_ROOT="${XDG_CACHE_HOME:-$HOME/.cache}/lutao/tools"
if ! { [ -x "$TOOLS_ROOT/bin/naga" ] && [ "$("$TOOLS_ROOT/bin/naga" --version 2>/dev/null)" = "$NAGA_VERSION" ]; }; then
  echo "setup: cargo install naga-cli $NAGA_VERSION into $TOOLS_ROOT (about a minute)"
  cargo install naga-cli --version "$NAGA_VERSION" --locked --root "$TOOLS_ROOT" --quiet
fi

if [ ! -x .venv/bin/python ]; then
  echo "setup: python3.11 -m venv .venv"
  python3.11 -m venv .venv 2>/dev/null || python3 -m venv .venv
fi
stamp=.venv/.lutao-installed
if [ ! -f "$stamp" ] || [ pyproject.toml -nt "$stamp" ] || [ lutgen/pyproject.toml -nt "$stamp" ]; then
  # lutgen is a distribution of its own (lutgen/pyproject.toml) that lutao depends on.
  echo "setup: pip install -e ./lutgen[io] -e .[test,dawn]"
  .venv/bin/python -m pip install -q -e "./lutgen[io]" -e ".[test,dawn]"
  touch "$stamp"
fi

# The engine versions the bundles are tested with (three.js, Babylon.js), pinned by the committed lock.
if ! command -v npm >/dev/null; then
  echo "setup: apt-get install nodejs npm"
  SUDO=""; [ "$(id -u)" -eq 0 ] || SUDO="sudo"
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends nodejs npm
fi
# Installed into lutao's cache from the lock the wheel ships (harness/npm.py), as on a user's first use.
.venv/bin/python -c "from harness import npm; print('setup: npm packages in', npm.node_modules())" | grep -v "^$" || {
  echo "setup: npm ci of harness/export/package-lock.json failed"; exit 1; }

# Mesa's compilers for the paper's two GPUs (`lutao cost`): built once per machine into a cache outside
# the clone. Without them everything else works; `lutao cost` and its tests say what is missing.
if ! bash scripts/mesa_tools/build.sh --locate >/dev/null; then
  echo "setup: building lima_compiler and ir3_compiler from Debian's mesa source (once per machine, about 7 min on 2 cores)"
  bash scripts/mesa_tools/build.sh >/dev/null || echo "setup: the Mesa tools did not build; \`lutao cost\` will say so"
fi
