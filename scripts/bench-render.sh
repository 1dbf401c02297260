#!/usr/bin/env bash
# Rays per second of `mediancut render` (from --stats), on the built-in scene
# and on shared models, for median cut with 64 and 256 lights (every light at
# every sample, and interleaved), stratified, and environment lighting (with
# and without MIS), with each tracer (TRACERS, default "bvh ray-query"; a
# tracer the adapter lacks is reported and skipped).
# Usage: scripts/bench-render.sh [ASSETS_DIR]
set -euo pipefail
cd "$(dirname "$0")/.."
assets="${1:-${MEDIANCUT_ASSETS:-../shared/assets}}"
cargo build --release --quiet
bin=target/release/mediancut
out=$(mktemp -d)
scenes=("")
for model in WaterBottle/WaterBottle.gltf CesiumMilkTruck/CesiumMilkTruck.glb; do
    [ -f "$assets/models/$model" ] && scenes+=("$assets/models/$model")
done
printf '%-18s %-10s %-48s %10s %12s %12s %8s\n' scene tracer config render_ms primary shadow Mrays/s
for tracer in ${TRACERS:-bvh ray-query}; do
for scene in "${scenes[@]}"; do
    name=${scene:+$(basename "${scene%.*}")}
    name=${name:-built-in}
    for config in "median-cut 64 4 --lights-per-sample=all" "median-cut 64 16" \
        "median-cut 256 2 --lights-per-sample=all" "median-cut 256 16" \
        "stratified 64 64" "environment 64 64 --no-mis" "environment 64 64"; do
        set -- $config
        if ! "$bin" render $scene --tracer "$tracer" --mode "$1" -n "$2" --spp "$3" ${4:-} --size 320x240 -o "$out/r.png" --stats "$out/s.json" >"$out/log" 2>&1; then
            echo "$name $tracer: skipped ($(grep -m1 -i error "$out/log"))"
            continue 2
        fi
        python3 - "$out/s.json" "$name" "$1 n=$2 spp=$3 ${4:-}" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
r = s["rays"]
print(f'{sys.argv[2]:<18} {s["tracer"]:<10} {sys.argv[3]:<48} {s["ms"]["render"]:10.0f} {r["primary"]:12d} {r["shadow"]:12d} {r["per_second"]/1e6:8.2f}')
PY
    done
done
done
echo "adapter: $(python3 -c "import json;print(json.load(open('$out/s.json'))['adapter'])")"
