// The surface a camera ray hit: position, shading normal (interpolated,
// normal-mapped), material parameters from factors and textures.

struct Surface {
    // Where shadow rays start: the hit point moved off the surface along the
    // geometric normal, on the side the camera ray came from.
    origin: vec3f,
    // Shading normal, facing the incoming ray.
    normal: vec3f,
    // Base colour (the Lambertian albedo).
    albedo: vec3f,
    // Unit vector toward the camera.
    view: vec3f,
    model: u32,
    metallic: f32,
    roughness: f32,
    // Emitted radiance toward the camera.
    emission: vec3f,
    // The dielectric's f0 (RGB) and specular weight (Material.dielectric).
    dielectric: vec4f,
}

fn surface_at(hit: Hit, incoming: vec3f) -> Surface {
    let tri = triangle_at(hit.triangle);
    let sh = shading_at(hit.triangle);
    let b0 = 1.0 - hit.b1 - hit.b2;
    let p = tri.v0 + hit.b1 * tri.e1 + hit.b2 * tri.e2;
    let ng_file = normalize(cross(tri.e1, tri.e2));
    // Whether the ray sees the triangle's back face.
    let back = dot(ng_file, incoming) > 0.0;
    let ng = select(ng_file, -ng_file, back);
    var ns = ng;
    if (sh.flat_shaded == 0u) {
        let n = b0 * sh.n0 + hit.b1 * sh.n1 + hit.b2 * sh.n2;
        if (dot(n, n) > 0.0) {
            ns = normalize(n);
        }
        if (dot(ns, incoming) > 0.0) {
            ns = -ns;
        }
    }
    let m = material_at(tri.material);
    let uv = b0 * sh.uv0 + hit.b1 * sh.uv1 + hit.b2 * sh.uv2;
    // Texture filtering by ray cones (Akenine-Moller et al., "Texture Level
    // of Detail Strategies for Real-Time Ray Tracing", 2019): the camera
    // ray's cone is params.texture_cone x t across, stretched by 1 / |cos|
    // on the surface, and sqrt(uv area / world area) converts that length
    // to texture coordinates; each texture adds its own size.
    let uv_area = abs(cross(vec3f(sh.uv1 - sh.uv0, 0.0), vec3f(sh.uv2 - sh.uv0, 0.0)).z);
    let world_area = length(cross(tri.e1, tri.e2));
    var footprint = NO_FOOTPRINT;
    if (uv_area > 0.0 && world_area > 0.0 && params.texture_cone > 0.0) {
        let cos_i = max(abs(dot(ng_file, incoming)), 1e-3);
        footprint = log2(params.texture_cone * hit.t / cos_i) + 0.5 * log2(uv_area / world_area);
    }
    if (m.normal_texture != NO_HIT && dot(sh.t0.xyz, sh.t0.xyz) > 0.0) {
        ns = normal_mapped(sh, vec3f(b0, hit.b1, hit.b2), m, uv, footprint, ng_file, back, incoming, ng);
    }
    var albedo = m.base_color.rgb;
    if (m.texture != NO_HIT) {
        albedo *= sample_texture_footprint(m.texture, uv, footprint).rgb;
    }
    if (sh.colored != 0u) {
        albedo *= vertex_color(sh, vec3f(b0, hit.b1, hit.b2)).rgb;
    }
    var metallic = m.metallic;
    var roughness = m.roughness;
    if (m.metallic_roughness_texture != NO_HIT) {
        let mr = sample_texture_footprint(m.metallic_roughness_texture, uv, footprint);
        metallic *= mr.b;
        roughness *= mr.g;
    }
    var emission = m.emissive.rgb;
    if (m.emissive_texture != NO_HIT) {
        emission *= sample_texture_footprint(m.emissive_texture, uv, footprint).rgb;
    }
    let scale = max(max(abs(p.x), abs(p.y)), abs(p.z));
    let offset = params.ray_epsilon + 4e-7 * scale;
    return Surface(p + ng * offset, ns, albedo, -incoming, m.model, clamp(metallic, 0.0, 1.0), clamp(roughness, 0.0, 1.0), emission, m.dielectric);
}

// The shading normal from a material's normal texture (glTF: tangent-space
// normal = (2 texel - 1) x (scale, scale, 1), in the frame of the
// interpolated normal N, tangent T (made orthogonal to N) and bitangent
// cross(N, T) w), on the side the ray came from. A mapped normal that
// faces away from the viewer would shade black: the geometric normal
// `fallback` is used there instead.
fn normal_mapped(sh: Shading, b: vec3f, m: Material, uv: vec2f, footprint: f32, ng_file: vec3f, back: bool, incoming: vec3f, fallback: vec3f) -> vec3f {
    var n = ng_file;
    if (sh.flat_shaded == 0u) {
        let v = b.x * sh.n0 + b.y * sh.n1 + b.z * sh.n2;
        if (dot(v, v) > 0.0) {
            n = normalize(v);
        }
    }
    let t4 = b.x * sh.t0 + b.y * sh.t1 + b.z * sh.t2;
    var t = t4.xyz - n * dot(n, t4.xyz);
    if (dot(t, t) <= 1e-12) {
        return fallback;
    }
    t = normalize(t);
    let bitangent = cross(n, t) * select(-1.0, 1.0, sh.t0.w >= 0.0);
    let c = sample_texture_footprint(m.normal_texture, uv, footprint).xyz * 2.0 - 1.0;
    let v = t * (c.x * m.normal_scale) + bitangent * (c.y * m.normal_scale) + n * c.z;
    // A texel blend (or a scale of 0 on a flat texel) can cancel to nothing.
    if (dot(v, v) <= 1e-12) {
        return fallback;
    }
    var mapped = normalize(v);
    if (back) {
        mapped = -mapped;
    }
    if (dot(mapped, incoming) >= 0.0) {
        return fallback;
    }
    return mapped;
}
