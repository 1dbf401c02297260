//! The files a light set is written to: `lights.json` (fields fixed by
//! docs/design.md), a glTF rig with `KHR_lights_punctual`, and the rigs of
//! other renderers: OpenUSD (UsdLux), Mitsuba 3 and pbrt-v4. All carry
//! radiometric irradiance, as our maps hold radiance.

use std::path::{Path, PathBuf};

use glam::{Quat, Vec3};

use super::LightSet;

#[derive(Debug, thiserror::Error)]
pub enum LightsError {
    #[error("{path}: cannot write: {error}")]
    Write {
        path: PathBuf,
        error: std::io::Error,
    },
    #[error("{path}: cannot read: {error}")]
    Read {
        path: PathBuf,
        error: std::io::Error,
    },
    #[error("{path}: not a lights.json file: {error}")]
    Parse {
        path: PathBuf,
        error: serde_json::Error,
    },
    #[error("{path}: light {index} is not usable: {problem}")]
    BadLight {
        path: PathBuf,
        index: usize,
        problem: &'static str,
    },
}

/// The light's colour split as the formats want it: `intensity` the
/// largest RGB component of the irradiance, `color` the irradiance divided
/// by it (white for a black light).
fn intensity_and_color(irradiance: [f64; 3]) -> (f64, [f64; 3]) {
    let intensity = irradiance.iter().cloned().fold(0.0f64, f64::max);
    let color = if intensity > 0.0 {
        irradiance.map(|c| c / intensity)
    } else {
        [1.0; 3]
    };
    (intensity, color)
}

/// The rotation that turns +Z onto the direction toward the light: every
/// format here shines a directional light along its local -Z.
fn toward_light(direction: [f64; 3]) -> Quat {
    let toward = Vec3::new(
        direction[0] as f32,
        direction[1] as f32,
        direction[2] as f32,
    )
    .normalize();
    Quat::from_rotation_arc(Vec3::Z, toward).normalize()
}

/// Write a rig file whole or not at all.
fn write(path: &Path, text: String) -> Result<(), LightsError> {
    let error = |error| LightsError::Write {
        path: path.to_owned(),
        error,
    };
    crate::files::write_atomically(path, |tmp| std::fs::write(tmp, &text).map_err(error), error)
}

impl LightSet {
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("a light set always serialises")
    }

    pub fn write_json(&self, path: &Path) -> Result<(), LightsError> {
        write(path, self.to_json() + "\n")
    }

    /// Read a lights.json (as `mediancut lights` writes it), checking each
    /// light: a unit direction and finite, non-negative irradiance.
    pub fn read_json(path: &Path) -> Result<Self, LightsError> {
        let text = crate::files::read_regular_text(path).map_err(|error| LightsError::Read {
            path: path.to_owned(),
            error,
        })?;
        let set: LightSet = serde_json::from_str(&text).map_err(|error| LightsError::Parse {
            path: path.to_owned(),
            error,
        })?;
        for (index, l) in set.lights.iter().enumerate() {
            let bad = |problem| LightsError::BadLight {
                path: path.to_owned(),
                index,
                problem,
            };
            let length = l.direction.iter().map(|c| c * c).sum::<f64>().sqrt();
            if !(length.is_finite() && (length - 1.0).abs() < 1e-3) {
                return Err(bad("its direction is not a unit vector"));
            }
            if !l.irradiance.iter().all(|c| c.is_finite() && *c >= 0.0) {
                return Err(bad("its irradiance is not finite and non-negative"));
            }
        }
        Ok(set)
    }

    /// A glTF 2.0 document holding the lights as `KHR_lights_punctual`
    /// directional lights, one node each. A directional light shines along its
    /// node's -Z, so each node's +Z is turned onto the direction toward the
    /// light. `intensity` is the largest RGB component of the irradiance and
    /// `color` the irradiance divided by it; in glTF's units (lux) when the
    /// map's radiance is in nits.
    pub fn to_gltf(&self) -> serde_json::Value {
        use serde_json::json;
        let mut lights = Vec::new();
        let mut nodes = Vec::new();
        for (i, l) in self.lights.iter().enumerate() {
            let (intensity, color) = intensity_and_color(l.irradiance);
            // glTF lights have no size; the angular diameter rides in the
            // extras (degrees, and radians as Blender's sun `angle` is).
            lights.push(json!({
                "type": "directional",
                "name": format!("median cut light {i}"),
                "color": color,
                "intensity": intensity,
                "extras": { "angle_deg": l.angle_deg, "angle": l.angle_deg.to_radians() },
            }));
            let q = toward_light(l.direction);
            nodes.push(json!({
                "name": format!("light {i}"),
                "rotation": [q.x, q.y, q.z, q.w],
                "extensions": { "KHR_lights_punctual": { "light": i } },
            }));
        }
        if lights.is_empty() {
            // glTF has no empty arrays: a rig without lights (an engine
            // rig of a map with no sun) is a scene alone.
            return json!({
                "asset": { "version": "2.0", "generator": "mediancut" },
                "scene": 0,
                "scenes": [{ "name": "median cut light rig" }],
            });
        }
        json!({
            "asset": { "version": "2.0", "generator": "mediancut" },
            "extensionsUsed": ["KHR_lights_punctual"],
            "extensions": { "KHR_lights_punctual": { "lights": lights } },
            "scene": 0,
            "scenes": [{ "name": "median cut light rig", "nodes": (0..nodes.len()).collect::<Vec<_>>() }],
            "nodes": nodes,
        })
    }

    pub fn write_gltf(&self, path: &Path) -> Result<(), LightsError> {
        let text = serde_json::to_string_pretty(&self.to_gltf()).expect("glTF JSON serialises");
        write(path, text + "\n")
    }

    /// An OpenUSD layer (.usda): one `DistantLight` per light under one
    /// `Xform`. `inputs:normalize = true` makes `intensity x color x
    /// 2^exposure` the irradiance (illuminance) on a surface facing the
    /// light, whatever its `inputs:angle` (the angular diameter, degrees);
    /// our irradiance is also recorded as `mediancut:irradiance`.
    pub fn to_usda(&self) -> String {
        let mut out = String::from(
            "#usda 1.0\n(\n    defaultPrim = \"MedianCutRig\"\n    metersPerUnit = 1\n    upAxis = \"Y\"\n)\n\n",
        );
        out += &format!(
            "def Xform \"MedianCutRig\" (\n    doc = \"{} lights cut from {} by mediancut ({}, {})\"\n)\n{{\n",
            self.lights.len(),
            usd_string(&self.map.path),
            self.method.name(),
            self.placement.name()
        );
        if let Some(ambient) = self.engine.as_ref().map(|e| &e.ambient) {
            // UsdLux's latlong dome follows OpenEXR's latitude-longitude
            // convention, which is ours (the image centre along +Z, a
            // quarter in along +X, +Y up): only --env-rotate turns it.
            out += &format!(
                "    def DomeLight \"ambient\" (\n        doc = \"the map without its sun\"\n    )\n    {{\n        float inputs:exposure = 0\n        float inputs:intensity = {}\n        asset inputs:texture:file = @{}@\n        token inputs:texture:format = \"latlong\"\n        float xformOp:rotateY = {}\n        uniform token[] xformOpOrder = [\"xformOp:rotateY\"]\n    }}\n",
                ambient.scale,
                usd_asset(&ambient.residual),
                ambient.rotate_deg,
            );
        }
        for (i, l) in self.lights.iter().enumerate() {
            let (intensity, color) = intensity_and_color(l.irradiance);
            let q = toward_light(l.direction);
            out += &format!(
                "    def DistantLight \"light_{i}\"\n    {{\n        float inputs:angle = {}\n        color3f inputs:color = ({}, {}, {})\n        float inputs:exposure = 0\n        float inputs:intensity = {}\n        bool inputs:normalize = true\n        custom double3 mediancut:irradiance = ({}, {}, {})\n        quatf xformOp:orient = ({}, {}, {}, {})\n        uniform token[] xformOpOrder = [\"xformOp:orient\"]\n    }}\n",
                l.angle_deg,
                color[0],
                color[1],
                color[2],
                intensity,
                l.irradiance[0],
                l.irradiance[1],
                l.irradiance[2],
                q.w,
                q.x,
                q.y,
                q.z,
            );
        }
        out + "}\n"
    }

    pub fn write_usda(&self, path: &Path) -> Result<(), LightsError> {
        write(path, self.to_usda())
    }

    /// A Mitsuba 3 scene fragment: one `directional` emitter per light,
    /// `irradiance` ours, `direction` the way the light travels (away from
    /// the light). Directional emitters have no size in Mitsuba.
    pub fn to_mitsuba(&self) -> String {
        let mut out = format!(
            "<scene version=\"3.0.0\">\n    <!-- {} lights cut from {} by mediancut -->\n",
            self.lights.len(),
            xml_text(&self.map.path)
        );
        for l in &self.lights {
            let d = l.direction.map(|c| -c);
            out += &format!(
                "    <emitter type=\"directional\">\n        <vector name=\"direction\" x=\"{}\" y=\"{}\" z=\"{}\"/>\n        <rgb name=\"irradiance\" value=\"{}, {}, {}\"/>\n    </emitter>\n",
                d[0], d[1], d[2], l.irradiance[0], l.irradiance[1], l.irradiance[2]
            );
        }
        if let Some(ambient) = self.engine.as_ref().map(|e| &e.ambient) {
            // Mitsuba's envmap convention is ours: only --env-rotate turns it.
            out += &format!(
                "    <!-- the map without its sun -->\n    <emitter type=\"envmap\">\n        <string name=\"filename\" value=\"{}\"/>\n        <float name=\"scale\" value=\"{}\"/>\n        <transform name=\"to_world\"><rotate y=\"1\" angle=\"{}\"/></transform>\n    </emitter>\n",
                xml_attribute(&ambient.residual),
                ambient.scale,
                ambient.rotate_deg
            );
        }
        out + "</scene>\n"
    }

    pub fn write_mitsuba(&self, path: &Path) -> Result<(), LightsError> {
        write(path, self.to_mitsuba())
    }

    /// pbrt-v4 scene statements: one `distant` light per light, shining
    /// from `from` (toward the light) to `to` (the origin); for a distant
    /// light pbrt's `L` is the irradiance on a surface facing it.
    pub fn to_pbrt(&self) -> String {
        let mut out = format!(
            "# {} lights cut from {} by mediancut\n",
            self.lights.len(),
            self.map.path.replace('\n', " ")
        );
        for l in &self.lights {
            let d = l.direction;
            out += &format!(
                "LightSource \"distant\"\n    \"point3 from\" [ {} {} {} ]\n    \"point3 to\" [ 0 0 0 ]\n    \"rgb L\" [ {} {} {} ]\n",
                d[0], d[1], d[2], l.irradiance[0], l.irradiance[1], l.irradiance[2]
            );
        }
        if let Some(ambient) = self.engine.as_ref().map(|e| &e.ambient) {
            // pbrt-v4's image infinite light takes an equal-area square
            // image, not a latitude-longitude one: say how to make it.
            out += &format!(
                "# The map without its sun, {residual}, is the ambient light. pbrt-v4 wants it\n# equal-area: `imgtool makeequiarea {residual} --outfile ambient-equiarea.exr`, then\n# AttributeBegin\n#   Rotate {} 0 1 0\n#   LightSource \"infinite\" \"string filename\" \"ambient-equiarea.exr\" \"float scale\" [ {} ]\n# AttributeEnd\n# (imgtool's frame for that map is pbrt's; we have not checked its turn against ours)\n",
                ambient.rotate_deg,
                ambient.scale,
                residual = ambient.residual.replace('\n', " ")
            );
        }
        out
    }

    pub fn write_pbrt(&self, path: &Path) -> Result<(), LightsError> {
        write(path, self.to_pbrt())
    }
}

/// A string as a USD string literal's contents.
fn usd_string(s: &str) -> String {
    s.replace('\\', "\\\\")
        .replace('"', "\\\"")
        .replace('\n', " ")
}

impl LightSet {
    /// A Python script for Blender that builds the rig in the current
    /// scene: each light a Sun lamp (strength the largest RGB component of
    /// its irradiance, in W/m² as Blender's is; colour the rest; angle its
    /// diameter), and with an engine rig the World lit by the residual map.
    ///
    /// Our world is glTF's (+Y up, -Z forward) and Blender's is +Z up: our
    /// `(x, y, z)` is Blender's `(x, -z, y)`, as Blender's glTF importer
    /// maps it. Blender's equirectangular lookup puts the image centre
    /// along its +X and a quarter in along its +Y; ours puts them along our
    /// +Z (Blender's -Y) and +X, so the World's Mapping node turns the
    /// lookup 90 degrees about Blender's +Z, less `--env-rotate`.
    pub fn to_blender(&self) -> String {
        let suns: Vec<String> = self
            .lights
            .iter()
            .map(|l| {
                let (intensity, color) = intensity_and_color(l.irradiance);
                let d = l.direction;
                format!(
                    "    ({:?}, {intensity:?}, ({:?}, {:?}, {:?}), {:?}),\n",
                    (d[0], -d[2], d[1]),
                    color[0],
                    color[1],
                    color[2],
                    l.angle_deg.to_radians()
                )
            })
            .collect();
        let ambient = self.engine.as_ref().map(|e| &e.ambient);
        let world = match ambient {
            Some(a) => format!(
                "RESIDUAL = {:?}\nROTATE_DEG = {:?}\nSCALE = {:?}\n",
                a.residual, a.rotate_deg, a.scale
            ),
            None => "RESIDUAL = None\nROTATE_DEG = 0.0\nSCALE = 1.0\n".into(),
        };
        format!(
            r#""""The light rig of {map}, written by mediancut: {count} Sun lamp(s){and_world}.

Run it in Blender (Scripting workspace, or `blender --python rig.py`), or
import it with the bpy module and call build(). Directions are turned from
glTF's frame (+Y up) into Blender's (+Z up) as Blender's glTF importer does:
our (x, y, z) is Blender's (x, -z, y).
"""
import math
import os

import bpy
from mathutils import Vector

# (direction toward the light in Blender's frame, strength in W/m^2 (the
# irradiance's largest RGB component), colour, angular diameter in radians)
SUNS = [
{suns}]
{world}

def world_mapping(rotate_deg):
    """The Mapping node's turn (Euler XYZ, radians) that makes Blender's
    equirectangular lookup ours: its image centre looks along its +X, ours
    along our +Z (its -Y), so the lookup turns 90 degrees about +Z, less our
    rotation of the map about +Y (its +Z)."""
    return (0.0, 0.0, math.radians(90.0 - rotate_deg))


def build_world(scene, path, rotate_deg, scale, name="mediancut ambient"):
    """Light `scene` by the equirectangular map at `path` as mediancut does."""
    world = bpy.data.worlds.new(name)
    world.use_nodes = True
    nodes, links = world.node_tree.nodes, world.node_tree.links
    nodes.clear()
    coordinates = nodes.new("ShaderNodeTexCoord")
    mapping = nodes.new("ShaderNodeMapping")
    mapping.vector_type = "POINT"
    mapping.inputs["Rotation"].default_value = world_mapping(rotate_deg)
    texture = nodes.new("ShaderNodeTexEnvironment")
    texture.image = bpy.data.images.load(path, check_existing=True)
    texture.projection = "EQUIRECTANGULAR"
    texture.interpolation = "Closest"
    background = nodes.new("ShaderNodeBackground")
    background.inputs["Strength"].default_value = scale
    output = nodes.new("ShaderNodeOutputWorld")
    links.new(coordinates.outputs["Generated"], mapping.inputs["Vector"])
    links.new(mapping.outputs["Vector"], texture.inputs["Vector"])
    links.new(texture.outputs["Color"], background.inputs["Color"])
    links.new(background.outputs["Background"], output.inputs["Surface"])
    scene.world = world
    return world


def build(scene=None):
    scene = scene or bpy.context.scene
    here = os.path.dirname(os.path.abspath(__file__))
    for i, (direction, strength, color, angle) in enumerate(SUNS):
        light = bpy.data.lights.new(f"mediancut sun {{i}}", type="SUN")
        light.energy = strength
        light.color = color
        light.angle = angle
        sun = bpy.data.objects.new(f"mediancut sun {{i}}", light)
        # A Sun lamp shines along its local -Z: +Z turns toward the light.
        sun.rotation_mode = "QUATERNION"
        sun.rotation_quaternion = Vector((0.0, 0.0, 1.0)).rotation_difference(Vector(direction))
        scene.collection.objects.link(sun)
    if RESIDUAL is not None:
        build_world(scene, os.path.join(here, RESIDUAL), ROTATE_DEG, SCALE)


if __name__ == "__main__":
    build()
"#,
            map = self.map.path.replace('"', "'").replace('\n', " "),
            count = self.lights.len(),
            and_world = if ambient.is_some() {
                " and the World lit by the map without its sun"
            } else {
                ""
            },
            suns = suns.concat(),
        )
    }

    pub fn write_blender(&self, path: &Path) -> Result<(), LightsError> {
        write(path, self.to_blender())
    }
}

/// A path as a USD asset path's contents.
fn usd_asset(s: &str) -> String {
    s.replace('@', "%40").replace('\n', " ")
}

/// Text safe inside an XML attribute value.
fn xml_attribute(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('"', "&quot;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// Text safe inside an XML comment.
fn xml_text(s: &str) -> String {
    s.replace("--", "- -").replace('\n', " ")
}
