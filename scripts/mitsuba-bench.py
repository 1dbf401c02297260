#!/usr/bin/env python3
"""The same render in mediancut and in Mitsuba 3 (pip mitsuba, variant
llvm_ad_rgb: its vectorised CPU backend), on the same cores: a clay scene
(grey Lambertian, albedo 0.8) lit by an environment map, direct light only,
one map sample per camera sample, box-filtered pixels.

Prints each renderer's render time (mediancut: `ms.render` of --stats, its
pipelines compiled beforehand; Mitsuba: the second of two identical renders,
its kernels compiled by the first), the ratio, and how the images agree
(mean radiance over the image and relative RMSE over 4x4 blocks).

Usage: scripts/mitsuba-bench.py [--scene SCENE.gltf] [--env MAP] [--spp 64]
       [--size 320x240] [--tracer bvh] [--mode environment]
(the built-in scene without --scene; the shared studio map without --env).
"""
import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def run(cmd):
    out = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
    if out.returncode != 0:
        sys.exit(f"{' '.join(map(str, cmd))} failed:\n{out.stderr}")
    return out.stdout


def block_stats(a, b, w, h):
    """Mean luminance of each image, and the relative RMS difference of
    4x4 block means (which averages per-pixel noise)."""
    lum = lambda p: 0.2126 * p[0] + 0.7152 * p[1] + 0.0722 * p[2]
    la = [lum(a[i]) for i in range(w * h)]
    lb = [lum(b[i]) for i in range(w * h)]
    num = den = 0.0
    for by in range(h // 4):
        for bx in range(w // 4):
            sa = sb = 0.0
            for y in range(4 * by, 4 * by + 4):
                for x in range(4 * bx, 4 * bx + 4):
                    sa += la[y * w + x]
                    sb += lb[y * w + x]
            num += (sa - sb) ** 2
            den += sb * sb
    return sum(la) / len(la), sum(lb) / len(lb), math.sqrt(num / den)


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--scene")
    p.add_argument("--env", default=str(ROOT / "../shared/assets/env/studio_small_03_1k.hdr"))
    p.add_argument("--spp", type=int, default=64)
    p.add_argument("--size", default="320x240")
    p.add_argument("--tracer", default="bvh")
    p.add_argument("--mode", default="environment")
    a = p.parse_args()
    w, h = map(int, a.size.split("x"))
    tmp = Path(tempfile.mkdtemp(prefix="mitsuba-bench-"))

    # mediancut: the render, its camera and its EXR.
    scene_arg = [a.scene] if a.scene else []
    run(["cargo", "build", "--release", "--quiet"])
    run(["target/release/mediancut", "render", *scene_arg, "--env", a.env, "--clay",
         "--mode", a.mode, "--spp", str(a.spp), "--size", a.size, "--tracer", a.tracer,
         "-o", tmp / "ours.png", "--exr", tmp / "ours.exr", "--stats", tmp / "ours.json"])
    stats = json.loads((tmp / "ours.json").read_text())
    ply = tmp / "scene.ply"
    run(["cargo", "run", "--release", "--quiet", "-p", "mediancut-core", "--example",
         "scene_to_ply", "--", *scene_arg, ply])

    # Dr.Jit needs an LLVM that knows its intrinsics: Debian 12's LLVM 15
    # does not (it aborts on `fmaximum`); the Rust toolchain's own libLLVM
    # does, so use it unless DRJIT_LIBLLVM_PATH says otherwise.
    if "DRJIT_LIBLLVM_PATH" not in os.environ:
        sysroot = Path(run(["rustc", "--print", "sysroot"]).strip())
        # The largest: the others are linker scripts.
        found = sorted((sysroot / "lib").glob("libLLVM*.so*"), key=lambda f: -f.stat().st_size)
        if found:
            os.environ["DRJIT_LIBLLVM_PATH"] = str(found[0])
    import mitsuba as mi
    mi.set_variant("llvm_ad_rgb")
    cam = stats["camera"]
    scene = mi.load_dict({
        "type": "scene",
        # Direct light only, one emitter (map) sample per camera sample, no
        # BSDF sample: mediancut's environment mode.
        "integrator": {"type": "direct", "emitter_samples": 1, "bsdf_samples": 0},
        "sensor": {
            "type": "perspective",
            "fov": cam["yfov_deg"],
            "fov_axis": "y",
            "to_world": mi.ScalarTransform4f().look_at(
                origin=cam["eye"], target=cam["target"], up=cam["up"]),
            "film": {"type": "hdrfilm", "width": w, "height": h,
                     "rfilter": {"type": "box"}, "pixel_format": "rgb"},
            "sampler": {"type": "independent", "sample_count": a.spp},
        },
        "env": {"type": "envmap", "filename": str(Path(a.env).resolve())},
        "shape": {
            "type": "ply", "filename": str(ply), "face_normals": False,
            "bsdf": {"type": "twosided",
                     "bsdf": {"type": "diffuse", "reflectance": {"type": "rgb", "value": 0.8}}},
        },
    })
    mi.render(scene, spp=a.spp)  # compiles the kernels
    t = time.perf_counter()
    image = mi.render(scene, spp=a.spp, seed=1)
    mi.Bitmap(image).write(str(tmp / "mitsuba.exr"))  # forces evaluation
    mitsuba_ms = 1e3 * (time.perf_counter() - t)

    theirs = mi.TensorXf(mi.Bitmap(str(tmp / "mitsuba.exr")))
    ours = mi.TensorXf(mi.Bitmap(str(tmp / "ours.exr")).convert(
        mi.Bitmap.PixelFormat.RGB, mi.Struct.Type.Float32))
    to_list = lambda t: [tuple(t.array[i * 3:i * 3 + 3]) for i in range(w * h)]
    ours_mean, theirs_mean, block = block_stats(to_list(ours), to_list(theirs), w, h)

    ours_ms = stats["ms"]["render"]
    rays = stats["rays"]
    print(f"scene {stats['scene']}, map {Path(a.env).name}, {w}x{h}, {a.spp} spp, {a.mode}, "
          f"{os.cpu_count()} cores")
    print(f"mediancut ({stats['adapter']}, {stats['tracer']}): {ours_ms:.0f} ms, "
          f"{rays['per_second'] / 1e6:.2f} M rays/s")
    print(f"mitsuba {mi.__version__} llvm_ad_rgb: {mitsuba_ms:.0f} ms")
    print(f"time ratio mediancut / mitsuba: {ours_ms / mitsuba_ms:.2f}")
    print(f"mean luminance: mediancut {ours_mean:.5f}, mitsuba {theirs_mean:.5f} "
          f"({100 * (ours_mean / theirs_mean - 1):+.2f} %); 4x4-block relative RMSE {block:.4f}")
    print(f"images in {tmp}")


if __name__ == "__main__":
    main()
