#!/bin/sh
# An example of ci/lutao-setup.sh for the templates beside it, on Debian 12 (the templates' image):
# the tools no wheel can carry, then lutao's two wheels (built once with `make wheels` in a lutao
# clone and kept where your CI can fetch them; here: ci/wheels/ in your repository).
set -eu
apt-get update -qq
apt-get install -y -qq --no-install-recommends python3.11 python3.11-venv glslang-tools spirv-cross \
  libegl1 libegl-mesa0 libgl1-mesa-dri mesa-vulkan-drivers libvulkan1 cargo
cargo install naga-cli --version 30.0.1 --locked --root "${XDG_CACHE_HOME:-$HOME/.cache}/lutao/tools"
python3.11 -m venv /opt/lutao
/opt/lutao/bin/pip install -q ci/wheels/lutgen-*.whl ci/wheels/lutao-*.whl
ln -sf /opt/lutao/bin/lutao /usr/local/bin/lutao
lutao doctor || true   # names anything missing (Chromium is only for the browser runtimes), with its install command
