// Random numbers (a PCG hash per pixel and sample, then PCG steps),
// drawing from alias tables, and the power heuristic of multiple
// importance sampling.

fn pcg_hash(v: u32) -> u32 {
    let state = v * 747796405u + 2891336453u;
    let word = ((state >> ((state >> 28u) + 4u)) ^ state) * 277803737u;
    return (word >> 22u) ^ word;
}

fn rng_seed(pixel: u32, sample: u32, seed: u32) -> u32 {
    return pcg_hash(pixel ^ pcg_hash(sample ^ pcg_hash(seed)));
}

// Uniform in [0, 1).
fn rng_next(state: ptr<function, u32>) -> f32 {
    *state = pcg_hash(*state);
    return f32(*state >> 8u) * (1.0 / 16777216.0);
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

// The power heuristic's weight of a strategy of density a against b.
fn power_heuristic(a: f32, b: f32) -> f32 {
    let a2 = a * a;
    let b2 = b * b;
    if (a2 + b2 <= 0.0) {
        return 0.0;
    }
    return a2 / (a2 + b2);
}
