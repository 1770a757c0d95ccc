#!/usr/bin/env bash
# The main job: check and build every shipped effect, simulate the default
# effect (the fountain) for ten seconds and dump its particles, then draw
# it: PNG frames and an animated GIF, and the fireworks as a GIF. Outputs go
# to out/.
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/setup.sh
source scripts/cargo-target.sh

cargo build --release --quiet
bin="$(cargo_target_dir)/release/snowdrift"
if [[ ! -x "$bin" ]]; then
    echo "error: cargo built no $bin" >&2
    exit 1
fi
"$bin" check pipelines/*.ron
for f in pipelines/*.ron; do
    "$bin" build "$f" --out out/shaders >/dev/null
done
echo "wrote the validated WGSL and pass descriptions of every effect to out/shaders/"
"$bin" run pipelines/fountain.ron --frames 600 --stats --dump out/fountain.csv -v > out/fountain-stats.csv
tail -n 3 out/fountain-stats.csv
echo "per-frame stats in out/fountain-stats.csv, the live particles in out/fountain.csv"
"$bin" run pipelines/fountain.ron --frames 300 --frame-every 5 --png out/fountain-frames --gif out/fountain.gif
echo "the fountain drawn: PNG frames in out/fountain-frames/ (frame-00000.png ...), the animation in out/fountain.gif"
"$bin" run pipelines/fireworks.ron --frames 360 --frame-every 3 --gif out/fireworks.gif
echo "the fireworks (rockets, bursts, trails, crackle, bloom) in out/fireworks.gif"
"$bin" run pipelines/flock.ron --frames 360 --frame-every 3 --gif out/flock.gif
echo "the flock (boids on the GPU neighbour grid, wheeling round the statue) in out/flock.gif"
"$bin" run pipelines/splash.ron --frames 1200 --frame-every 6 --gif out/splash.gif
echo "the splash (an SPH fluid on the neighbour grid, dropped into a tank) in out/splash.gif"
