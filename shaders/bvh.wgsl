// BVH traversal: closest hit for camera rays, any hit for shadow rays.
// Each triangle hit is shown to accept_hit (materials.wgsl: alpha modes and
// single-sided materials; trace.wgsl: always), which may let the ray on.
// The CPU twin is mediancut_core::bvh (same slab test, same Moller-Trumbore,
// the same traversal), and a test compares the two ray by ray. The twin
// has exact boxes where these are quantized outward, and tests the root's
// own box: a ray here may visit a few more nodes, or visit two in the other
// order where their quantized entry distances tie, so that of two
// triangles hit at exactly the same distance it may report the other.

// The nodes are two RGBA32Uint texels each, NODE_ROW_TEXELS a row
// (mediancut_gpu::abi::node_texels), in a read-only storage texture, as
// the triangles are (geometry.wgsl).

// A BVH node (mediancut_gpu::pack::pack_nodes). An inner node (count 0
// in bits 24-31 of scale) has children `first` and `first + 1`, whose boxes
// it holds: 8 bits per bound and axis, in steps of 2^(e - 127) from origin
// (its own box's minimum corner), e in bits 0-7, 8-15, 16-23 of scale for
// x, y, z; the bytes of boxes are the first child's min x, y, z and max x,
// y, z, then the second's. A leaf holds triangles first .. first + count.
// An empty scene is a root with count 0 and first == NO_HIT.
struct Node {
    origin: vec3f,
    scale: u32,
    boxes: vec3u,
    first: u32,
}

const STACK_SIZE: u32 = 64u;

// The traversal stack, one per invocation, shared by both traversals. A
// module-scope private array rather than a local one: lavapipe (Mesa 22.3)
// silently dropped work when a function with a local array was called
// hundreds of times from one invocation (median cut with ~600+ lights).
var<private> stack: array<u32, STACK_SIZE>;

// trace_closest's entry distance of each pushed node: a pop skips the nodes
// that begin beyond the closest hit found since the push (~5 % faster
// camera rays on lavapipe).
var<private> stack_t: array<f32, STACK_SIZE>;

// Node i: texels 2i and 2i + 1, both in one row (its width is even).
fn node_at(i: u32) -> Node {
    let x = (2u * i) % NODE_ROW_TEXELS;
    let y = (2u * i) / NODE_ROW_TEXELS;
    let a = textureLoad(nodes, vec2u(x, y));
    let b = textureLoad(nodes, vec2u(x + 1u, y));
    return Node(bitcast<vec3f>(a.xyz), a.w, b.xyz, b.w);
}

// The number of triangles of a leaf, 0 for an inner node.
fn leaf_count(n: Node) -> u32 {
    return n.scale >> 24u;
}

// An inner node's children's boxes, decoded: [min a, max a, min b, max b].
// A visit loads 8 words (two texels) this way rather than 14 (two
// full-precision boxes and the node's own links).
fn child_boxes(n: Node) -> array<vec3f, 4> {
    let m = vec4u(255u);
    let q0 = vec4f(vec4u(n.boxes.x, n.boxes.x >> 8u, n.boxes.x >> 16u, n.boxes.x >> 24u) & m);
    let q1 = vec4f(vec4u(n.boxes.y, n.boxes.y >> 8u, n.boxes.y >> 16u, n.boxes.y >> 24u) & m);
    let q2 = vec4f(vec4u(n.boxes.z, n.boxes.z >> 8u, n.boxes.z >> 16u, n.boxes.z >> 24u) & m);
    let e = vec3u(n.scale, n.scale >> 8u, n.scale >> 16u) & vec3u(255u);
    let step = bitcast<vec3f>(e << vec3u(23u));
    return array<vec3f, 4>(
        n.origin + q0.xyz * step,
        n.origin + vec3f(q0.w, q1.xy) * step,
        n.origin + vec3f(q1.zw, q2.x) * step,
        n.origin + q2.yzw * step,
    );
}

// 1 / d with components of magnitude below 1e-20 nudged away from zero, so
// that the slab test never computes 0 * inf.
fn safe_inverse(d: vec3f) -> vec3f {
    let tiny = vec3f(1e-20);
    let nudged = select(-tiny, tiny, d >= vec3f(0.0));
    return vec3f(1.0) / select(d, nudged, abs(d) < tiny);
}

// Entry distance into the box lo .. hi, T_INF on a miss.
fn slab(lo: vec3f, hi: vec3f, origin: vec3f, inv: vec3f, t_min: f32, t_max: f32) -> f32 {
    let t0 = (lo - origin) * inv;
    let t1 = (hi - origin) * inv;
    let near_t = min(t0, t1);
    let far_t = max(t0, t1);
    let near = max(max(max(near_t.x, near_t.y), near_t.z), t_min);
    let far = min(min(min(far_t.x, far_t.y), far_t.z), t_max);
    return select(T_INF, near, near <= far);
}

// The one child test of both traversals: an inner node's two children in
// the order the ray meets their boxes (the first child on a tie), with
// their entry distances, T_INF for a box it misses in (t_min, t_max).
struct Children {
    near: u32,
    far: u32,
    t_near: f32,
    t_far: f32,
}

fn children_in_order(n: Node, origin: vec3f, inv: vec3f, t_min: f32, t_max: f32) -> Children {
    let boxes = child_boxes(n);
    let ta = slab(boxes[0], boxes[1], origin, inv, t_min, t_max);
    let tb = slab(boxes[2], boxes[3], origin, inv, t_min, t_max);
    let a_first = ta <= tb;
    let a = n.first;
    let b = n.first + 1u;
    return Children(select(b, a, a_first), select(a, b, a_first), min(ta, tb), max(ta, tb));
}

fn trace_closest(origin: vec3f, direction: vec3f, t_min: f32, t_max: f32) -> Hit {
    var hit = Hit(t_max, NO_HIT, 0.0, 0.0);
    // No test of the root's own box (a node holds its children's): a ray
    // that misses the scene stops after the root's visit. The empty tree's
    // root (an inner node without children, first == NO_HIT) is visited
    // and left, as in occluded.
    let inv = safe_inverse(direction);
    var sp = 0u;
    var node = 0u;
    loop {
        let n = node_at(node);
        var descended = false;
        let count = leaf_count(n);
        if (count > 0u) {
            for (var i = n.first; i < n.first + count; i++) {
                let r = intersect_triangle(triangle_at(i), origin, direction, t_min, hit.t);
                if (r.w > 0.0 && accept_hit(i, r.y, r.z, direction, true)) {
                    hit = Hit(r.x, i, r.y, r.z);
                }
            }
        } else if (n.first != NO_HIT) {
            let c = children_in_order(n, origin, inv, t_min, hit.t);
            if (c.t_near < T_INF) {
                if (c.t_far < T_INF && sp < STACK_SIZE) {
                    stack[sp] = c.far;
                    stack_t[sp] = c.t_far;
                    sp += 1u;
                }
                node = c.near;
                descended = true;
            }
        }
        if (!descended) {
            // Pop the nearest entry not beyond the closest hit so far.
            loop {
                if (sp == 0u) {
                    break;
                }
                sp -= 1u;
                if (stack_t[sp] < hit.t) {
                    node = stack[sp];
                    descended = true;
                    break;
                }
            }
            if (!descended) {
                break;
            }
        }
    }
    return hit;
}

// Any hit, in the shape of trace_closest: both children's boxes are tested
// at their parent, the traversal descends into the nearer one it hits and
// pushes the other only if that one is hit too (at most one push a node,
// where pushing both and testing them after the pop costs lavapipe twice
// the scattered stack writes), and it stops at the first triangle hit.
fn occluded(origin: vec3f, direction: vec3f, t_min: f32, t_max: f32) -> bool {
    let inv = safe_inverse(direction);
    var sp = 0u;
    var node = 0u;
    var blocked = false;
    // No return inside the loop: one exit, so that every lane of a SIMD
    // group leaves the same way.
    loop {
        let n = node_at(node);
        var descended = false;
        let count = leaf_count(n);
        if (count > 0u) {
            for (var i = n.first; i < n.first + count; i++) {
                let r = intersect_triangle(triangle_at(i), origin, direction, t_min, t_max);
                if (r.w > 0.0 && accept_hit(i, r.y, r.z, direction, false)) {
                    blocked = true;
                    break;
                }
            }
        } else if (n.first != NO_HIT) {
            let c = children_in_order(n, origin, inv, t_min, t_max);
            if (c.t_near < T_INF) {
                if (c.t_far < T_INF && sp < STACK_SIZE) {
                    stack[sp] = c.far;
                    sp += 1u;
                }
                node = c.near;
                descended = true;
            }
        }
        if (blocked) {
            break;
        }
        if (!descended) {
            if (sp == 0u) {
                break;
            }
            sp -= 1u;
            node = stack[sp];
        }
    }
    return blocked;
}
