#!/usr/bin/env bash
# The browser playground: installs what it needs (the wasm32 target,
# wasm-bindgen-cli at the version of the wasm-bindgen crate in Cargo.lock,
# Node.js and the page's npm packages), builds web/ and serves it on
# 127.0.0.1, printing the address.
#
#   ./scripts/playground.sh                 build, then serve on 127.0.0.1:8080
#   ./scripts/playground.sh --port 9000     another port (0: any free one)
#   ./scripts/playground.sh --out DIR       write the static files to DIR and stop
#                                           (any web server can host them; a
#                                           relative DIR is from where you are)
#
# Without --out the files go to playground/ in cargo's target folder
# (CARGO_TARGET_DIR, if set).
set -euo pipefail

out=""
port=8080
while [[ $# -gt 0 ]]; do
    case "$1" in
        --out) out="${2:?--out needs a directory}"; shift 2 ;;
        --port) port="${2:?--port needs a number}"; shift 2 ;;
        -h|--help) sed -n '2,14p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
        *) echo "error: unknown argument \`$1\` (see --help)" >&2; exit 2 ;;
    esac
done
# DIR is the caller's: made absolute before leaving their folder.
if [[ -n "$out" && "$out" != /* ]]; then
    out="$PWD/$out"
fi

cd "$(dirname "$0")/.."
source scripts/apt.sh
source scripts/cargo-target.sh

# Node.js and npm (Debian's, if there is none): the bundler and the server.
if ! command -v node >/dev/null || ! command -v npm >/dev/null; then
    apt_install "the page's bundler and server" nodejs npm
fi

rustup target add wasm32-unknown-unknown >/dev/null 2>&1 || rustup target add wasm32-unknown-unknown

# The CLI must be the crate's version exactly: wasm-bindgen refuses a
# module made by another version.
want=$(awk '/^name = "wasm-bindgen"$/ { getline; gsub(/"/, "", $3); print $3; exit }' Cargo.lock)
have=$(wasm-bindgen --version 2>/dev/null | awk '{ print $2 }' || true)
if [[ "$have" != "$want" ]]; then
    echo "installing wasm-bindgen-cli $want (was: ${have:-none}); a few minutes, once" >&2
    cargo install --quiet wasm-bindgen-cli --version "$want"
fi

# The page's packages, as locked.
if [[ ! -d web/node_modules ]] || [[ web/package-lock.json -nt web/node_modules/.package-lock.json ]]; then
    (cd web && npm ci --no-audit --no-fund --loglevel=error)
fi

# Where cargo puts the module: its own target folder, wherever that is.
target=$(cargo_target_dir)
dist="${out:-$target/playground}"
mkdir -p "$dist"
# What this run writes is newer than this (checked below).
stamp=$(mktemp)
trap 'rm -f "$stamp"' EXIT
cargo build --quiet --profile web -p snowdrift-web --lib --target wasm32-unknown-unknown
module="$target/wasm32-unknown-unknown/web/snowdrift_web.wasm"
if [[ ! -f "$module" ]]; then
    echo "error: cargo built no $module" >&2
    exit 1
fi
wasm-bindgen --target web --no-typescript --out-dir web/js/pkg "$module"
(cd web && npx esbuild js/main.js --bundle --format=esm --minify --sourcemap \
    --target=es2022 --log-level=warning --outfile="$dist/main.js")
# The bundle loads the module from beside itself.
tmp="$dist/.snowdrift_web_bg.wasm.tmp"
cp web/js/pkg/snowdrift_web_bg.wasm "$tmp" && mv "$tmp" "$dist/snowdrift_web_bg.wasm"
cp web/index.html web/style.css "$dist/"
# Every file the page needs is there, and from this run.
for f in index.html style.css main.js snowdrift_web_bg.wasm; do
    if [[ ! -s "$dist/$f" || "$stamp" -nt "$dist/$f" ]]; then
        echo "error: the build did not write $dist/$f" >&2
        exit 1
    fi
done
rm -f "$stamp"
echo "built the playground in $dist" >&2

if [[ -n "$out" ]]; then
    exit 0
fi
exec node web/serve.mjs "$dist" "$port"
