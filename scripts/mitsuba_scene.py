"""What scripts/mitsuba-bench.py and scripts/mitsuba-equal-time.py share:
Mitsuba 3's version of mediancut's clay render (grey Lambertian, albedo 0.8,
lit by an environment map, direct light only, one map sample per camera
sample, box-filtered pixels) and how it is timed."""
import os
import subprocess
import sys
import time
from pathlib import Path

# Renders timed in each renderer; the median is reported.
REPEATS = 5
# The repository.
ROOT = Path(__file__).resolve().parent.parent


def run(cmd):
    """Run `cmd` in the repository; its output, or exit with its errors."""
    out = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
    if out.returncode != 0:
        sys.exit(f"{' '.join(map(str, cmd))} failed:\n{out.stderr}")
    return out.stdout


def use_toolchain_llvm():
    """Dr.Jit needs an LLVM that knows its intrinsics: Debian 12's LLVM 15
    does not (it aborts on `fmaximum`); the Rust toolchain's own libLLVM
    does, so use it unless DRJIT_LIBLLVM_PATH says otherwise. Call before
    importing mitsuba."""
    if "DRJIT_LIBLLVM_PATH" not in os.environ:
        sysroot = Path(subprocess.run(["rustc", "--print", "sysroot"], capture_output=True,
                                      text=True, check=True).stdout.strip())
        # The largest: the others are linker scripts.
        found = sorted((sysroot / "lib").glob("libLLVM*.so*"), key=lambda f: -f.stat().st_size)
        if found:
            os.environ["DRJIT_LIBLLVM_PATH"] = str(found[0])


def _drjit_core():
    """Dr.Jit's core library, for the parts of its C API that its Python
    module does not expose (the LLVM target), called through ctypes."""
    import ctypes
    import drjit as dr
    # The copy Mitsuba loaded, not a second one (RTLD_NOLOAD fails if it
    # is not loaded yet: call after mi.set_variant).
    return ctypes.CDLL(str(Path(dr.__file__).parent / "libdrjit-core.so"),
                       mode=os.RTLD_NOLOAD | os.RTLD_NOW)


def vector_width():
    """The lanes of f32 Dr.Jit compiles Mitsuba's kernels for (16 where the
    CPU has AVX-512, 8 with AVX2; lavapipe's llvmpipe runs 8)."""
    import ctypes
    width = _drjit_core()._Z21jit_llvm_vector_widthv
    width.restype = ctypes.c_uint
    return width()


def set_vector_width(width):
    """Have Dr.Jit compile for `width` lanes (8: without AVX-512), so that
    Mitsuba can be measured at llvmpipe's width. Call after mi.set_variant,
    before the scene is loaded. Embree, which Mitsuba's LLVM variants trace
    with, still picks its own ISA."""
    import ctypes
    lib = _drjit_core()
    cpu = lib._Z19jit_llvm_target_cpuv
    cpu.restype = ctypes.c_char_p
    features = lib._Z24jit_llvm_target_featuresv
    features.restype = ctypes.c_char_p
    set_target = lib._Z19jit_llvm_set_targetPKcS0_j
    set_target.argtypes = [ctypes.c_char_p, ctypes.c_char_p, ctypes.c_uint]
    if features() is None:
        sys.exit("Dr.Jit's LLVM backend is not initialised: call set_vector_width after mi.set_variant")
    kept = features().decode().split(",")
    if width <= 8:
        kept = ["-" + f[1:] if f.startswith("+avx512") else f for f in kept]
    set_target(cpu(), ",".join(kept).encode(), width)
    if vector_width() != width:
        sys.exit(f"Dr.Jit kept {vector_width()} lanes where {width} were asked for")


def clay_scene(mi, camera, width, height, spp, env, ply, mis=False):
    """The scene: `camera` as mediancut's --stats/summary.json give it, the
    geometry as the scene_to_ply example writes it, the map `env`. Direct
    light only, one emitter (map) sample per camera sample and no BSDF
    sample (mediancut's environment mode with --no-mis); with `mis`, one
    of each combined by MIS, the map's drawn from its compensated
    distribution (`mis_compensation`), as our environment mode does."""
    return mi.load_dict({
        "type": "scene",
        "integrator": {"type": "direct", "emitter_samples": 1, "bsdf_samples": int(mis)},
        "sensor": {
            "type": "perspective",
            "fov": camera["yfov_deg"],
            "fov_axis": "y",
            "to_world": mi.ScalarTransform4f().look_at(
                origin=camera["eye"], target=camera["target"], up=camera["up"]),
            "film": {"type": "hdrfilm", "width": width, "height": height,
                     "rfilter": {"type": "box"}, "pixel_format": "rgb"},
            "sampler": {"type": "independent", "sample_count": spp},
        },
        "env": {"type": "envmap", "filename": str(Path(env).resolve()),
                "mis_compensation": mis},
        "shape": {
            "type": "ply", "filename": str(ply), "face_normals": False,
            "bsdf": {"type": "twosided",
                     "bsdf": {"type": "diffuse", "reflectance": {"type": "rgb", "value": 0.8}}},
        },
    })


def timed_render(mi, scene, spp):
    """(median ms of REPEATS renders, the last image). The first renders
    of a process run slower (kernel compilation, then Dr.Jit warming up:
    twice the steady time was seen on the second render), so two renders
    come first, untimed."""
    import drjit as dr
    for seed in range(2):
        dr.eval(mi.render(scene, spp=spp, seed=seed))
    dr.sync_thread()
    times = []
    for seed in range(REPEATS):
        t = time.perf_counter()
        image = mi.render(scene, spp=spp, seed=100 + seed)
        dr.eval(image)
        dr.sync_thread()
        times.append(1e3 * (time.perf_counter() - t))
    return sorted(times)[REPEATS // 2], image
