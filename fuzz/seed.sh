#!/bin/sh
# Fill fuzz/corpus/TARGET (not committed: /fuzz/corpus is git-ignored) with
# the seeds:
#   - the hand-written ones committed in fuzz/seeds/TARGET/;
#   - every scenes/*.toml, into toml_parse;
#   - the SPD files of size 1 and 2 (data/spd/*_s1.nff, *_s2.nff) of at
#     most 64 KiB, into nff_parse and
#     render_compare, as spd_NAME.nff.
# Run from anywhere, as often as you like (it only adds or overwrites).
set -eu
here=$(cd "$(dirname "$0")" && pwd)
root=$(dirname "$here")
for t in nff_parse toml_parse obj_load render_compare; do
    mkdir -p "$here/corpus/$t"
    cp "$here/seeds/$t"/* "$here/corpus/$t/"
done
cp "$root"/scenes/*.toml "$here/corpus/toml_parse/"
n=0
for f in "$root"/data/spd/*_s1.nff "$root"/data/spd/*_s2.nff; do
    [ -f "$f" ] || continue
    # Larger files slow every execution down and raise libFuzzer's max_len.
    [ "$(wc -c < "$f")" -le 65536 ] || continue
    for t in nff_parse render_compare; do
        cp "$f" "$here/corpus/$t/spd_$(basename "$f")"
    done
    n=$((n + 1))
done
echo "seed.sh: seeds/ and scenes/*.toml copied; $n SPD files into corpus/nff_parse and corpus/render_compare"
