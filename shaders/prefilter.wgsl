// The engine rig's reflections: the map prefiltered by the GGX lobe into a
// cube map, one mip a roughness, in the split-sum convention of Karis 2013
// that Filament and glTF-IBL-Sampler use (mediancut_gpu::engine): with the
// normal and the view both along the texel's direction r,
//
//   prefiltered(r, alpha) = sum_k L(l_k) (r . l_k) / sum_k (r . l_k),
//
// l_k the mirror of r about half vectors h_k drawn with density D(h) (n . h)
// (Hammersley points, the same for every texel). Roughness 0 is the map
// itself, looked up along r. The map is piecewise constant over its texels,
// as both lightings take it; it is read in its own frame (the lighting
// kernel turns directions into it).

struct PrefilterParams {
    // The face's side in texels, and where this mip starts in cube_out.
    size: u32,
    offset: u32,
    samples: u32,
    // GGX alpha (roughness squared); 0 for the mirror mip.
    alpha: f32,
    env_width: u32,
    env_height: u32,
    _pad0: u32,
    _pad1: u32,
}

fn map_radiance(d: vec3f) -> vec3f {
    let uv = direction_to_uv(d);
    let x = u32(clamp(i32(uv.x * f32(prefilter_params.env_width)), 0, i32(prefilter_params.env_width) - 1));
    let y = u32(clamp(i32(uv.y * f32(prefilter_params.env_height)), 0, i32(prefilter_params.env_height) - 1));
    return textureLoad(env_texels, vec2u(x, y)).rgb;
}

// The k-th of n Hammersley points.
fn hammersley(k: u32, n: u32) -> vec2f {
    return vec2f((f32(k) + 0.5) / f32(n), f32(reverseBits(k)) * 2.3283064365386963e-10);
}

// A half vector about +Z with density D(h) (n . h) for GGX alpha.
fn ggx_half(alpha: f32, u: vec2f) -> vec3f {
    let a2 = alpha * alpha;
    let cos2 = (1.0 - u.x) / (1.0 + (a2 - 1.0) * u.x);
    let cos_t = sqrt(cos2);
    let sin_t = sqrt(max(0.0, 1.0 - cos2));
    let phi = 2.0 * PI * u.y;
    return vec3f(sin_t * cos(phi), sin_t * sin(phi), cos_t);
}

@compute @workgroup_size(WORKGROUP_SIZE, 1, 1)
fn prefilter(@builtin(global_invocation_id) gid: vec3u) {
    let n = prefilter_params.size;
    let i = gid.x;
    if (i >= 6u * n * n) {
        return;
    }
    let face = i / (n * n);
    let j = i % (n * n);
    let r = cube_direction(face, (f32(j % n) + 0.5) / f32(n), (f32(j / n) + 0.5) / f32(n));
    if (prefilter_params.alpha <= 0.0) {
        cube_out[prefilter_params.offset + i] = vec4f(map_radiance(r), 1.0);
        return;
    }
    let frame = basis_about(r);
    var sum = vec3f(0.0);
    var weight = 0.0;
    for (var k = 0u; k < prefilter_params.samples; k++) {
        let h = ggx_half(prefilter_params.alpha, hammersley(k, prefilter_params.samples));
        // The mirror of n = (0, 0, 1) about h.
        let l = 2.0 * h.z * h - vec3f(0.0, 0.0, 1.0);
        if (l.z > 0.0) {
            sum += map_radiance(from_local(frame, l)) * l.z;
            weight += l.z;
        }
    }
    cube_out[prefilter_params.offset + i] = vec4f(sum / max(weight, 1e-20), 1.0);
}
