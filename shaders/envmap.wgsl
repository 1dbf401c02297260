// The environment map, in one place: evaluation (the background),
// importance sampling and its density, for every lighting mode. The Rust
// side builds every table, the strata's too, in one place:
// mediancut_gpu::pack::environment, from mediancut_core::envmap::EnvSampler.
// The mapping itself is mapping.wgsl's.
//
// `env` holds the sampling tables at the offsets of params.env_layout;
// `env_texels` the texels, RGBA f32 (a texture: an 8K map is 512 MiB, more
// than one storage binding holds on many adapters); `strata`, for
// stratified mode, each region's alias table over its rows of the sampling
// weight inside it (rows entries), then each row's alias table over the
// region's columns (columns entries each), from lights[k].tables.

// Where the sampling tables start in `env`, in elements (computed once, by
// mediancut_gpu::pack::environment): alias tables of (threshold, alias) pairs over the
// rows and within each row (the alias an integer stored as an f32 value),
// and the cells' weights.
struct EnvLayout {
    marginal_alias: u32,
    conditional_alias: u32,
    conditional_func: u32,
    _pad0: u32,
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

// Which of the map's distributions a draw uses: the plain one (luminance x
// sin theta), or under MIS the compensated one (max(0, Y - mean Y) x sin
// theta: mediancut_core::envmap::sampler, after Karlik et al. 2019), which
// leaves the map's dim, even part to the BRDF samples. Where there is no
// compensated distribution, mis_layout is env_layout.
struct EnvTables {
    at: EnvLayout,
    integral: f32,
}

fn env_tables(compensated: bool) -> EnvTables {
    if (compensated) {
        return EnvTables(params.mis_layout, params.mis_integral);
    }
    return EnvTables(params.env_layout, params.env_integral);
}

// Draw a direction from the `tables` distribution over the map's cells: the row by the row weights, the cell within the row by its
// weight (alias tables from mediancut_gpu::pack::environment, built from the same
// weights as pbrt's PiecewiseConstant2D, so the density is map_pdf_uv's),
// then uniformly within the cell. Four numbers from `rng`: an alias draw
// reads one (threshold, alias) pair, where inverting the two CDFs took ~20
// dependent reads a sample.
fn sample_environment(rng: ptr<function, u32>, tables: EnvTables) -> EnvSample {
    let w = params.env_width / params.env_cell;
    let h = params.env_height / params.env_cell;
    let row_draw = sample_alias(tables.at.marginal_alias, h, vec2f(rng_next(rng), rng_next(rng)));
    let row = u32(row_draw.x);
    let col_draw = sample_alias(tables.at.conditional_alias + 2u * row * w, w, vec2f(rng_next(rng), rng_next(rng)));
    let col = u32(col_draw.x);
    // Within the cell: where u.x fell within its alias-table column in each
    // of the two draws, uniform and independent of the cell chosen.
    let uu = min((f32(col) + col_draw.y) / f32(w), 0.99999994);
    let v = min((f32(row) + row_draw.y) / f32(h), 0.99999994);
    return env_sample(row, col, uu, v, map_pdf_uv(row, col, tables));
}

// The solid-angle density with which sample_environment draws the world
// direction d from `tables` (0 at the poles, where the mapping is singular).
fn environment_pdf(direction_world: vec3f, tables: EnvTables) -> f32 {
    let t = map_texel(direction_world);
    let sin_theta = sin(PI * t.v);
    if (sin_theta <= 0.0) {
        return 0.0;
    }
    return map_pdf_uv(t.y / params.env_cell, t.x / params.env_cell, tables) / (2.0 * PI * PI * sin_theta);
}

// The (u, v) density of sample_environment from `tables` in sampling cell (row, col).
fn map_pdf_uv(row: u32, col: u32, tables: EnvTables) -> f32 {
    if (tables.integral > 0.0) {
        let columns = params.env_width / params.env_cell;
        return env[tables.at.conditional_func + row * columns + col] / tables.integral;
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
// columns (mediancut_gpu::pack::environment::PackedStrata, after lights[k].tables), each in O(1) as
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
    return env_sample(row, col, uu, v, map_pdf_uv(row, col, env_tables(false)) / light.mass);
}
