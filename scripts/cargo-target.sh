#!/usr/bin/env bash
# `cargo_target_dir`: prints the folder cargo builds into for this
# workspace, as cargo itself reports it (so CARGO_TARGET_DIR,
# CARGO_BUILD_TARGET_DIR and a config's build.target-dir are respected),
# as an absolute path. Run from inside the workspace. Sourced by the other
# scripts.

cargo_target_dir() {
    local meta dir
    if ! meta=$(cargo metadata --format-version 1 --no-deps); then
        echo "error: \`cargo metadata\` failed; cannot tell where cargo builds" >&2
        return 1
    fi
    if command -v python3 >/dev/null 2>&1; then
        dir=$(python3 -c 'import json, sys; print(json.load(sys.stdin)["target_directory"])' <<<"$meta")
    else
        dir=$(sed -n 's/.*"target_directory":"\([^"]*\)".*/\1/p' <<<"$meta")
    fi
    if [[ -z "$dir" ]]; then
        echo "error: \`cargo metadata\` named no target_directory" >&2
        return 1
    fi
    printf '%s\n' "$dir"
}
