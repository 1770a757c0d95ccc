#!/bin/sh
# Runs one fuzz target for SECONDS: ./fuzz/run.sh compile|obj SECONDS
# (see fuzz/README.md). Run from anywhere; the log is fuzz/TARGET.log.
set -eu
target=$1
seconds=${2:-600}
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
corpus=fuzz/corpus/$target
mkdir -p "$corpus" "fuzz/artifacts/$target"
case $target in
compile)
    cp pipelines/*.ron tests/in/*.ron tests/wrong/*.ron fuzz/seeds/compile/* "$corpus"/
    dict=fuzz/dict/ron.dict
    ;;
obj)
    cp meshes/*.obj fuzz/seeds/obj/* "$corpus"/
    dict=fuzz/dict/obj.dict
    ;;
*)
    echo "unknown target $target (compile or obj)" >&2
    exit 2
    ;;
esac
# -jobs=1 runs one worker whose output goes to fuzz-0.log in the current
# folder: run in a folder of its own, then move the log to fuzz/TARGET.log.
cargo +nightly fuzz build -s none -a "$target"
bin=$root/fuzz/target/x86_64-unknown-linux-gnu/release/$target
mkdir -p "fuzz/artifacts/$target/work"
cd "fuzz/artifacts/$target/work"
nice -n 10 "$bin" "$root/$corpus" -dict="$root/$dict" -timeout=10 -max_len=8192 \
    -rss_limit_mb=2048 -max_total_time="$seconds" -print_final_stats=1 -jobs=1 \
    -artifact_prefix="$root/fuzz/artifacts/$target/" || true
mv fuzz-0.log "$root/fuzz/$target.log"
tail -n 30 "$root/fuzz/$target.log"
