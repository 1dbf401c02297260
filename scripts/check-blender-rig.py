#!/usr/bin/env python3
"""Render the engine rig of `mediancut lights --sun ... --blender rig.py` in
Blender's Cycles (pip bpy, Blender as a Python module) and compare it with
the original map: a white diffuse sphere lit by the rig (the Sun lamp and
the World lit by the map without its sun) must look like the same sphere
with the original map as its World, mapped as rig.py maps maps.

The rig's sun lamp is placed from lights.json's direction (our frame turned
into Blender's), independently of how the World's texture is looked up, so
a wrong turn of the lookup moves the original map's sun away from the lamp
and the two renders apart: the check compares the sphere's mean and each
quadrant's.

Usage: check-blender-rig.py DIR   (DIR holds lights.json, rig.py and the residual)
Exits non-zero with a message on any disagreement.
"""
import importlib.util
import json
import sys
import tempfile
from pathlib import Path

import bpy

SIZE = 48
SAMPLES = 1024


def render(scene, path):
    scene.render.filepath = str(path)
    bpy.ops.render.render(write_still=True)
    image = bpy.data.images.load(str(path))
    pixels = list(image.pixels)
    bpy.data.images.remove(image)
    return pixels


def sphere_scene():
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    scene.render.engine = "CYCLES"
    scene.cycles.device = "CPU"
    scene.cycles.samples = SAMPLES
    scene.cycles.use_denoising = False
    scene.cycles.use_adaptive_sampling = False
    scene.cycles.max_bounces = 0
    scene.render.film_transparent = True
    scene.render.resolution_x = SIZE
    scene.render.resolution_y = SIZE
    scene.render.resolution_percentage = 100
    scene.render.image_settings.file_format = "OPEN_EXR"
    scene.render.image_settings.color_depth = "32"
    scene.view_settings.view_transform = "Standard"
    bpy.ops.mesh.primitive_uv_sphere_add(segments=96, ring_count=48, radius=1.0)
    sphere = bpy.context.active_object
    bpy.ops.object.shade_smooth()
    material = bpy.data.materials.new("white")
    material.use_nodes = True
    nodes = material.node_tree.nodes
    nodes.clear()
    diffuse = nodes.new("ShaderNodeBsdfDiffuse")
    diffuse.inputs["Color"].default_value = (0.8, 0.8, 0.8, 1.0)
    output = nodes.new("ShaderNodeOutputMaterial")
    material.node_tree.links.new(diffuse.outputs["BSDF"], output.inputs["Surface"])
    sphere.data.materials.append(material)
    # Our camera at (0, 0, 4) looking down -Z is Blender's at (0, -4, 0)
    # looking along +Y.
    camera = bpy.data.objects.new("camera", bpy.data.cameras.new("camera"))
    camera.location = (0.0, -4.0, 0.0)
    camera.rotation_euler = (1.5707963267948966, 0.0, 0.0)
    camera.data.angle = 0.6
    scene.collection.objects.link(camera)
    scene.camera = camera
    return scene


def stats(pixels):
    """Mean RGB over the sphere's pixels, and over each quadrant's."""
    def mean(select):
        total, n = [0.0, 0.0, 0.0], 0
        for i in range(SIZE * SIZE):
            x, y = i % SIZE, i // SIZE
            if pixels[4 * i + 3] > 0.999 and select(x, y):
                for c in range(3):
                    total[c] += pixels[4 * i + c]
                n += 1
        return [t / max(n, 1) for t in total], n

    half = SIZE // 2
    quadrants = [
        mean(lambda x, y, qx=qx, qy=qy: (x >= half) == qx and (y >= half) == qy)
        for qx in (False, True)
        for qy in (False, True)
    ]
    return mean(lambda x, y: True), quadrants


def main():
    folder = Path(sys.argv[1]).resolve()
    info = json.loads((folder / "lights.json").read_text())
    spec = importlib.util.spec_from_file_location("rig", folder / "rig.py")
    rig = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(rig)
    if info.get("sun") is None:
        sys.exit(f"{folder}: lights.json has no sun to check")
    with tempfile.TemporaryDirectory() as tmp:
        scene = sphere_scene()
        rig.build_world(scene, info["map"]["path"], rig.ROTATE_DEG, rig.SCALE, "original")
        truth = stats(render(scene, Path(tmp) / "original.exr"))
        scene = sphere_scene()
        rig.build(scene)
        built = stats(render(scene, Path(tmp) / "rig.exr"))
    (truth_mean, n), truth_quadrants = truth
    (rig_mean, _), rig_quadrants = built
    if n < SIZE * SIZE // 4:
        sys.exit(f"only {n} sphere pixels: the camera missed the sphere")
    worst = max(abs(a / b - 1.0) for a, b in zip(rig_mean, truth_mean))
    print(f"sphere mean: rig {rig_mean}, original map {truth_mean} ({100 * worst:.2f} % apart)")
    if worst > 0.02:
        sys.exit(f"the rig's sphere is {100 * worst:.1f} % from the original map's (2 % allowed)")
    for (a, na), (b, _) in zip(rig_quadrants, truth_quadrants):
        if na < 20:
            continue
        apart = abs(sum(a) / sum(b) - 1.0)
        print(f"  quadrant: rig {sum(a) / 3:.4f}, original {sum(b) / 3:.4f} ({100 * apart:.2f} % apart)")
        if apart > 0.05:
            sys.exit(f"a quadrant of the rig's sphere is {100 * apart:.1f} % from the original's (5 % allowed): is the World turned right?")
    print(f"{folder / 'rig.py'}: Cycles ({bpy.app.version_string}) lights the sphere with the rig as with the original map")


if __name__ == "__main__":
    main()
