#!/usr/bin/env bash
# Shared set-up for scripts/demo.sh and scripts/test.sh: a Vulkan driver
# (Mesa's lavapipe runs Vulkan on the CPU when there is no GPU) and Rust.
set -euo pipefail

need_vulkan() {
    # lavapipe's ICD file, or any Vulkan ICD at all.
    ! ls /usr/share/vulkan/icd.d/*.json >/dev/null 2>&1
}

if need_vulkan; then
    if command -v apt-get >/dev/null 2>&1; then
        echo "setup: installing mesa-vulkan-drivers (Vulkan on the CPU via lavapipe)" >&2
        if [ "$(id -u)" -eq 0 ]; then sudo=""; else sudo="sudo"; fi
        $sudo apt-get update -qq
        DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq mesa-vulkan-drivers >/dev/null
    else
        echo "setup: no Vulkan driver found; install Mesa's Vulkan drivers (lavapipe) or a GPU driver" >&2
        exit 1
    fi
fi

# `snowdrift view` is tested in a virtual X server (tests/view_window.rs).
if ! command -v xvfb-run >/dev/null 2>&1; then
    if command -v apt-get >/dev/null 2>&1; then
        echo "setup: installing xvfb and xauth (a virtual display for the window test)" >&2
        if [ "$(id -u)" -eq 0 ]; then sudo=""; else sudo="sudo"; fi
        $sudo apt-get update -qq
        DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq xvfb xauth >/dev/null
    else
        echo "setup: xvfb-run not found; install Xvfb (the window test needs it)" >&2
        exit 1
    fi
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
