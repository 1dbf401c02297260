#!/usr/bin/env python3
"""Open the light rigs `mediancut lights` writes in the tools they are for,
and compare every light with lights.json: OpenUSD (pip usd-core) reads the
.usda; Mitsuba 3 (pip mitsuba) renders a white plane lit by the .xml, whose
radiance must be albedo / pi * sum_k E_k max(0, n . l_k) (to 1 %: Mitsuba
samples one emitter at a time).

With an engine rig (`lights --sun`: lights.json has "ambient"), the USD
layer must also hold a latlong DomeLight of the residual map, and Mitsuba
renders the plane lit by the rig (sun and residual envmap) as it renders the
plane lit by the original map (to 2 %).

Usage: check-rigs.py DIR   (DIR holds lights.json, rig.usda, rig.xml)
Exits non-zero with a message on any disagreement.
"""
import json
import math
import sys
from pathlib import Path


def close(a, b, tol):
    return all(abs(x - y) <= tol * max(1.0, abs(y)) for x, y in zip(a, b))


def check_usd(lights, path, ambient=None):
    from pxr import Gf, Usd, UsdGeom, UsdLux

    stage = Usd.Stage.Open(str(path))
    if stage is None:
        sys.exit(f"{path}: OpenUSD cannot open it")
    found = [p for p in stage.Traverse() if p.IsA(UsdLux.DistantLight)]
    if len(found) != len(lights):
        sys.exit(f"{path}: {len(found)} DistantLights, lights.json has {len(lights)}")
    for prim, light in zip(found, lights):
        distant = UsdLux.DistantLight(prim)
        api = distant.LightAPI()
        if not api.GetNormalizeAttr().Get():
            sys.exit(f"{prim.GetPath()}: inputs:normalize is off")
        gain = api.GetIntensityAttr().Get() * 2.0 ** api.GetExposureAttr().Get()
        irradiance = [gain * c for c in api.GetColorAttr().Get()]
        if not close(irradiance, light["irradiance"], 1e-5):
            sys.exit(f"{prim.GetPath()}: irradiance {irradiance} vs {light['irradiance']}")
        # A DistantLight shines along its local -Z: +Z points at the light.
        world = UsdGeom.Xformable(prim).ComputeLocalToWorldTransform(Usd.TimeCode.Default())
        toward = world.TransformDir(Gf.Vec3d(0, 0, 1)).GetNormalized()
        if not close(list(toward), light["direction"], 1e-5):
            sys.exit(f"{prim.GetPath()}: +Z is {list(toward)}, lights.json says {light['direction']}")
        angle = distant.GetAngleAttr().Get()
        if abs(angle - light["angle_deg"]) > 1e-4 * max(1.0, light["angle_deg"]):
            sys.exit(f"{prim.GetPath()}: angle {angle} vs {light['angle_deg']}")
    if ambient is not None:
        domes = [p for p in stage.Traverse() if p.IsA(UsdLux.DomeLight)]
        if len(domes) != 1:
            sys.exit(f"{path}: {len(domes)} DomeLights, an engine rig has one")
        dome = UsdLux.DomeLight(domes[0])
        texture = dome.GetTextureFileAttr().Get()
        resolved = Path(texture.resolvedPath or "")
        if not resolved.is_file() or resolved.name != Path(ambient["residual"]).name:
            sys.exit(f"{path}: the DomeLight's texture {texture} is not the residual {ambient['residual']}")
        if dome.GetTextureFormatAttr().Get() != "latlong":
            sys.exit(f"{path}: the DomeLight's texture is not latlong")
        intensity = dome.LightAPI().GetIntensityAttr().Get()
        if abs(intensity - ambient.get("scale", 1.0)) > 1e-6:
            sys.exit(f"{path}: the DomeLight's intensity {intensity} is not the map's scale")
    print(f"{path}: {len(found)} DistantLights agree with lights.json (OpenUSD {Usd.GetVersion()})")


def render_plane(mi, path, emitters):
    """Mitsuba's mean radiance of a white plane facing +Y lit by `emitters`
    (XML), from a scene file beside `path`; and the emitters it loaded."""
    scene_xml = path.with_name("check-rigs-scene.xml")
    scene_xml.write_text(f"""<scene version="3.0.0">
    <integrator type="direct"/>
    <sensor type="orthographic">
        <transform name="to_world"><lookat origin="0, 10, 0" target="0, 0, 0" up="0, 0, 1"/></transform>
        <film type="hdrfilm"><integer name="width" value="8"/><integer name="height" value="8"/></film>
        <sampler type="independent"><integer name="sample_count" value="1024"/></sampler>
    </sensor>
    <shape type="rectangle">
        <transform name="to_world"><scale value="100"/><rotate x="1" angle="-90"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="1"/></bsdf>
    </shape>
    {emitters}
</scene>
""")
    try:
        scene = mi.load_file(str(scene_xml))
        image = mi.TensorXf(mi.render(scene))
        flat = image.array
        channels = image.shape[2]
        count = len(flat) // channels
        rendered = [sum(flat[i * channels + c] for i in range(count)) / count for c in range(3)]
    finally:
        scene_xml.unlink()
    return rendered, len(scene.emitters())


def check_mitsuba(lights, path, ambient=None, map_path=None):
    import mitsuba as mi

    mi.set_variant("scalar_rgb")
    rendered, emitters = render_plane(mi, path, f'<include filename="{path.name}"/>')
    if ambient is not None:
        if emitters != len(lights) + 1:
            sys.exit(f"{path}: Mitsuba loaded {emitters} emitters, the rig has {len(lights)} and the ambient")
        # The truth: the same plane under the original map.
        original = f'<emitter type="envmap"><string name="filename" value="{map_path}"/></emitter>'
        expected, _ = render_plane(mi, path, original)
        if not close(rendered, expected, 2e-2):
            sys.exit(f"{path}: Mitsuba renders the plane under the rig as {rendered}, under the original map as {expected}")
        print(f"{path}: Mitsuba {mi.__version__} renders the plane under the rig as under the original map ({rendered} against {expected})")
        return
    if emitters != len(lights):
        sys.exit(f"{path}: Mitsuba loaded {emitters} emitters, lights.json has {len(lights)}")
    expected = [
        sum(l["irradiance"][c] * max(0.0, l["direction"][1]) for l in lights) / math.pi
        for c in range(3)
    ]
    # Mitsuba picks one emitter per sample at random: 65 536 samples leave
    # about 0.2 % of noise.
    if not close(rendered, expected, 1e-2):
        sys.exit(f"{path}: Mitsuba renders the plane {rendered}, lights.json gives {expected}")
    print(f"{path}: Mitsuba {mi.__version__} renders the lit plane as lights.json says ({rendered})")


def main():
    folder = Path(sys.argv[1])
    info = json.loads((folder / "lights.json").read_text())
    lights, ambient = info["lights"], info.get("ambient")
    check_usd(lights, folder / "rig.usda", ambient)
    check_mitsuba(lights, folder / "rig.xml", ambient, info["map"]["path"])


if __name__ == "__main__":
    main()
