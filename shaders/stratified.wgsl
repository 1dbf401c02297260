// Stratified lighting: regions of the map (any partition's: the app's
// default cuts them for this estimator, Method::Visibility) as its strata. For
// each camera sample, one direction is drawn inside each region from the
// map's own distribution restricted to it (sample_region), with one shadow
// ray, and weighted by 1 / pdf:
//
//   Lo = sum_k f(v, w_k) L(w_k) max(0, n . w_k) V(x, w_k) / pdf_k(w_k)
//
// Each term estimates the region's share of the lighting integral without
// bias, so the sum converges to the environment ground truth, while
// stratifying over the regions removes most of importance sampling's
// noise. The regions are interleaved over the pixel's samples as in
// median_cut.wgsl (each weighted by the stride), and chunked the same way
// (lighting.wgsl calls it); with the energy allocation the loop runs over
// draw slots, each a region drawn by its mass (then the estimate is the
// map's own importance sample, stratified by the regions).
//
// With params.mis, each camera sample also draws one BRDF sample with its
// shadow ray (first chunk only), and the two strategies are combined by
// the power heuristic over a cycle of I = stride samples (Veach's
// multi-sample MIS): there the BRDF strategy takes I samples, density
// I pdf_brdf, and the strata's draws land at a direction w with density
// strata_density(w): pdf_map(w) / mass of w's region's light (a copy's
// mass: the draws of all copies of the region), or D pdf_map(w) for D
// draw slots of the energy allocation. The regions alone find almost
// nothing of a mirror's or a polished lobe; the BRDF's samples do. Where
// the lobe is broad the regions already sample it well, and a BRDF sample
// only adds a shadow ray, so the BRDF strategy is used at a point only if
// its specular lobe is narrow (roughness below STRATIFIED_BRDF_ROUGHNESS):
// the strategies' counts may depend on the shading point, and both
// weights at a point use the same counts, so the sum stays unbiased.
//
// With params.control_variate, each draw also adds a control variate of
// mean zero, the region's unshadowed light on the diffuse lobe's constant
// part c (brdf_diffuse_constant) less the draw's own estimate of it:
//
//   c (n . M_R - L(w) (n . w) / pdf_R(w))
//
// M_R = integral of L(w) w dOmega over region R, exact for the
// piecewise-constant map (mediancut_gpu::pack::PackedStrata), so the first
// term is the region's integral of L (n . w) whatever n, and the second
// has that mean under the region's draws: unbiased for any c, and for any
// factor beta on the term that does not depend on the draw. The draw of a
// Lambertian surface becomes c beta n . M_R + c (V - beta) L (n . w) / pdf:
// with beta = 1 exact where the region is unoccluded and above the
// horizon, but noisy by the cosine's spread over the region where it is
// wholly occluded (where the plain draw, beta = 0, is exactly zero). So
// beta is the pixel's visibility as its other draws in this invocation
// saw it (its camera samples of the dispatch, leave one out:
// ControlTally): 1 in the open, where the control variate gains, and
// close to 0 in an interior, where with beta = 1 it lost
// (docs/lighting.md). Those draws are independent of this one, so the
// term's mean stays zero; the terms wait in the tally until the
// invocation's draws are all traced (control_total). (Counted at the
// camera sample alone, as first built, beta was 0 wherever a sample draws
// one region, as 64 regions at 64 spp do, and the term did nothing;
// counted over the draws before this one, the first draws' small beta
// left part of the noise in the open.) The noise left is that of
// visibility where it changes across a region or differs from beta, and
// the BRDF's beyond c.
// The term is applied where the region's signed cosine integral n . M_R is
// positive (a choice made by the point and the region, never the draw;
// below the horizon the plain draw is exactly zero), and not where the
// point takes MIS: there the draw is weighted by the power heuristic,
// which a constant c cannot follow.
// Measured 2026-12-22 on spheres at 32 spp, at equal shadow rays plus
// camera rays (docs/lighting.md): BRDF samples paid on metal from roughness
// 0.05 to 0.5 under a sunny map (0.39-0.91 of the error), on its
// dielectric at 0.2 (0.56) and on a metal mirror (0.05) under a studio
// (0.30); elsewhere they cost up to 29 % more error (6 % on the studio's
// metal at 0.35). The threshold is the compromise between those.
const STRATIFIED_BRDF_ROUGHNESS: f32 = 0.4;

// The control variate's tally over a pixel's draws in one invocation
// (its samples of a dispatch, the dispatch's chunk of regions): how many
// were traced and reached the sky, and the sums of the draws' control
// terms before beta, split by what their own shadow ray saw. Each term's
// beta is the others' visibility, leave one out: for a traced draw j
// (unoccluded - V_j) / (traced - 1), for an untraced one (below the
// horizon) unoccluded / traced, 0 where no other draw was traced. That beta
// does not depend on draw j, so each term keeps its zero mean, and the
// sum of beta_j x term_j needs only these sums (control_total).
struct ControlTally {
    traced: f32,
    unoccluded: f32,
    // Sums of the terms of the traced draws, of those of them that
    // reached the sky, and of the untraced ones.
    traced_terms: vec3f,
    unoccluded_terms: vec3f,
    untraced: vec3f,
}

// The control variate of the tallied draws: sum of beta_j x term_j. For
// the traced draws, sum_j (U - V_j) t_j / (T - 1) = (U sum t_j - sum of
// the unoccluded t_j) / (T - 1), with T traced and U unoccluded.
fn control_total(tally: ControlTally) -> vec3f {
    var total = vec3f(0.0);
    if (tally.traced >= 2.0) {
        total += (tally.unoccluded * tally.traced_terms - tally.unoccluded_terms) / (tally.traced - 1.0);
    }
    if (tally.traced >= 1.0) {
        total += (tally.unoccluded / tally.traced) * tally.untraced;
    }
    return total;
}

// Whether stratified mode adds a BRDF sample at `surface` (with MIS).
fn stratified_brdf_pays(surface: Surface) -> bool {
    return surface.model != MODEL_LAMBERTIAN && surface.roughness < STRATIFIED_BRDF_ROUGHNESS;
}

// The strata's draw density at `d` (a world direction) over a cycle of
// samples: the map's own density times the cell's factor from the strata
// table (mediancut_gpu::pack::PackedStrata, before the regions' tables).
fn strata_density(d: vec3f) -> f32 {
    let p = environment_pdf(d, env_tables(false));
    if (params.light_draws > 0u) {
        return f32(params.light_draws) * p;
    }
    let t = map_texel(d);
    let columns = params.env_width / params.env_cell;
    return p * strata[(t.y / params.env_cell) * columns + t.x / params.env_cell];
}

// `tally`: the pixel's draws in this invocation, for the control
// variate's beta (ControlTally).
fn stratified_radiance(at: ShadePoint, shadow_rays: ptr<function, u32>, tally: ptr<function, ControlTally>) -> vec3f {
    let surface = at.surface;
    let mis = params.mis != 0u && stratified_brdf_pays(surface);
    // The BRDF's samples in a cycle: one a sample.
    let brdf_draws = f32(at.stride);
    // The control variate's: the normal in the moments' frame (map space),
    // the diffuse lobe's constant part.
    let control = params.control_variate != 0u && !mis;
    let n_map = map_from_world(surface.normal);
    let c_diffuse = brdf_diffuse_constant(surface);
    var radiance = vec3f(0.0);
    for (var k = first_light(at.sample, at.rotation, at.stride); k < params.light_end; k += at.stride) {
        // With the energy allocation, a region drawn by its mass (lights.wgsl).
        let drawn = light_of_slot(k, at.jitter);
        let light = lights[drawn.index];
        // Nor is a region drawn that lies wholly below the horizon: it adds
        // nothing, and no control term (n . M_R <= 0 there). Exact, and
        // the regions' own random numbers leave the others' draws as they were.
        if (light.mass <= 0.0 || drawn.weight <= 0.0 || dot(n_map, light.cone.xyz) <= -light.cone.w) {
            continue;
        }
        // Random numbers of their own per region, the same whichever
        // chunk the region falls in.
        var rng = pcg_hash(at.rng ^ pcg_hash(k));
        let u = vec4f(rng_next(&rng), rng_next(&rng), rng_next(&rng), rng_next(&rng));
        let d = sample_region(light, u);
        if (d.pdf <= 0.0) {
            continue;
        }
        let cos_theta = dot(surface.normal, d.direction);
        // The draw's control term before beta, weighted as its radiance
        // is (by the stride too); zero where there is none.
        var term = vec3f(0.0);
        if (control) {
            let m = light.moment;
            let unshadowed = params.env_scale * vec3f(dot(n_map, m[0].xyz), dot(n_map, m[1].xyz), dot(n_map, m[2].xyz));
            if (unshadowed.x + unshadowed.y + unshadowed.z > 0.0) {
                term = (drawn.weight * f32(at.stride)) * c_diffuse * (unshadowed - d.radiance * (cos_theta / d.pdf));
            }
        }
        if (cos_theta <= 0.0) {
            (*tally).untraced += term;
            continue;
        }
        *shadow_rays += 1u;
        (*tally).traced += 1.0;
        (*tally).traced_terms += term;
        if (!occluded(surface.origin, d.direction, 0.0, T_INF)) {
            (*tally).unoccluded += 1.0;
            (*tally).unoccluded_terms += term;
            var weight = drawn.weight;
            if (mis) {
                // This draw's density among the cycle's draws: d.pdf for
                // one draw of its region a cycle, d.pdf D p for D slots.
                weight *= power_heuristic(d.pdf / drawn.weight, brdf_draws * brdf_pdf(surface, d.direction));
            }
            radiance += weight * brdf(surface, d.direction) * d.radiance * (cos_theta / d.pdf);
        }
    }
    radiance *= f32(at.stride);
    if (mis && at.first_chunk) {
        radiance += stratified_brdf_sample(at, brdf_draws, shadow_rays);
    }
    return radiance;
}

// One BRDF sample of the map (stratified mode with MIS), weighted against
// the strata's draws.
fn stratified_brdf_sample(at: ShadePoint, brdf_draws: f32, shadow_rays: ptr<function, u32>) -> vec3f {
    let surface = at.surface;
    // Numbers of its own: the regions' are hashed from their index.
    var rng = pcg_hash(at.rng ^ 0x5bd1e995u);
    let uc = vec2f(rng_next(&rng), rng_next(&rng));
    let lobe = rng_next(&rng);
    let d = sample_brdf(surface, uc, lobe);
    let cos_d = dot(surface.normal, d);
    let pdf = brdf_pdf(surface, d);
    if (cos_d <= 0.0 || pdf <= 0.0) {
        return vec3f(0.0);
    }
    *shadow_rays += 1u;
    if (occluded(surface.origin, d, 0.0, T_INF)) {
        return vec3f(0.0);
    }
    let weight = power_heuristic(brdf_draws * pdf, strata_density(d));
    return brdf(surface, d) * background(d) * (weight * cos_d / pdf);
}
