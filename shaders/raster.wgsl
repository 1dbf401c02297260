// Camera rays by rasterization: what each camera sample of a block of
// samples sees, found by the rasterizer instead of a BVH traversal.
//
// The visibility target is the image at raster_side x raster_side texels a
// pixel (mediancut_gpu::renderer::raster): texel (x k + i, y k + j) holds
// the triangle that pixel (x, y)'s sub-pixel sample (i + shift, j + shift)
// / k sees, NO_HIT where it sees none. Every sample point is shifted by one
// offset a block (RasterParams.shift), so that over the random offset each
// point is uniform in its cell: the k x k samples of a pixel form a
// jittered grid, and frame.wgsl's trace_camera picks one cell a sample.
// The lighting kernel then intersects its camera ray with that triangle
// alone (exactly, as the tracers do) and traces only where the two
// disagree, at a triangle's very edge.
//
// Alpha-tested and blended triangles, whose hits need a look at their
// texture (and blended ones a random draw), are drawn after the opaque
// ones, tested against their depth but not writing it, and mark what they
// cover RASTER_ALPHA: the lighting kernel traces those camera rays.
//
// The camera's projection is frame.wgsl's: a point p seen along
// forward + x right + y up (right and up pre-scaled by the field of view)
// has normalized device coordinates (x, y). Depth is reversed (near / z,
// greater wins), so float depth keeps its precision at any distance.

struct RasterParams {
    eye: vec3f,
    // The near plane, tiny against the scene: reversed depth needs one.
    near: f32,
    right: vec3f,
    _pad0: f32,
    up: vec3f,
    _pad1: f32,
    forward: vec3f,
    _pad2: f32,
    // In normalized device coordinates: moves every sample point from its
    // texel's centre to the block's offset within it.
    shift: vec2f,
    _pad3: vec2f,
}

struct RasterFragment {
    @builtin(position) position: vec4f,
    // Index into `triangles` (BVH order).
    @location(0) @interpolate(flat) triangle: u32,
}

@vertex
fn raster_vertex(@location(0) p: vec3f, @location(1) triangle: u32) -> RasterFragment {
    let d = p - raster.eye;
    let z = dot(d, raster.forward);
    let x = dot(d, raster.right) / dot(raster.right, raster.right);
    let y = dot(d, raster.up) / dot(raster.up, raster.up);
    return RasterFragment(vec4f(x + raster.shift.x * z, y + raster.shift.y * z, raster.near, z), triangle);
}

@fragment
fn raster_fragment(f: RasterFragment) -> @location(0) u32 {
    return f.triangle;
}

@fragment
fn raster_fragment_alpha(f: RasterFragment) -> @location(0) u32 {
    return RASTER_ALPHA;
}
