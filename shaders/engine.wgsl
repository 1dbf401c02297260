// Engine lighting: what a real-time engine draws from the engine rig
// (`lights --sun`; mediancut_gpu::engine packs `engine`), for comparison
// with the ground truth:
// - the sun, one directional light with its shadow: per camera sample one
//   direction drawn uniformly in the sun's cone (soft by its angle) and a
//   shadow ray, lit by the full BRDF;
// - diffuse ambient from the nine SH irradiance coefficients of the map
//   without the sun (docs/design.md's basis), unshadowed;
// - glossy ambient by the split sum (Karis 2013): the residual prefiltered
//   by the GGX lobe into a cube map (prefilter.wgsl), one mip a roughness,
//   times F0 A + B from the DFG table, unshadowed.
//
// `engine`: [0] the direction toward the sun and the cosine of its half
// angle; [1] its irradiance and the cube's face size; [2] the mip count,
// the DFG table's side, where the cube and the table start; from
// ENGINE_SH, the SH coefficients; then the cube's mips (six faces each, in
// cube_direction's order), then the DFG table (rows by roughness, columns
// by n . v, at texel centres).

fn engine_sh_irradiance(n: vec3f) -> vec3f {
    let b = ENGINE_SH;
    return engine[b].rgb * 0.2820948
        + engine[b + 1u].rgb * (0.4886025 * n.y)
        + engine[b + 2u].rgb * (0.4886025 * n.z)
        + engine[b + 3u].rgb * (0.4886025 * n.x)
        + engine[b + 4u].rgb * (1.0925484 * n.x * n.y)
        + engine[b + 5u].rgb * (1.0925484 * n.y * n.z)
        + engine[b + 6u].rgb * (0.3153916 * (3.0 * n.z * n.z - 1.0))
        + engine[b + 7u].rgb * (1.0925484 * n.x * n.z)
        + engine[b + 8u].rgb * (0.5462742 * (n.x * n.x - n.y * n.y));
}

// Texel (x, y) of cube face `face` at mip `mip`.
fn engine_cube_texel(mip: u32, face: u32, x: u32, y: u32) -> vec3f {
    let size = u32(engine[1].w);
    let s = size >> mip;
    // The mips before this one: sum over m < mip of 6 (size >> m)^2, which
    // is 8 (size^2 - s^2) for a power-of-two size (pack/engine.rs's
    // CubeLayout::offset).
    let offset = u32(engine[2].z) + 8u * (size * size - s * s);
    return engine[offset + (face * s + y) * s + x].rgb;
}

// The cube at mip `mip` along the map-space direction d, bilinear within
// the face (clamped at its edges).
fn engine_cube(mip: u32, d: vec3f) -> vec3f {
    let p = cube_point(d);
    let s = u32(engine[1].w) >> mip;
    let xy = clamp(p.st * f32(s) - 0.5, vec2f(0.0), vec2f(f32(s - 1u)));
    let x0 = u32(xy.x);
    let y0 = u32(xy.y);
    let x1 = min(x0 + 1u, s - 1u);
    let y1 = min(y0 + 1u, s - 1u);
    let f = xy - vec2f(f32(x0), f32(y0));
    let top = mix(engine_cube_texel(mip, p.face, x0, y0), engine_cube_texel(mip, p.face, x1, y0), f.x);
    let bottom = mix(engine_cube_texel(mip, p.face, x0, y1), engine_cube_texel(mip, p.face, x1, y1), f.x);
    return mix(top, bottom, f.y);
}

// The prefiltered residual along world direction r for `roughness`:
// linear between the two mips around roughness x (mips - 1).
fn engine_prefiltered(r: vec3f, roughness: f32) -> vec3f {
    let mips = u32(engine[2].x);
    let level = clamp(roughness, 0.0, 1.0) * f32(mips - 1u);
    let m0 = min(u32(level), mips - 1u);
    let m1 = min(m0 + 1u, mips - 1u);
    let d = map_from_world(r);
    return mix(engine_cube(m0, d), engine_cube(m1, d), level - f32(m0)) * params.env_scale;
}

// (A, B) of the split sum at n . v and roughness, bilinear in the table.
fn engine_dfg(n_dot_v: f32, roughness: f32) -> vec2f {
    let n = u32(engine[2].y);
    let base = u32(engine[2].w);
    let xy = clamp(vec2f(n_dot_v, roughness) * f32(n) - 0.5, vec2f(0.0), vec2f(f32(n - 1u)));
    let x0 = u32(xy.x);
    let y0 = u32(xy.y);
    let x1 = min(x0 + 1u, n - 1u);
    let y1 = min(y0 + 1u, n - 1u);
    let f = xy - vec2f(f32(x0), f32(y0));
    let top = mix(engine[base + y0 * n + x0].xy, engine[base + y0 * n + x1].xy, f.x);
    let bottom = mix(engine[base + y1 * n + x0].xy, engine[base + y1 * n + x1].xy, f.x);
    return mix(top, bottom, f.y);
}

fn engine_radiance(at: ShadePoint, shadow_rays: ptr<function, u32>) -> vec3f {
    let surface = at.surface;
    let n = surface.normal;
    var radiance = vec3f(0.0);
    // The sun, soft-shadowed.
    let sun = engine[0];
    let sun_irradiance = engine[1].rgb;
    if (any(sun_irradiance > vec3f(0.0))) {
        var rng = pcg_hash(at.rng ^ 0x5bd1e995u);
        let cos_t = 1.0 - rng_next(&rng) * (1.0 - sun.w);
        let sin_t = sqrt(max(0.0, 1.0 - cos_t * cos_t));
        let phi = 2.0 * PI * rng_next(&rng);
        let l = from_local(basis_about(sun.xyz), vec3f(sin_t * cos(phi), sin_t * sin(phi), cos_t));
        let cos_l = dot(n, l);
        if (cos_l > 0.0) {
            *shadow_rays += 1u;
            if (!occluded(surface.origin, l, 0.0, T_INF)) {
                radiance += brdf(surface, l) * sun_irradiance * cos_l;
            }
        }
    }
    // The ambient, unshadowed.
    let irradiance = max(engine_sh_irradiance(n), vec3f(0.0));
    if (surface.model == MODEL_LAMBERTIAN) {
        return radiance + surface.albedo * INV_PI * irradiance;
    }
    let n_dot_v = clamp(dot(n, surface.view), 1e-4, 1.0);
    let ab = engine_dfg(n_dot_v, surface.roughness);
    // The dielectric's layer (KHR_materials_ior and _specular's f0 and
    // weight) and the metal's, each by the split sum, mixed by metallic.
    let s = surface.dielectric.w;
    let layer = s * (surface.dielectric.rgb * ab.x + ab.y);
    let specular = mix(layer, surface.albedo * ab.x + ab.y, surface.metallic);
    let diffuse = surface.albedo * (1.0 - surface.metallic) * (vec3f(1.0) - layer);
    let r = reflect(-surface.view, n);
    return radiance + diffuse * INV_PI * irradiance + specular * engine_prefiltered(r, surface.roughness);
}
