#!/usr/bin/env python3
"""Seed corpora for the fuzz targets (crates/core/fuzz), made by our own
code: small glTF models written here (a triangle with its buffer in a data:
URI, the same as a .glb, an indexed and textured quad, a sparse accessor,
two nodes instancing one mesh), small maps (the built-in sky at 64 wide,
flat and run-length .hdr files), lights.json files from `mediancut lights`;
and, at run time, ../shared's models and maps copied in (never into the
repository).

Usage: scripts/fuzz-seeds.py CORPUS_DIR FILES_DIR [ASSETS_DIR]
(FILES_DIR receives the shared models' buffers and images, for
MEDIANCUT_FUZZ_DIR.) With MEDIANCUT_PREBUILT=1 the release binary and the
sky_to_exr example are taken as target/release holds them (CI, after
`cargo test --release` built both), not rebuilt by cargo.
"""
import base64
import json
import os
import shutil
import struct
import subprocess
import sys
import zlib
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def data_uri(raw):
    return "data:application/octet-stream;base64," + base64.b64encode(raw).decode()


def triangle():
    positions = struct.pack("<9f", 0, 0, 0, 1, 0, 0, 0, 1, 0)
    return {
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],
        "buffers": [{"byteLength": len(positions), "uri": data_uri(positions)}],
        "bufferViews": [{"buffer": 0, "byteLength": len(positions)}],
        "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
                       "min": [0, 0, 0], "max": [1, 1, 0]}],
    }, positions


def png_2x2():
    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))
    rows = b"".join(b"\x00" + bytes([255, 0, 0, 255, 0, 255, 0, 255]) for _ in range(2))
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", 2, 2, 8, 6, 0, 0, 0))
            + chunk(b"IDAT", zlib.compress(rows)) + chunk(b"IEND", b""))


def textured_quad():
    pos = struct.pack("<12f", 0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0)
    nrm = struct.pack("<12f", *([0, 0, 1] * 4))
    uv = struct.pack("<8f", 0, 0, 1, 0, 1, 1, 0, 1)
    idx = struct.pack("<6H", 0, 1, 2, 0, 2, 3) + b"\0\0"
    raw = pos + nrm + uv + idx
    views, off = [], 0
    for part in (pos, nrm, uv, idx):
        views.append({"buffer": 0, "byteOffset": off, "byteLength": len(part)})
        off += len(part)
    return {
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": [0, 1]}],
        "nodes": [{"mesh": 0}, {"mesh": 0, "translation": [2, 0, 0], "scale": [1, 2, 1]}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "NORMAL": 1, "TEXCOORD_0": 2},
                                    "indices": 3, "material": 0}]}],
        "materials": [{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0},
                                                "metallicFactor": 0.5},
                       "alphaMode": "MASK", "doubleSided": True}],
        "textures": [{"source": 0, "sampler": 0}],
        "samplers": [{"magFilter": 9729, "wrapS": 33648}],
        "images": [{"uri": "data:image/png;base64," + base64.b64encode(png_2x2()).decode()}],
        "buffers": [{"byteLength": len(raw), "uri": data_uri(raw)}],
        "bufferViews": views,
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3",
             "min": [0, 0, 0], "max": [1, 1, 0]},
            {"bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC3"},
            {"bufferView": 2, "componentType": 5126, "count": 4, "type": "VEC2"},
            {"bufferView": 3, "componentType": 5123, "count": 6, "type": "SCALAR"},
        ],
    }


def sparse():
    gltf, positions = triangle()
    indices = struct.pack("<I", 1)
    values = struct.pack("<3f", 2, 0, 0)
    raw = positions + indices + values
    gltf["buffers"] = [{"byteLength": len(raw), "uri": data_uri(raw)}]
    gltf["bufferViews"] += [{"buffer": 0, "byteOffset": 36, "byteLength": 4},
                            {"buffer": 0, "byteOffset": 40, "byteLength": 12}]
    gltf["accessors"][0]["sparse"] = {"count": 1, "indices": {"bufferView": 1, "componentType": 5125},
                                      "values": {"bufferView": 2}}
    gltf["accessors"][0]["max"] = [2, 1, 0]
    return gltf


def glb(gltf, binary):
    gltf = json.loads(json.dumps(gltf))
    gltf["buffers"] = [{"byteLength": len(binary)}]
    body = json.dumps(gltf).encode()
    body += b" " * (-len(body) % 4)
    binary += b"\0" * (-len(binary) % 4)
    total = 12 + 8 + len(body) + 8 + len(binary)
    return (b"glTF" + struct.pack("<II", 2, total) + struct.pack("<I", len(body)) + b"JSON" + body
            + struct.pack("<I", len(binary)) + b"BIN\0" + binary)


def hdr_flat(w, h):
    return f"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y {h} +X {w}\n".encode() + bytes([128, 100, 64, 129]) * (w * h)


def hdr_rle(w, h):
    # New-style run-length rows (8 to 32767 wide): each channel as runs of
    # at most 127 texels, the longest a run byte holds.
    assert 8 <= w < 32768
    out = f"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y {h} +X {w}\n".encode()
    for _ in range(h):
        out += bytes([2, 2, w >> 8, w & 255])
        for value in (128, 90, 60, 130):
            left = w
            while left:
                run = min(left, 127)
                out += bytes([128 + run, value])
                left -= run
    return out


def main():
    corpus, files = Path(sys.argv[1]), Path(sys.argv[2])
    assets = Path(sys.argv[3]) if len(sys.argv) > 3 else None
    for t in ("load_gltf", "load_map", "read_lights"):
        (corpus / t).mkdir(parents=True, exist_ok=True)
    files.mkdir(parents=True, exist_ok=True)
    g = corpus / "load_gltf"
    tri, positions = triangle()
    (g / "triangle.gltf").write_text(json.dumps(tri))
    (g / "triangle.glb").write_bytes(glb(tri, positions))
    (g / "quad.gltf").write_text(json.dumps(textured_quad()))
    (g / "sparse.gltf").write_text(json.dumps(sparse()))
    m = corpus / "load_map"
    (m / "flat.hdr").write_bytes(hdr_flat(16, 8))
    (m / "rle.hdr").write_bytes(hdr_rle(16, 8))
    if os.environ.get("MEDIANCUT_PREBUILT") == "1":
        sky_to_exr = [ROOT / "target" / "release" / "examples" / "sky_to_exr"]
    else:
        sky_to_exr = ["cargo", "run", "--release", "--quiet", "-p", "mediancut-core", "--example",
                      "sky_to_exr", "--"]
    subprocess.run([*sky_to_exr, "64", m / "sky-64.exr"], cwd=ROOT, check=True)
    lights = corpus / "read_lights"
    binary = ROOT / "target" / "release" / "mediancut"
    for name, extra in (("cut", ["-n", "4"]), ("sun", ["--sun", "--residual", files / "residual.exr"])):
        subprocess.run([binary, "lights", *extra, "--no-preview", "-o", lights / f"{name}.json"],
                       cwd=ROOT, check=True, capture_output=True)
    if assets:
        for model in sorted((assets / "models").iterdir()):
            for f in model.iterdir():
                if f.suffix in (".gltf", ".glb"):
                    shutil.copy(f, g / f.name)
                elif f.suffix in (".bin", ".png", ".jpg"):
                    shutil.copy(f, files / f.name)
        for f in sorted((assets / "env").iterdir()):
            # Small enough to mutate at speed.
            if f.suffix in (".hdr", ".exr") and f.stat().st_size < 4_000_000:
                shutil.copy(f, m / f.name)
    print(f"seeds: {sum(1 for _ in corpus.rglob('*') if _.is_file())} files in {corpus}")


if __name__ == "__main__":
    main()
