#!/usr/bin/env bash
# The Bevy plugin's tests (bevy/tests: a headless Bevy app on the Vulkan
# adapter) and its example in a virtual display, with the first toolchain
# new enough for Bevy 0.20 (scripts/bevy-toolchain.sh says which). Called
# by scripts/test.sh; fails, never skips, when no toolchain will do.
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/setup.sh
source scripts/bevy-toolchain.sh
source scripts/cargo-target.sh
bevy_cargo

export INSTA_UPDATE=no
# Bevy's crates optimised at level 1, not the workspace's 2: the plugin's
# tests run a few seconds either way, and building Bevy is most of this
# script's time (CI builds it from nothing).
DEPS_OPT1=(--config 'profile.dev.package."*".opt-level=1')
# One Bevy app at a time: each owns a renderer, and two cores are busy
# enough with one.
"${BEVY_CARGO[@]}" test "${BEVY_FLAGS[@]}" "${DEPS_OPT1[@]}" -p snowdrift-bevy --tests -- --test-threads=1
# The example: the lit scene with three effects, 90 frames, a screenshot.
shot="$(cargo_target_dir)/bevy-tests/bevy_scene.png"
mkdir -p "$(dirname "$shot")"
rm -f "$shot"
xvfb-run -a "${BEVY_CARGO[@]}" run --quiet "${BEVY_FLAGS[@]}" "${DEPS_OPT1[@]}" -p snowdrift-bevy --example bevy_scene -- \
    --frames 90 --screenshot "$shot" >/dev/null
if [[ ! -s "$shot" ]]; then
    echo "test-bevy: the example exited without writing its screenshot $shot" >&2
    exit 1
fi
echo "bevy: plugin tests passed; the example's screenshot is $shot"
