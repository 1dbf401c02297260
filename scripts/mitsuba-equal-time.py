#!/usr/bin/env python3
"""Median cut against Mitsuba 3 at equal render time, on the same cores.

Runs `mediancut compare` on a clay scene (grey Lambertian, albedo 0.8) for
median cut and stratified lighting, then renders the same scene in Mitsuba 3
(pip mitsuba, variant llvm_ad_rgb: direct integrator, one map sample per
camera sample, the `envmap` emitter, box-filtered pixels) at several sample
counts and once converged. Each renderer's images are measured against its
own converged reference (RMSE of linear RGB over the whole image), so the
small difference between the two renderers' map conventions (Mitsuba looks
rows up at y/(H-1)) does not count as error; how far the two references are
apart is printed too.

For each of our runs: its render time, its RMSE, and the RMSE Mitsuba's
environment render reaches in that time (its measured RMSE at the nearest
sample count, scaled by the square root of the time ratio, as `compare`
does for our own environment renders). Times: `ms.render` of our runs
(pipelines compiled beforehand); Mitsuba's the median of five renders after
two untimed ones (mitsuba_scene.py).

Needs numpy. Usage: scripts/mitsuba-equal-time.py [--scene SCENE.gltf]
  [--env MAP] [--size 200x150] [--lights 64,256] [--mc-spp 16] [--strata 64]
  [--strata-spp 16,64] [--mitsuba-spp 4,16,64,256] [--reference-spp 4096]
  [--out DIR]
(the built-in scene and sky without --scene and --env).
"""
import argparse
import json
import math
import os
import sys
import tempfile
from pathlib import Path

import numpy as np

from mitsuba_scene import clay_scene, run, timed_render, use_toolchain_llvm



def rmse(a, b):
    return float(np.sqrt(np.mean((a - b) ** 2)))


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--scene")
    p.add_argument("--env")
    p.add_argument("--size", default="200x150")
    p.add_argument("--lights", default="64,256")
    p.add_argument("--mc-spp", default="16")
    p.add_argument("--strata", default="64")
    p.add_argument("--strata-spp", default="16,64")
    p.add_argument("--mitsuba-spp", default="4,16,64,256")
    p.add_argument("--reference-spp", type=int, default=4096)
    p.add_argument("--out")
    a = p.parse_args()
    w, h = map(int, a.size.split("x"))
    out = Path(a.out) if a.out else Path(tempfile.mkdtemp(prefix="mitsuba-equal-time-"))
    out.mkdir(parents=True, exist_ok=True)
    # A fresh folder: compare would reuse the finished renders of an old
    # study, and with them another build's times.
    study = out / "study"
    if study.exists():
        sys.exit(f"{study} exists: give another --out (its renders would be reused)")

    run(["cargo", "build", "--release", "--quiet"])
    env = a.env
    if env is None:
        env = out / "sky.exr"
        run(["cargo", "run", "--release", "--quiet", "-p", "mediancut-core", "--example",
             "sky_to_exr", "--", env])
    scene_arg = [a.scene] if a.scene else []
    ply = out / "scene.ply"
    run(["cargo", "run", "--release", "--quiet", "-p", "mediancut-core", "--example",
         "scene_to_ply", "--", *scene_arg, ply])

    # Ours: the study, clay, one report.
    run(["target/release/mediancut", "compare", *scene_arg, "--env", env, "--clay",
         "--size", a.size, "--reference-spp", str(a.reference_spp),
         "--lights", a.lights, "--methods", "median-cut", "--mc-spp", a.mc_spp,
         "--lights-per-sample", "interleaved", "--strata", a.strata, "--spp", a.strata_spp,
         "-o", study])
    summary = json.loads((study / "summary.json").read_text())

    use_toolchain_llvm()
    import mitsuba as mi
    mi.set_variant("llvm_ad_rgb")
    load = lambda path: np.array(mi.Bitmap(str(path)).convert(
        mi.Bitmap.PixelFormat.RGB, mi.Struct.Type.Float32), dtype=np.float64)
    cam = summary["camera"]

    scene_at = lambda spp: clay_scene(mi, cam, w, h, spp, env, ply)

    # Mitsuba's reference: passes of 256 spp with their own seeds (one
    # wavefront of 4096 spp would hold every sample in memory at once).
    passes = max(a.reference_spp // 256, 2)
    ref_scene = scene_at(256)
    halves = [np.zeros((h, w, 3)), np.zeros((h, w, 3))]
    for k in range(passes):
        img = np.array(mi.render(ref_scene, spp=256, seed=1000 + k), dtype=np.float64)
        halves[k % 2] += img / (passes / 2)
    mitsuba_ref = (halves[0] + halves[1]) / 2
    # The two halves' difference: the reference's own noise, as compare's.
    mitsuba_ref_noise = rmse(halves[0], halves[1]) / 2

    mitsuba = []
    for spp in map(int, a.mitsuba_spp.split(",")):
        ms, img = timed_render(mi, scene_at(spp), spp)
        img = np.array(img, dtype=np.float64)
        mitsuba.append((spp, ms, rmse(img, mitsuba_ref)))

    def mitsuba_at(ms):
        spp, m_ms, m_rmse = min(mitsuba, key=lambda r: abs(math.log(r[1] / ms)))
        return m_rmse * math.sqrt(m_ms / ms)

    ours_ref = load(study / summary["reference"]["exr"])
    print(f"scene {summary['scene']}, map {summary['map']}, {w}x{h}, clay 0.8, {os.cpu_count()} cores")
    print(f"mediancut: {summary['adapter']}, tracer {summary['tracer']}; "
          f"mitsuba {mi.__version__} llvm_ad_rgb")
    print(f"references: mediancut {summary['reference']['spp']} spp (own noise "
          f"{summary['reference']['noise_rmse']:.4f}), mitsuba {passes * 256} spp (own noise "
          f"{mitsuba_ref_noise:.4f}); apart by RMSE {rmse(ours_ref, mitsuba_ref):.4f}, mean "
          f"{100 * (ours_ref.mean() / mitsuba_ref.mean() - 1):+.2f} %")
    print()
    print("mitsuba environment (direct, 1 emitter sample):")
    for spp, ms, e in mitsuba:
        print(f"  {spp:5d} spp {ms:8.0f} ms  RMSE {e:.4f}")
    print()
    print(f"{'mediancut run':<44} {'ms':>7} {'RMSE':>8} {'mitsuba same time':>18} {'ratio':>6}")
    for r in summary["runs"]:
        ms = r["ms"]["render"]
        e = r["rmse"]  # compare's: linear RGB over the whole image, as rmse() here
        m = mitsuba_at(ms)
        if r["mode"] == "median-cut":
            name = f"median cut, {r['lights']} lights, {r['spp']} spp, {r['lights_per_sample']}"
        elif r["mode"] == "stratified":
            name = f"stratified, {r['lights']} regions, {r['spp']} spp"
        else:
            name = f"{r['mode']}, {r['spp']} spp"
        print(f"{name:<44} {ms:7.0f} {e:8.4f} {m:18.4f} {e / m:6.2f}")
    print(f"\nfiles in {out}")


if __name__ == "__main__":
    main()
