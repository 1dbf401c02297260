#!/usr/bin/env python3
"""A KHR_texture_basisu variant of a .gltf model whose textures are PNG or
JPEG files: each image encoded to KTX2 by Basis Universal's own encoder
(the `basisu` command; ETC1S by default, UASTC with --uastc; data textures
with -linear), the textures pointed at them through the extension, which
the file then requires. For crates/gpu/tests/peer_variants.rs.

Usage: ktx2-variant.py MODEL.gltf OUT.gltf BASISU [--uastc]
"""
import json
import shutil
import subprocess
import sys
from pathlib import Path


def main():
    model, out, basisu = Path(sys.argv[1]), Path(sys.argv[2]), sys.argv[3]
    uastc = "--uastc" in sys.argv[4:]
    doc = json.loads(model.read_text())
    out.parent.mkdir(parents=True, exist_ok=True)
    for b in doc.get("buffers", []):
        if "uri" in b and not b["uri"].startswith("data:"):
            shutil.copy(model.parent / b["uri"], out.parent / b["uri"])
    # Images that hold data, not colour: encoded without sRGB's perceptual weighting.
    linear = set()
    for m in doc.get("materials", []):
        pbr = m.get("pbrMetallicRoughness", {})
        for info in (pbr.get("metallicRoughnessTexture"), m.get("normalTexture"),
                     m.get("occlusionTexture")):
            if info is not None:
                linear.add(doc["textures"][info["index"]]["source"])
    stem = out.stem
    for i, image in enumerate(doc["images"]):
        source = model.parent / image["uri"]
        name = f"{stem}-{i}.ktx2"
        args = [basisu, "-ktx2", "-file", str(source), "-output_file", str(out.parent / name)]
        if uastc:
            args.append("-uastc")
        if i in linear:
            args.append("-linear")
        subprocess.run(args, check=True, stdout=subprocess.DEVNULL)
        doc["images"][i] = {"uri": name, "mimeType": "image/ktx2"}
    for t in doc["textures"]:
        t["extensions"] = {"KHR_texture_basisu": {"source": t.pop("source")}}
    for key in ("extensionsUsed", "extensionsRequired"):
        doc[key] = sorted(set(doc.get(key, [])) | {"KHR_texture_basisu"})
    out.write_text(json.dumps(doc, indent=1))


if __name__ == "__main__":
    main()
