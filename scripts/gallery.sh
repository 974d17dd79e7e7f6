#!/usr/bin/env bash
# Regenerate the README's gallery: docs/gallery/NAME.png for every
# scenes/NAME.toml, rendered at 400x300, and docs/gallery/hashes.txt, the f32
# image hash of each render with the platform it was made on, which
# tests/gallery.rs checks against fresh renders.
#
#   scripts/gallery.sh
#
# Commit the pictures and hashes.txt together.
set -euo pipefail
cd "$(dirname "$0")/.."
WAVETRACE_UPDATE_GALLERY=1 cargo test --release --locked --test gallery -- --nocapture
