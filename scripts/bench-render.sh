#!/usr/bin/env bash
# Rays per second of `mediancut render` (from --stats), on the built-in scene
# and on the largest shared model, for median cut with 64 and 256 lights and
# for environment lighting. Usage: scripts/bench-render.sh [ASSETS_DIR]
set -euo pipefail
cd "$(dirname "$0")/.."
assets="${1:-${MEDIANCUT_ASSETS:-../shared/assets}}"
cargo build --release --quiet
bin=target/release/mediancut
out=$(mktemp -d)
scenes=("")
[ -f "$assets/models/WaterBottle/WaterBottle.gltf" ] && scenes+=("$assets/models/WaterBottle/WaterBottle.gltf")
printf '%-24s %-22s %10s %14s %14s %12s\n' scene config render_ms primary shadow Mrays/s
for scene in "${scenes[@]}"; do
    name=${scene:+$(basename "${scene%.*}")}
    name=${name:-built-in}
    for config in "median-cut 64 4" "median-cut 256 2" "environment 64 64"; do
        set -- $config
        "$bin" render $scene --mode "$1" -n "$2" --spp "$3" --size 320x240 -o "$out/r.png" --stats "$out/s.json" >/dev/null 2>&1
        python3 - "$out/s.json" "$name" "$1 n=$2 spp=$3" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
r = s["rays"]
print(f'{sys.argv[2]:<24} {sys.argv[3]:<22} {s["ms"]["render"]:10.0f} {r["primary"]:14d} {r["shadow"]:14d} {r["per_second"]/1e6:12.2f}')
PY
    done
done
echo "adapter: $(python3 -c "import json;print(json.load(open('$out/s.json'))['adapter'])")"
