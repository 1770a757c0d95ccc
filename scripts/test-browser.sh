#!/usr/bin/env bash
# The browser playground's tests (web/tests) in Debian's chromium, headless,
# on SwiftShader's WebGPU under a virtual display: builds the page
# (./scripts/playground.sh --out into playground/ in cargo's target
# folder), then runs them. Called by ./scripts/test.sh; runs alone too.
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/setup.sh
source scripts/cargo-target.sh

if ! command -v chromium >/dev/null 2>&1; then
    apt_install "the browser the playground's tests drive" chromium
fi
target=$(cargo_target_dir)
./scripts/playground.sh --out "$target/playground"
# The native command line the page is compared with.
cargo build --quiet --bin snowdrift
bin="$target/debug/snowdrift"
if [[ ! -x "$bin" ]]; then
    echo "error: cargo built no $bin" >&2
    exit 1
fi
cd web
SNOWDRIFT="$bin" PLAYGROUND_DIR="$target/playground" \
    xvfb-run -a node --test --test-concurrency=1 tests/
