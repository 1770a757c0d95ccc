#!/usr/bin/env bash
# Every test: unit, compiler (snapshots, diagnostics, fuzz) and GPU tests on
# the Vulkan adapter (lavapipe without a GPU), and the browser playground in
# headless chromium, and the Bevy plugin. Unreviewed snapshot changes fail.
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/setup.sh

export INSTA_UPDATE=no
# Each step says how long it took (stderr).
step() {
    local start=$SECONDS
    "$@"
    echo "test: $((SECONDS - start)) s: $*" >&2
}
step cargo test --all-targets
# The playground's Rust side, natively (its pure parts).
step cargo test --quiet -p snowdrift-web
step cargo run --quiet --example headless >/dev/null
# The embedding example in a virtual display (tests/view_window.rs runs
# `snowdrift view --frames --screenshot` the same way).
step xvfb-run -a cargo run --quiet --example embed_winit -- --frames 10 >/dev/null
# The browser playground in a real browser.
step ./scripts/test-browser.sh
# The Bevy plugin, with a toolchain new enough for Bevy 0.20.
step ./scripts/test-bevy.sh
echo "all tests passed"
