// The traversal of shaders/bvh_traverse.glsl, once per packet size: that file includes this one
// with BVH_N_ defined as 1 (the single-ray queries) and, if the shader asks for packets, as
// BVH_PACKET; GLSL tells the two bvh_trace_ apart by their array sizes. No include guard, on
// purpose.
// The traversal behind every query: BVH_N_ rays from one origin walk the tree together, one
// packet per invocation. A node is visited if any of the packet's rays enters it (each with its
// own closest t so far), inner children in the order of the nearest entry among those rays, and
// every ray tests the triangles of every leaf visited; so each ray finds the closest hit it would
// find alone (the tests are the CPU reference's, engine/core/bvh.cpp), and the node fetches, the
// stack and the loop's bookkeeping are paid once per packet instead of once per ray. Rays with
// valid[r] false take part without hitting anything. `any` is a constant at each call, so the
// driver's inliner folds it; any hit ends the query once every valid ray has a hit.
// The loop is shaped for SIMD drivers (lavapipe runs 8 invocations in step, and an `if` there is a
// change of the execution mask, not a branch: only a loop's exit skips code), measured in
// docs/performance.md, "Fourth round" and "Fifth round":
// - node steps run in an inner loop until the packet meets leaves (or has nothing left to visit,
//   or must move a stack entry to or from memory); the leaf loop below it then runs once for all
//   invocations that stopped, instead of once per node step; the leaves' triangles are tested
//   later than the CPU reference tests them, which finds the same closest hit (a tie between two
//   triangles at exactly the same t may pick the other);
// - the inner children left to visit after the nearest go into one stack entry, as node + 2-bit
//   offsets (a node's inner children are consecutive nodes, shaders/shared/bvh_layout.h);
// - the entry being consumed and the four below it are registers (shifted as selects); older
//   entries go to a memory stack outside the node loop, so a node step does no per-lane memory
//   access for the stack.
// With one ray, nodes are visited in the CPU reference's order (engine/core/bvh.cpp Traverse:
// nearest inner child first, the same sorting network); as the closest t shrinks later, a ray may
// visit nodes the CPU culls, never fewer.
void bvh_trace_(vec3 org, vec3 dir[BVH_N_], bool valid[BVH_N_], float t_min, float t_max, bool any,
                out BvhHit hit[BVH_N_]) {
  const float inf = uintBitsToFloat(0x7f800000u);
  vec3 inv[BVH_N_];
  WoopRay ray[BVH_N_];
  for (int r = 0; r < BVH_N_; ++r) {
    inv[r] = safe_inverse(dir[r]);
    ray[r] = woop_setup(dir[r]);
    hit[r].t = valid[r] ? t_max : -inf;  // an invalid ray enters no box and hits no triangle
    hit[r].tri = BVH_NO_HIT;
    hit[r].u = 0.0;
    hit[r].v = 0.0;
  }
  uint stack[BVH_MAX_DEPTH + 1];  // entries (bvh_layout.h, "Stack entries") older than s3
  int sp = 0;
  uint top = 0u;                  // the entry being consumed; count 0: none
  uint s0 = 0u, s1 = 0u, s2 = 0u, s3 = 0u;  // the entries below it, s0 the newest; 0: none
  uint spill = 0u;                // an entry pushed out of s3, for the memory stack
  bool refill = false;            // the registers are empty and the memory stack is not
  uint node = 0u;
  bool alive = true;              // `node` is still to visit
  uint leaves = 0u;               // bit c: child c of the node last visited is a leaf a ray enters
  uvec4 leaf_first = uvec4(0u);   // that node's children and kinds
  uint leaf_kinds = 0u;
  for (;;) {
    while (alive && leaves == 0u && spill == 0u && !refill) {
      uvec4 w0 = bvh_node_texel(node, 0u);
      uvec4 child = bvh_node_texel(node, 1u);
      uvec4 qx = bvh_node_texel(node, 2u);  // qlo.x, qhi.x, qlo.y, qhi.y
      uvec4 qz = bvh_node_texel(node, 3u);  // qlo.z, qhi.z, kinds, 0
      vec3 origin = uintBitsToFloat(w0.xyz);
      vec3 step = vec3(uintBitsToFloat(bvh_byte_(w0.w, 0u) << 23), uintBitsToFloat(bvh_byte_(w0.w, 1u) << 23),
                       uintBitsToFloat(bvh_byte_(w0.w, 2u) << 23));
      float key[4];
      uint kids = 0u;  // inner children a ray enters
      for (uint c = 0u; c < 4u; ++c) {
        vec3 lo = vec3(bvh_plane(origin.x, step.x, bvh_byte_(qx.x, c)), bvh_plane(origin.y, step.y, bvh_byte_(qx.z, c)),
                       bvh_plane(origin.z, step.z, bvh_byte_(qz.x, c)));
        vec3 hi = vec3(bvh_plane(origin.x, step.x, bvh_byte_(qx.y, c)), bvh_plane(origin.y, step.y, bvh_byte_(qx.w, c)),
                       bvh_plane(origin.z, step.z, bvh_byte_(qz.y, c)));
        vec3 lo_rel = lo - org, hi_rel = hi - org;
        float tn = inf;  // the nearest entry among the rays that enter
        for (int r = 0; r < BVH_N_; ++r) {
          float tr;
          bool hr = box_hit_rel(lo_rel, hi_rel, inv[r], hit[r].t, tr);
          tn = hr && tr < tn ? tr : tn;
        }
        uint kind = bvh_byte_(qz.z, c);
        bool h = tn < inf && kind != BVH_EMPTY_CHILD;
        leaves |= (h && kind != 0u) ? (1u << c) : 0u;
        bool inner = h && kind == 0u;
        key[c] = inner ? tn : inf;
        kids += inner ? 1u : 0u;
      }
      leaf_first = child;
      leaf_kinds = qz.z;
      uint v0 = child.x, v1 = child.y, v2 = child.z, v3 = child.w;
      uint first = min(min(key[0] < inf ? v0 : ~0u, key[1] < inf ? v1 : ~0u),
                       min(key[2] < inf ? v2 : ~0u, key[3] < inf ? v3 : ~0u));  // the first inner child entered
      float k0 = key[0], k1 = key[1], k2 = key[2], k3 = key[3];
      bvh_order_(k0, v0, k1, v1);
      bvh_order_(k2, v2, k3, v3);
      bvh_order_(k0, v0, k2, v2);
      bvh_order_(k1, v1, k3, v3);
      bvh_order_(k1, v1, k2, v2);
      // Push `top` when this node leaves more than one child to visit; s3 falls out to `spill`.
      bool push = kids > 1u && bvh_entry_count_(top) != 0u;
      spill = push ? s3 : 0u;
      s3 = push ? s2 : s3;
      s2 = push ? s1 : s2;
      s1 = push ? s0 : s1;
      s0 = push ? top : s0;
      top = kids > 1u ? bvh_entry_(first, kids - 1u, v1 - first, v2 - first, v3 - first) : top;
      // No inner child entered: the next node comes from `top`, or from s0 when `top` is used up.
      bool pop = kids == 0u && bvh_entry_count_(top) == 0u;
      top = pop ? s0 : top;
      s0 = pop ? s1 : s0;
      s1 = pop ? s2 : s1;
      s2 = pop ? s3 : s2;
      s3 = pop ? 0u : s3;
      bool empty = bvh_entry_count_(top) == 0u;
      bool take = kids == 0u && !empty;
      refill = kids == 0u && empty && sp > 0;
      alive = kids > 0u || !empty || sp > 0;
      node = kids > 0u ? v0 : (take ? bvh_entry_next_(top) : node);
      top = take ? bvh_entry_pop_(top) : top;
    }
    if (spill != 0u) {
      stack[sp++] = spill;
      spill = 0u;
    }
    if (refill) {
      top = stack[--sp];
      node = bvh_entry_next_(top);
      top = bvh_entry_pop_(top);
      refill = false;
    }
    if (leaves == 0u && !alive) break;  // nothing to test and nothing left to visit
    // The triangles of the leaves met, one loop over all of them, each tested by every ray.
    uint cur = 0u;
    uint end = 0u;
    for (;;) {
      if (cur == end) {
        if (leaves == 0u) break;
        uint c = uint(findLSB(leaves));
        leaves &= leaves - 1u;
        cur = leaf_first[c];
        end = cur + bvh_byte_(leaf_kinds, c);
      }
      vec3 p0, p1, p2;
      bvh_triangle_vertices(cur, p0, p1, p2);
      vec3 rel0 = p0 - org, rel1 = p1 - org, rel2 = p2 - org;
      bool done = any;
      for (int r = 0; r < BVH_N_; ++r) {
        float t, u, v;
        bool hr = woop_intersect_rel(ray[r], rel0, rel1, rel2, t_min, hit[r].t, t, u, v);
        hit[r].t = hr ? t : hit[r].t;
        hit[r].tri = hr ? cur : hit[r].tri;
        hit[r].u = hr ? u : hit[r].u;
        hit[r].v = hr ? v : hit[r].v;
        done = done && (hit[r].tri != BVH_NO_HIT || !valid[r]);
      }
      if (done) return;
      ++cur;
    }
    if (!alive) break;
  }
}
