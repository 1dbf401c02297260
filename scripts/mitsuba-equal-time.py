#!/usr/bin/env python3
"""Median cut against Mitsuba 3 at equal render time, on the same cores.

Runs `mediancut compare` on a clay scene (grey Lambertian, albedo 0.8) for
median cut and stratified lighting, then renders the same scene in Mitsuba 3
(pip mitsuba, variant llvm_ad_rgb: direct integrator, one map sample per
camera sample, the `envmap` emitter, box-filtered pixels) at several sample
counts and once converged. Each renderer's images are measured against its
own converged reference (RMSE of linear RGB, over the pixels the objects
fully cover, as the issue that asked for this table measured, and over the
whole image), so the
small difference between the two renderers' map conventions (Mitsuba looks
rows up at y/(H-1)) does not count as error; how far the two references are
apart is printed too.

For each of our runs: its render time, its RMSE, and the RMSE Mitsuba's
environment render reaches in that time (its measured RMSE at the nearest
sample count, scaled by the square root of the time ratio, as `compare`
does for our own environment renders), on each measure. The pixels the
objects cover are compare's (`rmse_objects`: alpha 1 in our reference);
the whole image adds the map seen directly and the objects' outlines, whose
error is the camera samples' (anti-aliasing), not the lighting's. Times: `ms.render` of our runs
(pipelines compiled beforehand); Mitsuba's the median of five renders after
two untimed ones (mitsuba_scene.py).

Each map is studied with each scene (`--env A,B,C --scene X,Y`; an empty
entry is the built-in one), and a
last table gathers every run. Mitsuba is given the better of its two
estimators at each time: the map sample alone, or map and BSDF samples by
MIS with its compensated map distribution (as our environment mode).

Needs numpy. Usage: scripts/mitsuba-equal-time.py [--scene SCENE.gltf,...]
  [--env MAP,...] [--size 200x150] [--lights 64,256] [--mc-spp 16] [--strata 64]
  [--methods median-cut,strata] [--strata-methods visibility,median-cut]
  [--strata-spp 16,64] [--control-variate on,off] [--mitsuba-spp 4,16,64,256] [--reference-spp 16384]
  [--mitsuba-width 8] [--out DIR]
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

from mitsuba_scene import (clay_scene, run, set_vector_width, timed_render, use_toolchain_llvm,
                           vector_width)



def rmse(a, b, mask=None):
    """RMSE of linear RGB, over the pixels of `mask` (all without)."""
    d2 = np.mean((a - b) ** 2, axis=-1)
    return float(np.sqrt(np.mean(d2 if mask is None else d2[mask])))


def study(a, env, scene, out):
    """One map and one scene: our study and Mitsuba's renders; the rows of
    the table."""
    w, h = map(int, a.size.split("x"))
    out.mkdir(parents=True, exist_ok=True)
    # A fresh folder: compare would reuse the finished renders of an old
    # study, and with them another build's times.
    study = out / "study"
    if study.exists():
        sys.exit(f"{study} exists: give another --out (its renders would be reused)")
    if env is None:
        env = out / "sky.exr"
        run(["cargo", "run", "--release", "--quiet", "-p", "mediancut-core", "--example",
             "sky_to_exr", "--", env])
    scene_arg = [scene] if scene else []
    ply = out / "scene.ply"
    run(["cargo", "run", "--release", "--quiet", "-p", "mediancut-core", "--example",
         "scene_to_ply", "--", *scene_arg, ply])

    # Ours: the study, clay, one report; environment mode at the strata's
    # spp with MIS (the default), against a MIS reference.
    run(["target/release/mediancut", "compare", *scene_arg, "--env", env, "--clay",
         "--size", a.size, "--reference-spp", str(a.reference_spp),
         "--lights", a.lights, "--methods", a.methods, "--strata-methods", a.strata_methods,
         "--mc-spp", a.mc_spp,
         "--lights-per-sample", "interleaved", "--strata", a.strata, "--spp", a.strata_spp,
         "--control-variate", a.control_variate,
         "-o", study])
    summary = json.loads((study / "summary.json").read_text())

    import mitsuba as mi
    load = lambda path: np.array(mi.Bitmap(str(path)).convert(
        mi.Bitmap.PixelFormat.RGB, mi.Struct.Type.Float32), dtype=np.float64)
    cam = summary["camera"]

    # Mitsuba's reference: passes of 256 spp with their own seeds (one
    # wavefront of thousands of spp would hold every sample in memory at once),
    # with MIS (either estimator converges to it).
    passes = max(a.reference_spp // 256, 2)
    ref_scene = clay_scene(mi, cam, w, h, 256, env, ply, mis=True)
    halves = [np.zeros((h, w, 3)), np.zeros((h, w, 3))]
    for k in range(passes):
        img = np.array(mi.render(ref_scene, spp=256, seed=1000 + k), dtype=np.float64)
        halves[k % 2] += img / (passes / 2)
    mitsuba_ref = (halves[0] + halves[1]) / 2
    # The two halves' difference: the reference's own noise, as compare's.
    mitsuba_ref_noise = rmse(halves[0], halves[1]) / 2
    # compare's objects: the pixels every camera sample of our reference hit.
    objects = np.array(mi.Bitmap(str(study / summary["reference"]["exr"])).convert(
        mi.Bitmap.PixelFormat.RGBA, mi.Struct.Type.Float32), dtype=np.float64)[..., 3] >= 0.999

    # Both of Mitsuba's estimators, warm: the map alone, and map and BSDF
    # samples by MIS with its compensated map distribution.
    mitsuba = {False: [], True: []}
    for mis in (False, True):
        for spp in map(int, a.mitsuba_spp.split(",")):
            ms, img = timed_render(mi, clay_scene(mi, cam, w, h, spp, env, ply, mis=mis), spp)
            img = np.array(img, dtype=np.float64)
            mitsuba[mis].append((spp, ms, rmse(img, mitsuba_ref), rmse(img, mitsuba_ref, objects)))

    def mitsuba_at(ms, on_objects):
        """Mitsuba's RMSE in `ms`, the better of its two estimators: each
        one's measured RMSE (over the objects or the whole image) at its
        nearest time, scaled by the square root of the time ratio."""
        best = None
        for mis, rows in mitsuba.items():
            _, m_ms, m_all, m_objects = min(rows, key=lambda r: abs(math.log(r[1] / ms)))
            e = (m_objects if on_objects else m_all) * math.sqrt(m_ms / ms)
            if best is None or e < best[0]:
                best = (e, mis)
        return best

    ours_ref = load(study / summary["reference"]["exr"])
    print(f"scene {summary['scene']}, map {summary['map']}, {w}x{h}, clay 0.8, {os.cpu_count()} cores")
    print(f"mediancut: {summary['adapter']}, tracer {summary['tracer']}; "
          f"mitsuba {mi.__version__} llvm_ad_rgb, {vector_width()} lanes")
    print(f"references: mediancut {summary['reference']['spp']} spp (own noise "
          f"{summary['reference']['noise_rmse']:.4f}), mitsuba {passes * 256} spp (own noise "
          f"{mitsuba_ref_noise:.4f}); apart by RMSE {rmse(ours_ref, mitsuba_ref):.4f}, mean "
          f"{100 * (ours_ref.mean() / mitsuba_ref.mean() - 1):+.2f} %")
    for mis, rows in mitsuba.items():
        print(f"mitsuba direct, {'map and BSDF by MIS (compensated)' if mis else 'map sample alone'}:")
        for spp, ms, e, e_objects in rows:
            print(f"  {spp:5d} spp {ms:8.0f} ms  RMSE {e:.4f}, objects {e_objects:.4f}")
    rows = []
    for r in summary["runs"]:
        ms = r["ms"]["render"]
        # compare's, on linear RGB as rmse() here.
        e, e_objects = r["rmse"], r["rmse_objects"]
        m, m_mis = mitsuba_at(ms, False)
        m_objects, m_objects_mis = mitsuba_at(ms, True)
        # The partition is named where it is not median cut's.
        cut = "" if r.get("method") in (None, "median-cut") else f" ({r['method']})"
        if r["mode"] == "median-cut":
            name = f"median cut{cut}, {r['lights']} lights, {r['spp']} spp, {r['lights_per_sample']}"
        elif r["mode"] == "stratified":
            name = f"stratified{cut}, {r['lights']} regions, {r['spp']} spp"
            if not r.get("control_variate", True):
                name += ", no control variate"
        else:
            name = f"{r['mode']}{' (MIS)' if r.get('mis') else ''}, {r['spp']} spp"
        rows.append((summary["map"], summary["scene"], name, ms,
                     (e_objects, m_objects, m_objects_mis), (e, m, m_mis)))
    return rows


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--scene", help="scenes, comma-separated (the built-in one without)")
    p.add_argument("--env", help="maps, comma-separated (the built-in sky without)")
    p.add_argument("--size", default="200x150")
    p.add_argument("--lights", default="64,256")
    p.add_argument("--mc-spp", default="16")
    p.add_argument("--strata", default="64")
    p.add_argument("--methods", default="median-cut",
                   help="partitions of the median cut runs, comma-separated")
    p.add_argument("--strata-methods", default="visibility",
                   help="partitions of the stratified runs, comma-separated (compare --strata-methods)")
    p.add_argument("--strata-spp", default="16,64")
    p.add_argument("--control-variate", default="on",
                   help="stratified: on, off or on,off (compare --control-variate)")
    p.add_argument("--mitsuba-spp", default="4,16,64,256")
    # 16384: at 4096 the references' own noise (0.0011 on Kerner at
    # 200x150) was a third of stratified mode's error, and counted in it.
    p.add_argument("--reference-spp", type=int, default=16384)
    p.add_argument("--mitsuba-width", type=int,
                   help="Dr.Jit's vector width (8: llvmpipe's; default: the host's widest)")
    p.add_argument("--out")
    a = p.parse_args()
    out = Path(a.out) if a.out else Path(tempfile.mkdtemp(prefix="mitsuba-equal-time-"))
    out.mkdir(parents=True, exist_ok=True)
    run(["cargo", "build", "--release", "--quiet"])
    use_toolchain_llvm()
    import mitsuba as mi
    mi.set_variant("llvm_ad_rgb")
    if a.mitsuba_width:
        set_vector_width(a.mitsuba_width)
    # An empty entry is the built-in scene or sky.
    envs = [e or None for e in a.env.split(",")] if a.env else [None]
    scenes = [s or None for s in a.scene.split(",")] if a.scene else [None]
    rows = []
    for i, env in enumerate(envs):
        for j, scene in enumerate(scenes):
            rows += study(a, env, scene, out / f"map{i}-scene{j}")
            print()
    print("RMSE over the pixels the objects cover (ratio), then over the whole image (ratio)")
    print(f"{'map':<28} {'scene':<22} {'mediancut run':<44} {'ms':>7} {'RMSE':>8} "
          f"{'mitsuba same time':>18} {'its best':>9} {'ratio':>6}   {'RMSE':>8} {'mitsuba':>8} "
          f"{'its best':>9} {'ratio':>6}")
    for map_name, scene_name, name, ms, *measures in rows:
        line = f"{Path(map_name).name[:28]:<28} {Path(scene_name).name[:22]:<22} {name:<44} {ms:7.0f}"
        for (e, m, m_mis), width in zip(measures, (18, 8)):
            line += (f" {e:8.4f} {m:{width}.4f} {'MIS' if m_mis else 'map':>9} {e / m:6.2f}  ")
        print(line.rstrip())
    print(f"\nfiles in {out}")


if __name__ == "__main__":
    main()
