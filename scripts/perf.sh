#!/usr/bin/env bash
# Re-measure everything in PERF.md into DIR (default /tmp/wavetrace-perf),
# then print the tables: scripts/perf.sh [DIR]. Takes about 15 minutes on
# 2 cores; run it on an otherwise idle machine.
set -euo pipefail
cd "$(dirname "$0")/.."
D=${1:-/tmp/wavetrace-perf}
mkdir -p "$D"
SPD=data/spd
cargo build --release --examples
W=target/release/wavetrace
cargo bench --bench kernels -- --output-format bencher 2>/dev/null | grep '^test' > "$D/kernels.txt"
cargo bench --bench traversal -- --output-format bencher 2>/dev/null | grep '^test' > "$D/traversal.txt"
for s in scenes/spheres_mirror.toml scenes/half_mirror_and_glass.toml "$SPD/balls_s2.nff"; do
  $W bench "$s" --accel none --width 1280 --height 720 --threads 1 --runs 3 --quiet --json "$D/brute_$(basename "$s").json"
done
for t in 1 2; do
  for s in balls_s4 gears_s4 mount_s6 rings_s7 teapot_s12 tetra_s6 tree_s11; do
    $W bench "$SPD/$s.nff" --width 513 --height 513 --threads $t --runs 5 --quiet --json "$D/${s}_${t}t.json"
  done
done
# Packets or single rays: the wavefront engine alone, each traversal mode.
for s in balls_s2 balls_s3 balls_s4 balls_s5 gears_s4 mount_s6 rings_s7 teapot_s12 tetra_s6 tree_s11 bunny dragon; do
  f="$SPD/$s.nff"; [ -f "$f" ] || f="scenes/$s.toml"
  for m in packet ray auto; do
    $W bench "$f" --engines wavefront --traversal $m --width 513 --height 513 --threads 1 --runs 5 --quiet --json "$D/mode_${s}_$m.json"
  done
done
target/release/examples/scaling 5 513 > "$D/scaling.md"
target/release/examples/ray_kinds $(for s in balls_s4 gears_s4 mount_s6 rings_s7 teapot_s12 tetra_s6 tree_s11; do echo "$SPD/$s.nff"; done) --size 513 --runs 5 > "$D/kinds.md"
for n in 512 4096; do
  /usr/bin/time -v $W render scenes/whitted1980.toml --width $n --height $n -o "$D/m$n.png" --quiet 2> "$D/mem$n.txt"
done
python3 scripts/ctrlc_latency.py 5 wavefront > "$D/ctrlc_wavefront.txt"
python3 scripts/ctrlc_latency.py 5 recursive > "$D/ctrlc_recursive.txt"
$W render "$SPD/balls_s4.nff" --width 513 --height 513 --threads 1 --quiet -o "$D/balls.pfm" --stats "$D/stages.json" --trace "$D/trace.json"
python3 scripts/perf_tables.py "$D"
