#!/usr/bin/env bash
# Portability of the build (README: "Building for other CPUs").
#
# 1. Builds the baseline x86-64 variant (RUSTFLAGS="-C target-cpu=x86-64",
#    which replaces .cargo/config.toml's pinned AVX2 flags) into
#    target/baseline, and with --native also a -C target-cpu=native one
#    into target/native (FMA, AVX-512 where the machine has them).
# 2. Renders every scene in scenes/ and every SPD file of size 1 (in
#    data/spd) at 64x48 with each binary:
#    the wavefront engine with --traversal auto, packet and ray, and the
#    recursive engine, to .pfm (the f32 framebuffer), and compares the
#    files with the default (AVX2) build's bit for bit. A scene that the
#    default build cannot load is listed as skipped; any difference in an
#    image or in whether a scene loads fails.
# 3. Checks that the start-up CPU check in the default build uses only
#    baseline x86-64 instructions (scripts/check_startup_code.py) and, where
#    qemu-x86_64 is installed, runs the default build on emulated CPUs
#    without AVX2 (it must refuse with exit 2 and one error line) and the
#    baseline build on one (it must render the same image).
#
# With --aarch64 (needs `rustup target add aarch64-unknown-linux-gnu`,
# gcc-aarch64-linux-gnu, libc6-dev-arm64-cross and qemu-user) it also
# cross-builds for aarch64 and compares its images, run under qemu-aarch64.
#
# Usage: scripts/check_baseline.sh [--native] [--aarch64]   (.ci/run runs it
# with neither; the baseline build from scratch takes ~5-7 minutes on 2 cores,
# the renders about a minute)
set -euo pipefail
cd "$(dirname "$0")/.."
native=0 arm=0
for a in "$@"; do
    case $a in
    --native) native=1 ;;
    --aarch64) arm=1 ;;
    *) echo "usage: scripts/check_baseline.sh [--native] [--aarch64]" >&2; exit 2 ;;
    esac
done

t0=$SECONDS
cargo build --release --locked
avx2=target/release/wavetrace
echo "== baseline x86-64 build (target/baseline)"
CARGO_TARGET_DIR=target/baseline RUSTFLAGS="-C target-cpu=x86-64" cargo build --release --locked
variants=(baseline:target/baseline/release/wavetrace)
if ((native)); then
    echo "== native build (target/native)"
    CARGO_TARGET_DIR=target/native RUSTFLAGS="-C target-cpu=native" cargo build --release --locked
    variants+=(native:target/native/release/wavetrace)
fi
if ((arm)); then
    echo "== aarch64 cross build (target/aarch64-unknown-linux-gnu), run under qemu-aarch64"
    CARGO_TARGET_AARCH64_UNKNOWN_LINUX_GNU_LINKER=aarch64-linux-gnu-gcc \
        cargo build --release --locked --target aarch64-unknown-linux-gnu
    wrap=target/aarch64-unknown-linux-gnu/release/wavetrace-qemu
    printf '#!/bin/sh\nexec qemu-aarch64 -L /usr/aarch64-linux-gnu "%s" "$@"\n' \
        "$PWD/target/aarch64-unknown-linux-gnu/release/wavetrace" >"$wrap"
    chmod +x "$wrap"
    variants+=(aarch64:$wrap)
fi
echo "check_baseline: builds done in $((SECONDS - t0)) s"

# The variants must really differ from the default build where it matters.
"${variants[0]#*:}" --version >/dev/null
WAVETRACE_PRETEND_NO_AVX2=1 "${variants[0]#*:}" --version >/dev/null ||
    { echo "error: the baseline build refuses to run without AVX2" >&2; exit 1; }
if WAVETRACE_PRETEND_NO_AVX2=1 "$avx2" --version >/dev/null 2>&1; then
    echo "error: the default build runs although told the CPU lacks AVX2" >&2; exit 1
fi

scenes=(scenes/*.toml data/spd/*_s1.nff)

tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
modes=("--engine wavefront --traversal auto" "--engine wavefront --traversal packet"
    "--engine wavefront --traversal ray" "--engine recursive")
t1=$SECONDS
n=0 same=0 skipped=() differ=()
for scene in "${scenes[@]}"; do
    name=$(basename "$scene")
    for mode in "${modes[@]}"; do
        tag="$name ${mode//--/}"
        key=$(echo "$name$mode" | tr -c 'A-Za-z0-9._\n' '_')
        # shellcheck disable=SC2086
        if ! "$avx2" render "$scene" -o "$tmp/$key.avx2.pfm" --width 64 --height 48 --quiet $mode \
            2>"$tmp/$key.avx2.err"; then
            skipped+=("$tag: $(head -c 160 "$tmp/$key.avx2.err" | head -1)")
            continue
        fi
        for v in "${variants[@]}"; do
            vn=${v%%:*} bin=${v#*:}
            n=$((n + 1))
            # shellcheck disable=SC2086
            if ! "$bin" render "$scene" -o "$tmp/$key.$vn.pfm" --width 64 --height 48 --quiet $mode \
                2>"$tmp/$key.$vn.err"; then
                differ+=("$tag: $vn failed where avx2 rendered: $(head -1 "$tmp/$key.$vn.err")")
            elif cmp -s "$tmp/$key.avx2.pfm" "$tmp/$key.$vn.pfm"; then
                same=$((same + 1))
            else
                differ+=("$tag: $vn image differs from avx2 ($(cmp "$tmp/$key.avx2.pfm" "$tmp/$key.$vn.pfm" | head -1))")
            fi
        done
    done
done
echo "check_baseline: $same of $n renders bit-identical to the avx2 build (${#scenes[@]} scenes x ${#modes[@]} modes x ${#variants[@]} variants) in $((SECONDS - t1)) s"
for s in "${skipped[@]}"; do echo "  skipped (does not load with the avx2 build): $s"; done

status=0
if ((${#differ[@]})); then
    echo "error: ${#differ[@]} renders differ between builds:"
    for d in "${differ[@]}"; do echo "  $d"; done
    status=1
fi

echo "== the start-up CPU check needs only baseline x86-64"
python3 scripts/check_startup_code.py "$avx2" || status=1

if command -v qemu-x86_64 >/dev/null; then
    echo "== emulated CPUs without AVX2 (qemu-x86_64)"
    for cpu in Nehalem SandyBridge; do
        rc=0
        err=$(qemu-x86_64 -cpu "$cpu" "$avx2" --version 2>&1 >/dev/null) || rc=$?
        err=$(grep -v '^qemu-x86_64: warning' <<<"$err" || true)
        if [[ $rc == 2 && "$err" == "error: this CPU lacks "*avx2* && $(wc -l <<<"$err") == 1 ]]; then
            echo "  $cpu: the avx2 build refuses: ${err:0:100}..."
        else
            echo "error: $cpu: the avx2 build exited $rc with: $err"
            status=1
        fi
    done
    scene=scenes/whitted1980.toml
    if qemu-x86_64 -cpu Nehalem "${variants[0]#*:}" render "$scene" -o "$tmp/qemu.pfm" --width 64 --height 48 \
        --quiet 2>"$tmp/qemu.err" && "$avx2" render "$scene" -o "$tmp/host.pfm" --width 64 --height 48 --quiet &&
        cmp -s "$tmp/qemu.pfm" "$tmp/host.pfm"; then
        echo "  Nehalem: the baseline build renders $scene bit-identical to the avx2 build on this CPU"
    else
        echo "error: the baseline build on an emulated Nehalem failed or differs: $(head -2 "$tmp/qemu.err")"
        status=1
    fi
else
    echo "(qemu-x86_64 not installed: the emulated-CPU checks are skipped; apt-get install qemu-user)"
fi
echo "check_baseline: done in $((SECONDS - t0)) s"
exit $status
