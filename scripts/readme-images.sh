#!/usr/bin/env bash
# README's picture of a real model in both lightings: WaterBottle (CC0 1.0,
# Microsoft, from ../shared/assets; the model itself stays there) under
# studio_small_03, median cut with 256 lights at 16 spp beside the
# environment reference (256 spp with MIS), one exposure for both; and
# docs/rigs.md's picture of the engine rig: the built-in scene under the
# Kerner map, engine mode (the map's sun, SH9 and the prefiltered cube)
# beside the environment reference.
# Needs ImageMagick (`convert`). Usage: scripts/readme-images.sh [ASSETS_DIR]
set -euo pipefail
cd "$(dirname "$0")/.."
assets="${1:-${MEDIANCUT_ASSETS:-../shared/assets}}"
cargo build --release --quiet
out=$(mktemp -d)
model="$assets/models/WaterBottle/WaterBottle.gltf"
env="$assets/env/studio_small_03_1k.hdr"
common=(--env "$env" --exposure 0.1 --size 240x320)
target/release/mediancut render "$model" "${common[@]}" --mode median-cut -n 256 --spp 16 -o "$out/median-cut.png"
target/release/mediancut render "$model" "${common[@]}" --mode environment --spp 256 --mis -o "$out/environment.png"
convert "$out/median-cut.png" "$out/environment.png" +append docs/waterbottle-median-cut-and-environment.png
echo "wrote docs/waterbottle-median-cut-and-environment.png"
kerner="$assets/env/KernerEnvLatLong.exr"
engine=(--env "$kerner" --exposure 0.5 --size 320x240)
target/release/mediancut render "${engine[@]}" --mode engine --spp 64 -o "$out/engine.png"
target/release/mediancut render "${engine[@]}" --mode environment --spp 256 -o "$out/truth.png"
convert "$out/engine.png" "$out/truth.png" +append docs/engine-rig-and-truth-kerner.png
echo "wrote docs/engine-rig-and-truth-kerner.png"
