#!/usr/bin/env bash
# Renders a recording with the real Rerun viewer, headless (Mesa's software Vulkan):
#   tools/screenshot.sh RUN.rrd OUT.png [1280x720]
# Needs: mesa-vulkan-drivers + libvulkan1 (apt; .ci/run installs them) and the pinned
# rerun-sdk in ~/.cache/vvl-py (or $VVL_PYTHON's directory). The PNG is twice the window
# size (the viewer renders at a pixel ratio of 2).
set -euo pipefail
rrd="$1"; out="$2"; size="${3:-1280x720}"
bin="$(dirname "${VVL_PYTHON:-$HOME/.cache/vvl-py/bin/python}")"
export CI=1 RERUN_ANALYTICS=off RUST_LOG=error
export XDG_RUNTIME_DIR="${XDG_RUNTIME_DIR:-$(mktemp -d)}"
chmod 700 "$XDG_RUNTIME_DIR"
# --bind 127.0.0.1 --port auto: the viewer starts a gRPC server even for a file.
timeout 120 "$bin/rerun" "$rrd" --headless --bind 127.0.0.1 --port auto --renderer vulkan \
  --window-size "$size" --screenshot-to "$out"
