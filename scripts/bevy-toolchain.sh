#!/usr/bin/env bash
# `bevy_cargo`: sets BEVY_CARGO to the cargo command that builds the Bevy
# plugin (`bevy/`; Bevy 0.20 declares Rust 1.97.1) and BEVY_FLAGS to the
# flags its subcommands need: the default toolchain where it is new
# enough, else the first installed toolchain that is (`cargo +TOOLCHAIN`),
# else an installed nightly of 1.97 with `--ignore-rust-version` (Bevy
# builds with it). Says which it chose; fails with what to install when
# none will do. Use: `"${BEVY_CARGO[@]}" test "${BEVY_FLAGS[@]}" ...`.
# Sourced by the other scripts.

# 0 when `rustc --version` output $1 is at least $2.$3.$4.
version_at_least() {
    local v
    v=$(sed -n 's/^rustc \([0-9]*\.[0-9]*\.[0-9]*\).*/\1/p' <<<"$1")
    [[ -n "$v" ]] || return 1
    local IFS=.
    # shellcheck disable=SC2206
    local have=($v)
    local want=("$2" "$3" "$4") i
    for i in 0 1 2; do
        if ((have[i] > want[i])); then return 0; fi
        if ((have[i] < want[i])); then return 1; fi
    done
    return 0
}

bevy_cargo() {
    local v tc
    BEVY_FLAGS=()
    v=$(rustc --version 2>/dev/null || true)
    if version_at_least "$v" 1 97 1; then
        BEVY_CARGO=(cargo)
        echo "bevy: building with the default toolchain, $v" >&2
        return 0
    fi
    if command -v rustup >/dev/null 2>&1; then
        for tc in $(rustup toolchain list | awk '{print $1}'); do
            v=$(rustup run "$tc" rustc --version 2>/dev/null || true)
            if version_at_least "$v" 1 97 1; then
                BEVY_CARGO=(cargo "+$tc")
                echo "bevy: building with $tc, $v" >&2
                return 0
            fi
        done
        for tc in $(rustup toolchain list | awk '{print $1}'); do
            v=$(rustup run "$tc" rustc --version 2>/dev/null || true)
            if [[ "$v" == *nightly* ]] && version_at_least "$v" 1 97 0; then
                BEVY_CARGO=(cargo "+$tc")
                BEVY_FLAGS=(--ignore-rust-version)
                echo "bevy: building with $tc, $v (--ignore-rust-version: Bevy 0.20 declares 1.97.1)" >&2
                return 0
            fi
        done
    fi
    echo "bevy: the Bevy plugin needs Rust 1.97.1 or newer (Bevy 0.20's rust-version); found $(rustc --version 2>/dev/null || echo 'no rustc'). Install it with \`rustup toolchain install stable\` (or a nightly of 1.97)" >&2
    return 1
}
