#!/usr/bin/env bash
# Shared set-up for scripts/demo.sh and scripts/test.sh: a Vulkan driver
# (Mesa's lavapipe runs Vulkan on the CPU when there is no GPU) and Rust.
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/apt.sh"

need_vulkan() {
    # lavapipe's ICD file, or any Vulkan ICD at all.
    ! ls /usr/share/vulkan/icd.d/*.json >/dev/null 2>&1
}

if need_vulkan; then
    apt_install "Vulkan on the CPU via lavapipe, or install a GPU driver" mesa-vulkan-drivers
fi

# `snowdrift view` is tested in a virtual X server (tests/view_window.rs).
if ! command -v xvfb-run >/dev/null 2>&1; then
    apt_install "a virtual display for the window and browser tests" xvfb xauth
fi

if ! command -v cargo >/dev/null 2>&1; then
    echo "setup: cargo not found; install Rust 1.88 or newer (Cargo.toml rust-version) from https://rustup.rs" >&2
    exit 1
fi

# Mesa's window-system code complains without a runtime directory.
if [ -z "${XDG_RUNTIME_DIR:-}" ]; then
    export XDG_RUNTIME_DIR="${TMPDIR:-/tmp}/snowdrift-xdg-$(id -u)"
    mkdir -p "$XDG_RUNTIME_DIR" && chmod 700 "$XDG_RUNTIME_DIR"
fi
