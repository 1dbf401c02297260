#!/usr/bin/env python3
"""The same render in mediancut and in Mitsuba 3 (pip mitsuba, variant
llvm_ad_rgb: its vectorised CPU backend), on the same cores: a clay scene
(grey Lambertian, albedo 0.8) lit by an environment map, direct light only,
one map sample per camera sample, box-filtered pixels (mitsuba_scene.py);
with --mis, one map and one BSDF sample per camera sample combined by MIS
on both sides (the map's from its compensated distribution), as our
environment mode does by default.

Prints each renderer's render time, the median of REPEATS renders
(mediancut: `ms.render` of --stats, its pipelines compiled beforehand;
Mitsuba: after two renders that compile its kernels and warm it up), the
ratio, and how the images agree
(mean radiance over the image and relative RMSE over 4x4 blocks).
Dr.Jit compiles Mitsuba's kernels for its host's widest vectors (16 lanes
with AVX-512), where llvmpipe runs 8; --mitsuba-width 8 measures Mitsuba
at llvmpipe's width too.

Usage: scripts/mitsuba-bench.py [--scene SCENE.gltf] [--env MAP] [--spp 64]
       [--size 320x240] [--tracer bvh] [--mode environment] [--mis] [--mitsuba-width 8]
(the built-in scene without --scene; the shared studio map without --env).
"""
import argparse
import json
import math
import os
import tempfile
from pathlib import Path

from mitsuba_scene import (REPEATS, ROOT, clay_scene, run, set_vector_width, timed_render,
                           use_toolchain_llvm, vector_width)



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
    p.add_argument("--camera-rays", default="raster", choices=["raster", "trace"],
                   help="ours: camera rays rasterized (the default) or traced")
    p.add_argument("--mis", action="store_true",
                   help="environment mode: map and BSDF samples by MIS on both sides")
    p.add_argument("--mitsuba-width", type=int,
                   help="Dr.Jit's vector width (8: llvmpipe's; default: the host's widest)")
    a = p.parse_args()
    w, h = map(int, a.size.split("x"))
    tmp = Path(tempfile.mkdtemp(prefix="mitsuba-bench-"))

    # mediancut: the render, its camera and its EXR.
    scene_arg = [a.scene] if a.scene else []
    run(["cargo", "build", "--release", "--quiet"])
    renders = []
    for _ in range(REPEATS):
        run(["target/release/mediancut", "render", *scene_arg, "--env", a.env, "--clay",
             "--mode", a.mode, "--spp", str(a.spp), "--size", a.size, "--tracer", a.tracer,
             "--camera-rays", a.camera_rays,
             # The same estimator as Mitsuba's below: the map sample alone,
             # or with --mis map and BSDF samples.
             *(["--no-mis"] if a.mode == "environment" and not a.mis else []),
             "-o", tmp / "ours.png", "--exr", tmp / "ours.exr", "--stats", tmp / "ours.json"])
        renders.append(json.loads((tmp / "ours.json").read_text()))
    stats = sorted(renders, key=lambda s: s["ms"]["render"])[REPEATS // 2]
    ply = tmp / "scene.ply"
    run(["cargo", "run", "--release", "--quiet", "-p", "mediancut-core", "--example",
         "scene_to_ply", "--", *scene_arg, ply])

    use_toolchain_llvm()
    import mitsuba as mi
    mi.set_variant("llvm_ad_rgb")
    if a.mitsuba_width:
        set_vector_width(a.mitsuba_width)
    scene = clay_scene(mi, stats["camera"], w, h, a.spp, a.env, ply, mis=a.mis)
    mitsuba_ms, image = timed_render(mi, scene, a.spp)
    mi.Bitmap(image).write(str(tmp / "mitsuba.exr"))

    theirs = mi.TensorXf(mi.Bitmap(str(tmp / "mitsuba.exr")))
    ours = mi.TensorXf(mi.Bitmap(str(tmp / "ours.exr")).convert(
        mi.Bitmap.PixelFormat.RGB, mi.Struct.Type.Float32))
    to_list = lambda t: [tuple(t.array[i * 3:i * 3 + 3]) for i in range(w * h)]
    ours_mean, theirs_mean, block = block_stats(to_list(ours), to_list(theirs), w, h)

    ours_ms = stats["ms"]["render"]
    rays = stats["rays"]
    estimator = "map and BSDF by MIS" if a.mis else "map sample alone"
    print(f"scene {stats['scene']}, map {Path(a.env).name}, {w}x{h}, {a.spp} spp, {a.mode} "
          f"({estimator}), "
          f"{os.cpu_count()} cores")
    print(f"mediancut ({stats['adapter']}, {stats['tracer']}, camera rays {a.camera_rays}): {ours_ms:.0f} ms, "
          f"{rays['per_second'] / 1e6:.2f} M rays/s")
    print(f"mitsuba {mi.__version__} llvm_ad_rgb, {vector_width()} lanes: {mitsuba_ms:.0f} ms")
    print(f"time ratio mediancut / mitsuba: {ours_ms / mitsuba_ms:.2f}")
    print(f"mean luminance: mediancut {ours_mean:.5f}, mitsuba {theirs_mean:.5f} "
          f"({100 * (ours_mean / theirs_mean - 1):+.2f} %); 4x4-block relative RMSE {block:.4f}")
    print(f"images in {tmp}")


if __name__ == "__main__":
    main()
