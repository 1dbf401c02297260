// Median cut lighting: Lo = sum_k f(v, l_k) E_k max(0, n . l_k) V(x, l_k),
// one shadow ray per light facing the surface (lighting.wgsl calls it).
//
// Interleaved sampling (Keller & Heidrich 2001): with I = light_interleave,
// pixel sample g evaluates the lights k with k = (g + r) mod I, r a rotation
// that differs from pixel to pixel, each weighted by I. Over I consecutive
// samples every light is evaluated exactly once, at one of the pixel's
// sub-pixel positions, so the pixel's average is the full light sum (exact
// on a flat, unshadowed surface) with n shadow rays per pixel instead of
// n x I. I = 1 evaluates every light at every sample.

// The radiance this sample's lights of the dispatch's chunk reflect,
// weighted by the stride, with one shadow ray toward each light faced.
fn lights_radiance(at: ShadePoint, shadow_rays: ptr<function, u32>) -> vec3f {
    var radiance = vec3f(0.0);
    for (var k = first_light(at.sample, at.rotation, at.stride); k < params.light_end; k += at.stride) {
        let light = lights[k];
        let cos_theta = dot(at.surface.normal, light.direction);
        if (cos_theta <= 0.0) {
            continue;
        }
        *shadow_rays += 1u;
        if (!occluded(at.surface.origin, light.direction, 0.0, T_INF)) {
            radiance += brdf(at.surface, light.direction) * light.irradiance * cos_theta;
        }
    }
    return f32(at.stride) * radiance;
}
