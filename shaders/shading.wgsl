// What both lighting kernels share: the frame's parameters, camera rays,
// surfaces (normals, albedo from materials and textures), the environment
// map (background lookups and importance sampling) and accumulation.

struct Params {
    // Camera: rays are forward + ndc.x * right + ndc.y * up, where right and
    // up are pre-scaled by tan(yfov / 2) (and the aspect ratio).
    eye: vec3f,
    width: u32,
    right: vec3f,
    height: u32,
    up: vec3f,
    // This dispatch covers rows row_offset .. row_offset + rows ...
    row_offset: u32,
    forward: vec3f,
    // ... and samples first_sample .. first_sample + samples of each pixel.
    first_sample: u32,
    // Columns of the rotation taking map-space directions to world space.
    world_from_map_x: vec4f,
    world_from_map_y: vec4f,
    world_from_map_z: vec4f,
    env_width: u32,
    env_height: u32,
    light_count: u32,
    rows: u32,
    env_scale: f32,
    // Integral of the sampling weights (luminance x sin theta) over [0,1]^2.
    env_integral: f32,
    // Shadow rays start this far along the geometric normal (plus a part
    // relative to the hit point's magnitude).
    ray_epsilon: f32,
    samples: u32,
    seed: u32,
    // Median cut: this dispatch sums lights light_offset .. light_end. The
    // dispatch with light_offset 0 also adds the background and coverage.
    light_offset: u32,
    light_end: u32,
    // Interleaved sampling: each sample evaluates every light_interleave-th
    // light (see median_cut.wgsl); 1 evaluates all.
    light_interleave: u32,
    // A struct member of a uniform block: 16-byte aligned.
    env_layout: EnvLayout,
    // Environment mode: 1 adds BRDF sampling, combined with the map's by MIS.
    mis: u32,
    // The side of the map's sampling cells in texels (EnvSampler): the
    // tables and the strata count cells of env_cell x env_cell texels.
    env_cell: u32,
    // Which looks at each ray hit some material needs (accept_hit): 1 alpha
    // (every ray), 2 single-sided (camera rays).
    surface_tests: u32,
    // Median cut: 1 takes the specular lobe from BRDF samples of the map.
    specular_map: u32,
    // Invocation row r shades row row_offset + (r x row_stride) mod rows
    // (pixel_index; mediancut_gpu::plan::row_stride).
    row_stride: u32,
    // The width of a camera ray's cone per unit distance, for texture
    // filtering (surface_at): a pixel's angle, at any number of samples (a
    // footprint that shrank with more samples, as pbrt's differentials do,
    // would make renders of different spp converge to different images,
    // and the median cut study compare texture filters, not lighting).
    texture_cone: f32,
    _pad1: u32,
    _pad2: u32,
}

// Where the sampling tables start in `env`, in elements (computed once, by
// mediancut_gpu::pack): alias tables of (threshold, alias) pairs over the
// rows and within each row (the alias an integer stored as an f32 value),
// and the cells' weights.
struct EnvLayout {
    marginal_alias: u32,
    conditional_alias: u32,
    conditional_func: u32,
    _pad0: u32,
}

// Per-triangle shading attributes, in BVH order.
struct Shading {
    n0: vec3f,
    // 1 when the triangle has no vertex normals (flat shading).
    flat_shaded: u32,
    n1: vec3f,
    _pad0: u32,
    n2: vec3f,
    _pad1: u32,
    uv0: vec2f,
    uv1: vec2f,
    uv2: vec2f,
    _pad2: vec2f,
    // Tangents, w the bitangent's sign (B = cross(N, T) w); zero for none.
    t0: vec4f,
    t1: vec4f,
    t2: vec4f,
}

struct Material {
    base_color: vec4f,
    // Index of the texture, NO_HIT for none.
    texture: u32,
    // MODEL_LAMBERTIAN or MODEL_METALLIC_ROUGHNESS.
    model: u32,
    metallic: f32,
    roughness: f32,
    // The metallic-roughness texture (B metallic, G roughness), NO_HIT for none.
    metallic_roughness_texture: u32,
    // The emissive texture (sRGB), NO_HIT for none.
    emissive_texture: u32,
    // The normal texture (linear, tangent space), NO_HIT for none, and its scale.
    normal_texture: u32,
    normal_scale: f32,
    // Emitted radiance, linear RGB.
    emissive: vec4f,
    // ALPHA_OPAQUE, ALPHA_MASK (at alpha_cutoff) or ALPHA_BLEND.
    alpha_mode: u32,
    alpha_cutoff: f32,
    // 0: camera rays pass through back faces (glTF's back-face culling).
    double_sided: u32,
    _pad2: u32,
}

const ALPHA_OPAQUE: u32 = 0u;
const ALPHA_MASK: u32 = 1u;
const ALPHA_BLEND: u32 = 2u;

const MODEL_LAMBERTIAN: u32 = 0u;
const MODEL_METALLIC_ROUGHNESS: u32 = 1u;

struct Light {
    // Unit vector toward the light, world space.
    direction: vec3f,
    // Stratified mode: where the region's alias tables start in `strata`.
    tables: u32,
    irradiance: vec3f,
    // Stratified mode: the region's share of the map's sampling weight
    // (luminance x sin theta), the probability that sample_environment
    // lands in it.
    mass: f32,
    // The region: x0, y0, x1, y1 in sampling cells (stratified mode, the
    // one reader; upload_lights leaves it in map texels, unread).
    region: vec4u,
}

// rays: [0] and [1] are the low and high words of the shadow ray count.
struct Accumulator {
    rays: array<atomic<u32>, 4>,
    pixels: array<vec4f>,
}

@group(0) @binding(0) var<uniform> params: Params;
// Each triangle's Shading (eight RGBA32Uint texels, SHADING_ROW a row) and
// each Material (five texels, MATERIAL_ROW a row), in read-only storage
// textures as the triangles are (common.wgsl; the layout is
// mediancut_gpu::layout::shading_texels and material_texels).
@group(0) @binding(3) var shading: texture_storage_2d<rgba32uint, read>;
@group(0) @binding(4) var materials: texture_storage_2d<rgba32uint, read>;
const SHADING_ROW: u32 = 512u;
const MATERIAL_ROW: u32 = 512u;

// Texel k of record i in a texture of records of `stride` texels,
// `per_row` records a row.
fn record_texel(t: texture_storage_2d<rgba32uint, read>, i: u32, per_row: u32, stride: u32, k: u32) -> vec4u {
    return textureLoad(t, vec2u(stride * (i % per_row) + k, i / per_row));
}

fn shading_at(i: u32) -> Shading {
    var t: array<vec4u, 8>;
    for (var k = 0u; k < 8u; k++) {
        t[k] = record_texel(shading, i, SHADING_ROW, 8u, k);
    }
    return Shading(
        bitcast<vec3f>(t[0].xyz), t[0].w, bitcast<vec3f>(t[1].xyz), t[1].w,
        bitcast<vec3f>(t[2].xyz), t[2].w, bitcast<vec2f>(t[3].xy), bitcast<vec2f>(t[3].zw),
        bitcast<vec2f>(t[4].xy), bitcast<vec2f>(t[4].zw),
        bitcast<vec4f>(t[5]), bitcast<vec4f>(t[6]), bitcast<vec4f>(t[7]),
    );
}

fn material_at(i: u32) -> Material {
    var t: array<vec4u, 5>;
    for (var k = 0u; k < 5u; k++) {
        t[k] = record_texel(materials, i, MATERIAL_ROW, 5u, k);
    }
    return Material(
        bitcast<vec4f>(t[0]), t[1].x, t[1].y, bitcast<f32>(t[1].z), bitcast<f32>(t[1].w),
        t[2].x, t[2].y, t[2].z, bitcast<f32>(t[2].w), bitcast<vec4f>(t[3]),
        t[4].x, bitcast<f32>(t[4].y), t[4].z, t[4].w,
    );
}

// For texture t, a header of TEXTURE_HEADER_WORDS words at 11t: texel
// offset, width, height, wrap_s | wrap_t << 16 (| linear << 31), its
// KHR_texture_transform as six f32 bits (row-major 2x3), and its mip level
// count; the texels (packed RGBA8) of each level in turn follow the headers
// (mediancut_core::scene::Texture::mip_chain).
@group(0) @binding(5) var<storage, read> textures: array<u32>;
const TEXTURE_HEADER_WORDS: u32 = 11u;
// The map's sampling tables, at the offsets of params.env_layout.
@group(0) @binding(6) var<storage, read> env: array<f32>;
// The map's texels, RGBA f32 (a read-only storage texture, as the triangles
// are in common.wgsl; a texture because an 8K map is 512 MiB, more than
// one storage binding holds on many adapters).
@group(0) @binding(11) var env_texels: texture_storage_2d<rgba32float, read>;
@group(0) @binding(7) var<storage, read> lights: array<Light>;
@group(0) @binding(8) var<storage, read_write> accumulator: Accumulator;
// Stratified mode: for each region, from lights[k].tables, the alias
// table over its rows of the sampling weight inside it (rows entries),
// then each row's alias table over the region's columns (columns entries
// each); an entry is two f32 as in `env` (sample_alias).
@group(0) @binding(9) var<storage, read> strata: array<f32>;

struct CameraRay {
    origin: vec3f,
    direction: vec3f,
}

// A camera ray through pixel (x, y), jittered uniformly within it (box filter).
fn camera_ray(x: u32, y: u32, rng: ptr<function, u32>) -> CameraRay {
    let jx = rng_next(rng);
    let jy = rng_next(rng);
    let ndc_x = 2.0 * (f32(x) + jx) / f32(params.width) - 1.0;
    let ndc_y = 1.0 - 2.0 * (f32(y) + jy) / f32(params.height);
    let d = normalize(params.forward + ndc_x * params.right + ndc_y * params.up);
    return CameraRay(params.eye, d);
}

fn world_from_map(d: vec3f) -> vec3f {
    return d.x * params.world_from_map_x.xyz + d.y * params.world_from_map_y.xyz + d.z * params.world_from_map_z.xyz;
}

fn map_from_world(d: vec3f) -> vec3f {
    return vec3f(dot(d, params.world_from_map_x.xyz), dot(d, params.world_from_map_y.xyz), dot(d, params.world_from_map_z.xyz));
}

fn env_texel(x: u32, y: u32) -> vec3f {
    return textureLoad(env_texels, vec2u(x, y)).rgb * params.env_scale;
}

// The radiance a ray leaving the scene sees (nearest texel: the piecewise
// constant map that both lightings integrate).
fn background(direction_world: vec3f) -> vec3f {
    let t = map_texel(direction_world);
    return env_texel(t.x, t.y);
}

// The background a camera ray sees: the map filtered bilinearly between
// texel centres (longitude wraps, latitude clamps), so that it does not
// look blocky. Only what the camera sees: the lighting integrates the
// piecewise-constant map (`background`).
fn background_seen(direction_world: vec3f) -> vec3f {
    let uv = direction_to_uv(map_from_world(direction_world));
    let w = i32(params.env_width);
    let h = i32(params.env_height);
    let x = uv.x * f32(w) - 0.5;
    let y = clamp(uv.y * f32(h) - 0.5, 0.0, f32(h - 1));
    let x0 = floor(x);
    let y0 = floor(y);
    let fx = x - x0;
    let fy = y - y0;
    let i0 = u32((i32(x0) % w + w) % w);
    let i1 = u32((i32(x0) + 1 + w) % w);
    let j0 = u32(y0);
    let j1 = u32(min(i32(y0) + 1, h - 1));
    let top = mix(env_texel(i0, j0), env_texel(i1, j0), fx);
    let bottom = mix(env_texel(i0, j1), env_texel(i1, j1), fx);
    return mix(top, bottom, fy);
}

// The map texel a world direction falls in, and its v coordinate.
struct MapTexel {
    x: u32,
    y: u32,
    v: f32,
}

fn map_texel(direction_world: vec3f) -> MapTexel {
    let uv = direction_to_uv(map_from_world(direction_world));
    let x = u32(clamp(i32(uv.x * f32(params.env_width)), 0, i32(params.env_width) - 1));
    let y = u32(clamp(i32(uv.y * f32(params.env_height)), 0, i32(params.env_height) - 1));
    return MapTexel(x, y, uv.y);
}

struct EnvSample {
    direction: vec3f,
    // Solid-angle density; 0 where the mapping is singular.
    pdf: f32,
    radiance: vec3f,
}

// Draw a piece of an alias table of n entries from `base` in `env`
// (mediancut_core::distribution::AliasTable::sample): u.x picks the column,
// u.y keeps it or takes its alias. Returns the piece and where u.x fell
// within its column, uniform in [0, 1).
fn sample_alias(base: u32, n: u32, u: vec2f) -> vec2f {
    let i = alias_column(n, u.x);
    return alias_draw(n, u, i, vec2f(env[base + 2u * i], env[base + 2u * i + 1u]));
}

// As sample_alias, from a table in `strata` (stratified mode's regions).
fn sample_stratum_alias(base: u32, n: u32, u: vec2f) -> vec2f {
    let i = alias_column(n, u.x);
    return alias_draw(n, u, i, vec2f(strata[base + 2u * i], strata[base + 2u * i + 1u]));
}

// The column of an alias table of n that x in [0, 1) falls in.
fn alias_column(n: u32, x: f32) -> u32 {
    return min(u32(x * f32(n)), n - 1u);
}

// The draw of sample_alias, given column i's entry (threshold, alias).
fn alias_draw(n: u32, u: vec2f, i: u32, entry: vec2f) -> vec2f {
    let x = u.x * f32(n);
    let piece = select(u32(entry.y), i, u.y < entry.x);
    return vec2f(f32(piece), clamp(x - f32(i), 0.0, 0.99999994));
}

// Draw a direction from the luminance x sin(theta) distribution over the
// map's cells: the row by the row weights, the cell within the row by its
// weight (alias tables from mediancut_gpu::pack, built from the same
// weights as pbrt's PiecewiseConstant2D, so the density is map_pdf_uv's),
// then uniformly within the cell. Four numbers from `rng`: an alias draw
// reads one (threshold, alias) pair, where inverting the two CDFs took ~20
// dependent reads a sample.
fn sample_environment(rng: ptr<function, u32>) -> EnvSample {
    let w = params.env_width / params.env_cell;
    let h = params.env_height / params.env_cell;
    let tables = params.env_layout;
    let row_draw = sample_alias(tables.marginal_alias, h, vec2f(rng_next(rng), rng_next(rng)));
    let row = u32(row_draw.x);
    let col_draw = sample_alias(tables.conditional_alias + 2u * row * w, w, vec2f(rng_next(rng), rng_next(rng)));
    let col = u32(col_draw.x);
    // Within the cell: where u.x fell within its alias-table column in each
    // of the two draws, uniform and independent of the cell chosen.
    let uu = min((f32(col) + col_draw.y) / f32(w), 0.99999994);
    let v = min((f32(row) + row_draw.y) / f32(h), 0.99999994);
    return env_sample(row, col, uu, v, map_pdf_uv(row, col));
}

// The solid-angle density with which sample_environment draws the world
// direction d (0 at the poles, where the mapping is singular).
fn environment_pdf(direction_world: vec3f) -> f32 {
    let t = map_texel(direction_world);
    let sin_theta = sin(PI * t.v);
    if (sin_theta <= 0.0) {
        return 0.0;
    }
    return map_pdf_uv(t.y / params.env_cell, t.x / params.env_cell) / (2.0 * PI * PI * sin_theta);
}

// The (u, v) density of sample_environment in sampling cell (row, col).
fn map_pdf_uv(row: u32, col: u32) -> f32 {
    if (params.env_integral > 0.0) {
        let columns = params.env_width / params.env_cell;
        return env[params.env_layout.conditional_func + row * columns + col] / params.env_integral;
    }
    return 1.0;
}

// A sample at map coordinates (uu, v) in sampling cell (row, col) with
// (u, v) density pdf_uv: the one change of coordinates, dOmega = 2 pi^2
// sin(theta) du dv. Its radiance is the texel at (uu, v), kept inside the
// cell against rounding (with cells of one texel, the texel (col, row)).
fn env_sample(row: u32, col: u32, uu: f32, v: f32, pdf_uv: f32) -> EnvSample {
    let sin_theta = sin(PI * v);
    var pdf = 0.0;
    if (sin_theta > 0.0) {
        pdf = pdf_uv / (2.0 * PI * PI * sin_theta);
    }
    let direction = world_from_map(uv_to_direction(vec2f(uu, v)));
    let k = params.env_cell;
    let x = clamp(u32(uu * f32(params.env_width)), col * k, col * k + k - 1u);
    let y = clamp(u32(v * f32(params.env_height)), row * k, row * k + k - 1u);
    return EnvSample(direction, pdf, env_texel(x, y));
}

// Draw a direction inside a light's region from the map's distribution
// restricted to it (stratified mode): the row from the region's alias
// table over its rows, the column from that row's table over the region's
// columns (mediancut_gpu::pack, after lights[k].tables), each in O(1) as
// sample_environment draws. The texel's probability is then weight /
// region weight, so pdf_uv = map_pdf_uv / light.mass.
fn sample_region(light: Light, u: vec4f) -> EnvSample {
    let w = params.env_width / params.env_cell;
    let h = params.env_height / params.env_cell;
    let r = light.region;
    let rows = r.w - r.y;
    let columns = r.z - r.x;
    let row_draw = sample_stratum_alias(light.tables, rows, u.xy);
    let i = u32(row_draw.x);
    let row = r.y + i;
    let col_draw = sample_stratum_alias(light.tables + 2u * (rows + i * columns), columns, u.zw);
    let col = r.x + u32(col_draw.x);
    let uu = min((f32(col) + col_draw.y) / f32(w), 0.99999994);
    let v = min((f32(row) + row_draw.y) / f32(h), 0.99999994);
    return env_sample(row, col, uu, v, map_pdf_uv(row, col) / light.mass);
}

fn srgb_to_linear(c: f32) -> f32 {
    if (c <= 0.04045) {
        return c / 12.92;
    }
    return pow((c + 0.055) / 1.055, 2.4);
}

// A packed RGBA8 texel as linear RGBA; colour decoded from sRGB unless linear.
fn decode_texel(t: u32, linear: bool) -> vec4f {
    let c = unpack4x8unorm(t);
    if (linear) {
        return c;
    }
    return vec4f(srgb_to_linear(c.x), srgb_to_linear(c.y), srgb_to_linear(c.z), c.w);
}

fn wrap_index(i: i32, n: u32, mode: u32) -> u32 {
    let ni = i32(n);
    if (mode == 1u) {
        return u32(clamp(i, 0, ni - 1));
    }
    if (mode == 2u) {
        let period = 2 * ni;
        let m = ((i % period) + period) % period;
        return u32(select(period - 1 - m, m, m < ni));
    }
    return u32(((i % ni) + ni) % ni);
}

// Bilinear lookup of linear colour in the full-resolution image, as
// mediancut_core::scene::Texture::sample (the alpha tests of camera and
// shadow rays).
fn sample_texture(t: u32, uv: vec2f) -> vec4f {
    return sample_texture_footprint(t, uv, NO_FOOTPRINT);
}

// A footprint that selects the full-resolution image.
const NO_FOOTPRINT: f32 = -1e30;

// Trilinear lookup between the mip levels around the level of detail of a
// footprint of `footprint_log2` (log2 of the length in texture coordinates a
// ray cone spans, see surface_at), as Texture::sample_footprint.
fn sample_texture_footprint(t: u32, uv: vec2f, footprint_log2: f32) -> vec4f {
    let header = TEXTURE_HEADER_WORDS * t;
    var offset = textures[header];
    var w = textures[header + 1u];
    var h = textures[header + 2u];
    let wrap = textures[header + 3u];
    let m0 = bitcast<vec3f>(vec3u(textures[header + 4u], textures[header + 5u], textures[header + 6u]));
    let m1 = bitcast<vec3f>(vec3u(textures[header + 7u], textures[header + 8u], textures[header + 9u]));
    let levels = textures[header + 10u];
    let st = vec2f(dot(m0, vec3f(uv, 1.0)), dot(m1, vec3f(uv, 1.0)));
    let det = abs(m0.x * m1.y - m0.y * m1.x);
    let lod = footprint_log2 + 0.5 * log2(max(f32(w) * f32(h) * det, 1e-30));
    if (!(lod > 0.0) || levels <= 1u) {
        return bilinear(offset, w, h, wrap, st);
    }
    let l = min(lod, f32(levels - 1u));
    let l0 = u32(floor(l));
    for (var k = 0u; k < l0; k++) {
        offset += w * h;
        w = max(w / 2u, 1u);
        h = max(h / 2u, 1u);
    }
    let a = bilinear(offset, w, h, wrap, st);
    if (l0 + 1u >= levels) {
        return a;
    }
    let b = bilinear(offset + w * h, max(w / 2u, 1u), max(h / 2u, 1u), wrap, st);
    return mix(a, b, l - f32(l0));
}

// Bilinear lookup in one level: w x h texels from `offset`.
fn bilinear(offset: u32, w: u32, h: u32, wrap: u32, st: vec2f) -> vec4f {
    let x = st.x * f32(w) - 0.5;
    let y = st.y * f32(h) - 0.5;
    let x0 = floor(x);
    let y0 = floor(y);
    let fx = x - x0;
    let fy = y - y0;
    let ix = i32(x0);
    let iy = i32(y0);
    let i0 = wrap_index(ix, w, wrap & 0xffffu);
    let i1 = wrap_index(ix + 1, w, wrap & 0xffffu);
    let j0 = wrap_index(iy, h, (wrap >> 16u) & 0x7fffu);
    let j1 = wrap_index(iy + 1, h, (wrap >> 16u) & 0x7fffu);
    // Bit 31 of the wrap word: linear texels (mediancut_gpu::pack).
    let linear = (wrap >> 31u) != 0u;
    let t00 = decode_texel(textures[offset + j0 * w + i0], linear);
    let t10 = decode_texel(textures[offset + j0 * w + i1], linear);
    let t01 = decode_texel(textures[offset + j1 * w + i0], linear);
    let t11 = decode_texel(textures[offset + j1 * w + i1], linear);
    return mix(mix(t00, t10, fx), mix(t01, t11, fx), fy);
}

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
    return Surface(p + ng * offset, ns, albedo, -incoming, m.model, clamp(metallic, 0.0, 1.0), clamp(roughness, 0.0, 1.0), emission);
}

// The tests (params.surface_tests bits) that concern a camera ray, or a shadow ray.
fn surface_tests_for(camera: bool) -> u32 {
    return select(1u, 3u, camera);
}

// Whether a ray of this kind may skip accept_hit altogether (the
// traversal can then treat every triangle as opaque).
fn all_opaque(camera: bool) -> bool {
    return (params.surface_tests & surface_tests_for(camera)) == 0u;
}

// The random stream of BLEND's stochastic opacity: set for each camera
// sample, so that its camera ray and shadow rays draw afresh each sample.
var<private> opacity_salt: u32;

// Whether a ray stops at a hit on `triangle` (barycentrics b1, b2) going
// along `direction`, called by the traversal (bvh.wgsl, ray_query.wgsl) for
// each hit it finds: a MASK material's cut-outs (alpha = factor x texture
// below the cutoff) let every ray through; a BLEND material stops a ray
// with probability alpha (so that samples average to its coverage and
// shadows pass 1 - alpha of the light); a single-sided material's back
// face lets camera rays through (it still casts shadows).
fn accept_hit(triangle: u32, b1: f32, b2: f32, direction: vec3f, camera: bool) -> bool {
    if ((params.surface_tests & surface_tests_for(camera)) == 0u) {
        return true;
    }
    let tri = triangle_at(triangle);
    let m = material_at(tri.material);
    if (camera && m.double_sided == 0u && dot(cross(tri.e1, tri.e2), direction) > 0.0) {
        return false;
    }
    if (m.alpha_mode == ALPHA_OPAQUE) {
        return true;
    }
    let sh = shading_at(triangle);
    var alpha = m.base_color.a;
    if (m.texture != NO_HIT) {
        alpha *= sample_texture(m.texture, (1.0 - b1 - b2) * sh.uv0 + b1 * sh.uv1 + b2 * sh.uv2).a;
    }
    if (m.alpha_mode == ALPHA_MASK) {
        return alpha >= m.alpha_cutoff;
    }
    let u = f32(pcg_hash(opacity_salt ^ pcg_hash(triangle ^ pcg_hash(bitcast<u32>(b1)))) >> 8u) * (1.0 / 16777216.0);
    return u < alpha;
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

// -- The glTF metallic-roughness BRDF: the WGSL twin of mediancut_core::brdf
// (the specification's normative form; tests compare the two). --

const ALPHA_MIN: f32 = 1e-3;
const DIELECTRIC_F0: f32 = 0.04;

fn schlick(f0: vec3f, cos_theta: f32) -> vec3f {
    return f0 + (vec3f(1.0) - f0) * pow(clamp(1.0 - cos_theta, 0.0, 1.0), 5.0);
}

fn ggx_d(n_dot_h: f32, alpha: f32) -> f32 {
    if (n_dot_h <= 0.0) {
        return 0.0;
    }
    let a2 = alpha * alpha;
    let t = n_dot_h * n_dot_h * (a2 - 1.0) + 1.0;
    return a2 / (PI * t * t);
}

// The height-correlated Smith visibility G2 / (4 n.l n.v).
fn smith_v(n_dot_l: f32, n_dot_v: f32, alpha: f32) -> f32 {
    let a2 = alpha * alpha;
    let gv = n_dot_l * sqrt(n_dot_v * n_dot_v * (1.0 - a2) + a2);
    let gl = n_dot_v * sqrt(n_dot_l * n_dot_l * (1.0 - a2) + a2);
    let d = gv + gl;
    return select(0.0, 0.5 / d, d > 0.0);
}

// f(v, l) at a surface, for a unit l toward the light (the caller
// multiplies by n . l): Lambertian albedo / pi, or
// mix(fresnel_mix(dielectric), conductor, metallic).
fn brdf(surface: Surface, l: vec3f) -> vec3f {
    if (surface.model == MODEL_LAMBERTIAN) {
        return surface.albedo * INV_PI;
    }
    let n = surface.normal;
    let v = surface.view;
    let n_dot_l = dot(n, l);
    let n_dot_v = dot(n, v);
    if (n_dot_l <= 0.0 || n_dot_v <= 0.0) {
        return vec3f(0.0);
    }
    let h = normalize(v + l);
    let v_dot_h = max(dot(v, h), 0.0);
    let alpha = max(surface.roughness * surface.roughness, ALPHA_MIN);
    let specular = ggx_d(dot(n, h), alpha) * smith_v(n_dot_l, n_dot_v, alpha);
    let metal = specular * schlick(surface.albedo, v_dot_h);
    let fr = schlick(vec3f(DIELECTRIC_F0), v_dot_h).x;
    let dielectric = (1.0 - fr) * surface.albedo * INV_PI + vec3f(fr * specular);
    return mix(dielectric, metal, surface.metallic);
}

// -- Sampling the BRDF: the WGSL twin of MetallicRoughness::sample / pdf.
// The diffuse lobe by cosine, the specular lobe by the GGX distribution of
// visible normals (Heitz 2018), chosen with specular_probability. --

// An orthonormal basis (t, b, n) about the unit vector n (Duff et al. 2017).
struct Basis {
    t: vec3f,
    b: vec3f,
    n: vec3f,
}

fn basis_about(n: vec3f) -> Basis {
    let sign = select(-1.0, 1.0, n.z >= 0.0);
    let a = -1.0 / (sign + n.z);
    let b = n.x * n.y * a;
    return Basis(vec3f(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x), vec3f(b, sign + n.y * n.y * a, -n.y), n);
}

fn to_local(f: Basis, d: vec3f) -> vec3f {
    return vec3f(dot(d, f.t), dot(d, f.b), dot(d, f.n));
}

fn from_local(f: Basis, d: vec3f) -> vec3f {
    return d.x * f.t + d.y * f.b + d.z * f.n;
}

// How often sample_brdf takes the specular lobe (0 for a Lambertian).
fn specular_probability(surface: Surface) -> f32 {
    if (surface.model == MODEL_LAMBERTIAN) {
        return 0.0;
    }
    let p = DIELECTRIC_F0 + (1.0 - DIELECTRIC_F0) * surface.metallic;
    return clamp(p, 0.1, 0.9);
}

fn smith_g1(n_dot_v: f32, alpha: f32) -> f32 {
    let a2 = alpha * alpha;
    return 2.0 * n_dot_v / (n_dot_v + sqrt(a2 + (1.0 - a2) * n_dot_v * n_dot_v));
}

// A microfacet normal (local frame) visible from v_local.
fn sample_vndf(v: vec3f, alpha: f32, u: vec2f) -> vec3f {
    let vh = normalize(vec3f(alpha * v.x, alpha * v.y, v.z));
    let len2 = vh.x * vh.x + vh.y * vh.y;
    var t1 = vec3f(1.0, 0.0, 0.0);
    if (len2 > 0.0) {
        t1 = vec3f(-vh.y, vh.x, 0.0) / sqrt(len2);
    }
    let t2 = cross(vh, t1);
    let r = sqrt(u.x);
    let phi = 2.0 * PI * u.y;
    let p1 = r * cos(phi);
    let s = 0.5 * (1.0 + vh.z);
    let p2 = (1.0 - s) * sqrt(max(1.0 - p1 * p1, 0.0)) + s * r * sin(phi);
    let nh = p1 * t1 + p2 * t2 + sqrt(max(1.0 - p1 * p1 - p2 * p2, 0.0)) * vh;
    return normalize(vec3f(alpha * nh.x, alpha * nh.y, max(nh.z, 0.0)));
}

// The specular lobe's own density of l (visible normals, reflected).
fn specular_pdf(surface: Surface, l: vec3f) -> f32 {
    let n_dot_v = dot(surface.normal, surface.view);
    let n_dot_l = dot(surface.normal, l);
    if (n_dot_v <= 0.0 || n_dot_l <= 0.0) {
        return 0.0;
    }
    let h = normalize(surface.view + l);
    let alpha = max(surface.roughness * surface.roughness, ALPHA_MIN);
    return smith_g1(n_dot_v, alpha) * ggx_d(dot(surface.normal, h), alpha) / (4.0 * n_dot_v);
}

// The solid-angle density with which sample_brdf draws the world direction l.
fn brdf_pdf(surface: Surface, l: vec3f) -> f32 {
    let n_dot_l = dot(surface.normal, l);
    if (n_dot_l <= 0.0 || dot(surface.normal, surface.view) <= 0.0) {
        return 0.0;
    }
    let p = specular_probability(surface);
    var pdf = (1.0 - p) * n_dot_l * INV_PI;
    if (p > 0.0) {
        pdf += p * specular_pdf(surface, l);
    }
    return pdf;
}

// A world direction drawn from the BRDF (lobe chosen by w), or the zero
// vector when it falls below the surface.
fn sample_brdf(surface: Surface, u: vec2f, w: f32) -> vec3f {
    if (w < specular_probability(surface)) {
        return sample_specular(surface, u);
    }
    let r = sqrt(u.x);
    let phi = 2.0 * PI * u.y;
    let l = vec3f(r * cos(phi), r * sin(phi), sqrt(max(1.0 - u.x, 0.0)));
    if (l.z <= 0.0) {
        return vec3f(0.0);
    }
    return normalize(from_local(basis_about(surface.normal), l));
}

// A world direction drawn from the specular lobe (GGX visible normals,
// reflected about the view), density specular_pdf; the zero vector when the
// view or the reflection falls below the surface.
fn sample_specular(surface: Surface, u: vec2f) -> vec3f {
    let f = basis_about(surface.normal);
    let v = to_local(f, surface.view);
    if (v.z <= 0.0) {
        return vec3f(0.0);
    }
    let alpha = max(surface.roughness * surface.roughness, ALPHA_MIN);
    let h = sample_vndf(v, alpha, u);
    let l = 2.0 * dot(v, h) * h - v;
    if (l.z <= 0.0) {
        return vec3f(0.0);
    }
    return normalize(from_local(f, l));
}

// The diffuse lobe of brdf() alone: (1 - metallic) (1 - F) baseColor / pi.
fn brdf_diffuse(surface: Surface, l: vec3f) -> vec3f {
    if (surface.model == MODEL_LAMBERTIAN) {
        return surface.albedo * INV_PI;
    }
    if (dot(surface.normal, l) <= 0.0 || dot(surface.normal, surface.view) <= 0.0) {
        return vec3f(0.0);
    }
    let h = normalize(surface.view + l);
    let fr = schlick(vec3f(DIELECTRIC_F0), max(dot(surface.view, h), 0.0)).x;
    return (1.0 - surface.metallic) * (1.0 - fr) * surface.albedo * INV_PI;
}

// Add to the 64-bit shadow-ray counter (low word, carry into the high word).
fn count_shadow_rays(n: u32) {
    if (n == 0u) {
        return;
    }
    let old = atomicAdd(&accumulator.rays[0], n);
    if (old > 0xffffffffu - n) {
        atomicAdd(&accumulator.rays[1], 1u);
    }
}

// What a camera sample leaves for the lighting: the ray's direction, what
// it hit, and the sample's random numbers after the pixel jitter.
struct CameraSample {
    direction: vec3f,
    hit: Hit,
    rng: u32,
}

// Trace camera sample `sample` of this invocation's pixel (jittered within
// it: a box filter). Its random numbers depend only on pixel and sample,
// so a dispatch over another chunk of lights retraces the same ray.
fn trace_camera(pixel: u32, sample: u32) -> CameraSample {
    var rng = rng_seed(pixel, sample, params.seed);
    opacity_salt = pcg_hash(rng ^ 0x5bd1e995u);
    let ray = camera_ray(pixel % params.width, pixel / params.width, &rng);
    let hit = trace_closest(ray.origin, ray.direction, 0.0, T_INF);
    return CameraSample(ray.direction, hit, rng);
}

// Interleaved sampling (median_cut.wgsl): the rotation of the light cycle
// of length `stride` for a pixel, shared by each run of 8 pixels of a row
// (the SIMD lanes lavapipe runs together), drawn from the seed. Neighbouring
// invocations then trace their shadow rays toward the same light, which
// made median cut and stratified renders 22-29 % faster on lavapipe than a
// rotation per pixel (as fast as one rotation for the whole image); runs
// differ, so that a frame of fewer
// than `stride` samples (the viewer's first ones) shows every light
// somewhere rather than one light everywhere. A finished frame's pixels
// are the same in distribution either way: their sub-pixel positions are
// drawn per pixel.
fn interleave_rotation(pixel: u32, stride: u32) -> u32 {
    let x = pixel % params.width;
    let y = pixel / params.width;
    return pcg_hash(((y << 11u) + (x >> 3u)) ^ pcg_hash(params.seed)) % stride;
}

// The first light of this dispatch's chunk that sample `sample` evaluates:
// the lights k with k mod stride = (sample + rotation) mod stride.
fn first_light(sample: u32, rotation: u32, stride: u32) -> u32 {
    let phase = (sample % stride + rotation) % stride;
    return params.light_offset + (phase + stride - params.light_offset % stride) % stride;
}

// This invocation's pixel, or NO_HIT outside the dispatch's rows.
fn pixel_index(gid: vec3u) -> u32 {
    if (gid.x >= params.width || gid.y >= params.rows) {
        return NO_HIT;
    }
    // Rows are permuted within the dispatch so that any contiguous range of
    // workgroups (lavapipe gives each thread one) spans the whole band: in
    // order, one thread got the sky and the other the ground. rows is at
    // most MAX_IMAGE_SIDE (16384), so the product stays below 2^32.
    let y = params.row_offset + (gid.y * params.row_stride) % params.rows;
    if (y >= params.height) {
        return NO_HIT;
    }
    return y * params.width + gid.x;
}
