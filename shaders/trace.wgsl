// A ray query kernel: one ray per invocation, closest hit or any hit. Used
// to compare GPU traversal with the CPU's, ray by ray.

struct TraceParams {
    ray_count: u32,
    // 0: closest hit, 1: any hit (t = 0 and triangle = 0 when occluded).
    any_hit: u32,
    _pad0: u32,
    _pad1: u32,
}

struct TraceRay {
    origin: vec3f,
    t_min: f32,
    direction: vec3f,
    t_max: f32,
}

// The traversal's hook: this kernel knows no materials, every hit stops a ray.
fn accept_hit(triangle: u32, b1: f32, b2: f32, direction: vec3f, camera: bool) -> bool {
    return true;
}

fn all_opaque(camera: bool) -> bool {
    return true;
}

@compute @workgroup_size(WORKGROUP_SIZE, 1, 1)
fn trace(@builtin(global_invocation_id) gid: vec3u) {
    let i = gid.x;
    if (i >= trace_params.ray_count) {
        return;
    }
    let ray = rays[i];
    if (trace_params.any_hit == 1u) {
        let blocked = occluded(ray.origin, ray.direction, ray.t_min, ray.t_max);
        hits[i] = Hit(0.0, select(NO_HIT, 0u, blocked), 0.0, 0.0);
    } else {
        hits[i] = trace_closest(ray.origin, ray.direction, ray.t_min, ray.t_max);
    }
}
