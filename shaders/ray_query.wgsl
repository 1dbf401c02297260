// Ray-query traversal (tracer `ray-query`): the driver's acceleration
// structure in place of bvh.wgsl, with the same two functions and the same
// Hit (geometry.wgsl). The BLAS holds the triangles in the BVH's order
// (mediancut_gpu::accel), so a hit's primitive index is the index into `triangles`, and its
// barycentrics are those of the second and third vertices, as
// Moller-Trumbore's b1 and b2.
//
// Kernel::source moves this `enable` to the top of the joined module.
enable wgpu_ray_query;

// Triangles are opaque unless some material needs a look at each hit
// (mediancut_gpu::accel); then each candidate is committed only if
// accept_hit says so, and rays that need no look (all_opaque) force opacity.
fn trace_closest(origin: vec3f, direction: vec3f, t_min: f32, t_max: f32) -> Hit {
    var rq: ray_query;
    let flags = select(RAY_FLAG_NONE, RAY_FLAG_FORCE_OPAQUE, all_opaque(true));
    rayQueryInitialize(&rq, scene_accel, RayDesc(flags, 0xffu, t_min, t_max, origin, direction));
    while (rayQueryProceed(&rq)) {
        let c = rayQueryGetCandidateIntersection(&rq);
        if (accept_hit(c.primitive_index, c.barycentrics.x, c.barycentrics.y, direction, true)) {
            rayQueryConfirmIntersection(&rq);
        }
    }
    let c = rayQueryGetCommittedIntersection(&rq);
    if (c.kind == RAY_QUERY_INTERSECTION_NONE) {
        return Hit(t_max, NO_HIT, 0.0, 0.0);
    }
    return Hit(c.t, c.primitive_index, c.barycentrics.x, c.barycentrics.y);
}

// Any hit: the traversal stops at the first triangle it finds.
fn occluded(origin: vec3f, direction: vec3f, t_min: f32, t_max: f32) -> bool {
    var rq: ray_query;
    // Shadow rays look only at alpha: single-sided faces block them too.
    let flags = RAY_FLAG_TERMINATE_ON_FIRST_HIT | select(RAY_FLAG_NONE, RAY_FLAG_FORCE_OPAQUE, all_opaque(false));
    rayQueryInitialize(&rq, scene_accel, RayDesc(flags, 0xffu, t_min, t_max, origin, direction));
    while (rayQueryProceed(&rq)) {
        let c = rayQueryGetCandidateIntersection(&rq);
        if (accept_hit(c.primitive_index, c.barycentrics.x, c.barycentrics.y, direction, false)) {
            rayQueryConfirmIntersection(&rq);
        }
    }
    return rayQueryGetCommittedIntersection(&rq).kind != RAY_QUERY_INTERSECTION_NONE;
}
