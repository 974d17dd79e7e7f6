#!/usr/bin/env bash
# Deliberately broken builds for tests/exactness.rs, frustum.rs, node_test.rs, polygon_bands.rs, equivalence.rs, film.rs, decimal.rs, lanes.rs, image_written.rs and bvh.rs: each edit below breaks
# one invariant (of docs/MODEL.md §3, of the exact film of §7, or the scene
# loaders' number parsing), and the assertion that guards it must fail. The script restores src/ after each (it refuses to run on a dirty src/).
# Usage: scripts/broken_builds.sh   (about 45 minutes: one rebuild per break)
set -u
cd "$(dirname "$0")/.."
git diff --quiet -- src || { echo "error: src/ has uncommitted changes; commit or stash them first" >&2; exit 2; }
run() { name=$1; filt=$2; cargo test --release --test exactness $filt 2>&1 | grep -E "^\((a|b|c|d)\)|panicked at|test result" | head -3 | cut -c1-220; git checkout -q src; echo "=== $name done"; }
# (a) triangle without its box clip
python3 - <<'EOF'
p='src/geometry/triangle.rs'; s=open(p).read()
a="let mask = clip(inside & in_range(t, t_max), clip_box, ray.o, ray.inv, t);"
assert a in s
s=s.replace(a,"let mask = inside & in_range(t, t_max); let _ = clip_box;")
open(p,'w').write(s)
EOF
run "(a) no clip in triangles" triangle_hits
# (b) cone: the old cancelling roots
python3 - <<'EOF'
p='src/geometry/cone.rs'; s=open(p).read()
a="let u0 = q / qa;\n    let u1 = qc / q;"
assert a in s
s=s.replace(a,"let _ = q; let u0 = (qb.neg() - sq) / qa;\n    let u1 = (qb.neg() + sq) / qa;")
open(p,'w').write(s)
EOF
run "(b) cone roots with cancellation" cone_hits
# (c) Moller-Trumbore instead of the watertight test (clip kept)
python3 - <<'EOF'
p='src/geometry/triangle.rs'; s=open(p).read()
a=s.index("    /* vertices relative to the origin, sheared and projected */")
b=s.index("    Candidate { mask, t, u: v * inv_det, v: w * inv_det }")
s=s[:a]+"""    let (e1, e2) = (b - a, c - a);
    let p = crate::math::vec::cross(ray.d, e2);
    let det = crate::math::vec::dot(e1, p);
    let inv_det = T::one() / det;
    let s = ray.o - a;
    let v = crate::math::vec::dot(s, p);
    let q = crate::math::vec::cross(s, e1);
    let w = crate::math::vec::dot(ray.d, q);
    let t = crate::math::vec::dot(e2, q) * inv_det;
    let (uu, vv) = (v * inv_det, w * inv_det);
    let inside = uu.ge(T::zero()) & vv.ge(T::zero()) & (uu + vv).le(T::one());
    let mask = clip(inside & in_range(t, t_max), clip_box, ray.o, ray.inv, t);
"""+s[b:]
open(p,'w').write(s)
EOF
run "(c) Moller-Trumbore" closed_meshes
# (d) the wavefront's 8-wide leaves without the clip
python3 - <<'EOF'
p='src/wavefront/traverse.rs'; s=open(p).read()
a="""                let (a, b, c) = block.triangles8();
                let (near, far) = block.clip8(&ray.rows);"""
assert a in s
s=s.replace(a,"""                let (a, b, c) = block.triangles8();
                let (near, far) = wavetrace_everything(&ray.r);""")
s+="""
fn wavetrace_everything(r: &Ray<F8>) -> (V3<F8>, V3<F8>) {
    crate::geometry::slab::box_planes(V3::splat(V3::new(-1e30, -1e30, -1e30)), V3::splat(V3::new(1e30, 1e30, 1e30)), r.inv)
}
"""
open(p,'w').write(s)
EOF
run "(d) wide leaves without clip" triangle_grids
# In-plane rays: a "fallback" that turns det = 0 into a hit at vertex a's depth
python3 - <<'EOF'
p='src/geometry/triangle.rs'; s=open(p).read()
s=s.replace("let t = tn * inv_det;","let t = T::select(det.eq(zero), ray.sz * az, tn * inv_det);")
s=s.replace("let inside = !(neg & pos) & !det.eq(zero);","let inside = !(neg & pos);")
open(p,'w').write(s)
EOF
run "in-plane rays hit" in_the_plane
# The large packets' interval cull shrunk by one ulp per plane (tests/frustum.rs)
python3 - <<'PY'
p='src/wavefront/packet64.rs'; s=open(p).read()
a="""            let (near, far) = if self.neg[a] { (max[a], min[a]) } else { (min[a], max[a]) };"""
assert a in s
s=s.replace(a, a+"""
            let step = |v: F8, up: bool| F8::from(v.to_array().map(|x| if up { x.next_up() } else { x.next_down() }));
            let (near, far) = (step(near, !self.neg[a]), step(far, self.neg[a]));""")
open(p,'w').write(s)
PY
cargo test --release --test frustum 2>&1 | grep -E "panicked at|culled box|test result" | head -3 | cut -c1-220; git checkout -q src; echo "=== packet64 cull shrunk by 1 ulp done"
# The breaks below each replace one exact piece of a source file (`swap FILE
# OLD NEW`; OLD must occur), then run the guarding test, which must fail
# (`expect NAME cargo-test-args...`), and restore src/.
swap() {
    python3 - "$@" <<'PY'
import sys
p, old, new = sys.argv[1:4]
s = open(p).read()
assert old in s, f"{p}: the text to break is not there"
open(p, "w").write(s.replace(old, new, 1))
PY
}
expect() { name=$1; shift; cargo test --release "$@" 2>&1 | grep -E "panicked at|rejects a box|test result|signal:" | head -3 | cut -c1-220; git checkout -q src; echo "=== $name done"; }
# The traversals' node test without its margin (tests/node_test.rs): far distances and limits unscaled
swap src/geometry/slab.rs 'pub const NODE_SCALE: f32 = 1.0 + 1.0 / (1u32 << 18) as f32;' 'pub const NODE_SCALE: f32 = 1.0;'
expect "node test without its margin" --test node_test
# The wavefront's banded polygon test with each edge left out of its last band (tests/polygon_bands.rs)
swap src/geometry/polygon.rs 'edges.iter().map(|e| (b.band(e[1].min_cs(e[2])), b.band(e[1].max_cs(e[2])))).collect();' \
    'edges.iter().map(|e| (b.band(e[1].min_cs(e[2])), b.band(e[1].max_cs(e[2])).saturating_sub(1).max(b.band(e[1].min_cs(e[2]))))).collect();'
expect "polygon bands without each edge's last band" --test polygon_bands
# A primitive's clip box handed over as its corners, the near and far planes not chosen by the ray (tests/exactness.rs)
swap src/geometry/slab.rs '        box_planes(self.0, self.1, inv)' '        let _ = inv;
        (self.0, self.1)'
expect "clip box corners unchosen" --test exactness
# Eye rays with the second row of each 4 x 2 group dropped (pixels missing, others twice: tests/equivalence.rs)
swap src/wavefront/generate.rs '(4 * (g % 2) + i % 4, 2 * (g / 2) + i / 4)' '(4 * (g % 2) + i % 4, 2 * (g / 2))'
expect "eye-ray groups without their second row" --test equivalence
# A run of bands walked with each band's whole list (an edge met in two bands counted twice)
swap src/geometry/polygon.rs 'for e in self.bands.fresh_edges(band) {' 'for e in self.bands.edges(band) {'
expect "polygon band run counting shared edges twice" --test polygon_bands
# The edges that start in a band split off at the wrong place (one continuing edge taken again)
swap src/geometry/polygon.rs '.filter(|&&k| spans[k as usize].0 < band).count() as u32;' '.filter(|&&k| spans[k as usize].0 < band).count().saturating_sub(1) as u32;'
expect "polygon band run with a continuing edge taken twice" --test polygon_bands
# The film's eight-lane deposit rounding halves down instead of away from zero (tests/film.rs)
swap src/frame/film.rs 'let up = _mm256_cmp_pd::<_CMP_GE_OQ>(frac, _mm256_set1_pd(0.5));' 'let up = _mm256_cmp_pd::<_CMP_GT_OQ>(frac, _mm256_set1_pd(0.5));'
expect "deposit8 halves rounded down" --test film deposit8
# The resolve's fast path taken for sums up to 2^62, rounding twice (tests/film.rs)
swap src/frame/film.rs 'let within = |n: i128| (n as u128).wrapping_add((1 << 53) - 1) < (1 << 54) - 1;' \
    'let within = |n: i128| (n as u128).wrapping_add((1 << 62) - 1) < (1 << 63) - 1;'
expect "resolve fast path too wide" --test film resolve_is_exact
# Scene numbers by a reciprocal multiply, two roundings (tests/decimal.rs)
swap src/scene/decimal.rs 'let x = m as f32 / POW10[after_point];' 'let x = m as f32 * (1.0 / POW10[after_point]);'
expect "decimals by a reciprocal" --test decimal
# A sphere miss that reports its unfinished t when every lane fails (tests/lanes.rs)
swap src/geometry/sphere.rs 'return Candidate { mask: real, t: T::zero(), u: T::zero(), v: T::zero() };' \
    'return Candidate { mask: real, t: disc, u: T::zero(), v: T::zero() };'
expect "sphere miss with its unfinished t" --test lanes sphere
# The unzeroed image: a tile that skips the first pixel of each row, and a cancelled tile that writes nothing (tests/image_written.rs)
swap src/wavefront/mod.rs 'for (px, sum) in row.iter_mut().zip(film) {' 'for (px, sum) in row.iter_mut().zip(film).skip(1) {'
expect "a pixel left unwritten" --test image_written every_pixel
swap src/wavefront/mod.rs 'row.fill(MaybeUninit::new([0.0; 3]));' 'let _ = row;'
expect "a cancelled tile left unwritten" --test image_written cancelled
# The SAH sweep uniting empty bins (their box makes every split past them cost ∞, so nodes fell back to median splits) (tests/bvh.rs)
swap src/accel/bvh.rs 'if bin.1 > 0 {' 'if bin.1 > 0 || k < BINS {'
swap src/accel/bvh.rs 'acc = (join(&acc.0, &bin.0), acc.1 + bin.1);' 'acc = (acc.0.union(&bin.0), acc.1 + bin.1);'
swap src/accel/bvh.rs 'left = (join(&left.0, &bin.0), left.1 + bin.1);' 'left = (left.0.union(&bin.0), left.1 + bin.1);'
expect "SAH through empty bins" --test bvh sah_splits_across_empty_bins
# The SAH sweep keeping the last of equal costs instead of the first (src/accel/bvh.rs unit test against trying every plane)
swap src/accel/bvh.rs 'if cost < best.0 {
            best = (cost, full[i - 1] + 1);' 'if cost <= best.0 {
            best = (cost, full[i - 1] + 1);'
expect "SAH sweep keeps the last tie" --lib sweep_over_full_bins
# A queue's gather with two lanes of each block swapped, and with non-zero padding in its last block (src/wavefront/queues.rs unit test)
swap src/wavefront/queues.rs 'let vi = _mm256_loadu_si256(idx.as_ptr() as *const __m256i);' \
    'let sw = [idx[1], idx[0], idx[2], idx[3], idx[4], idx[5], idx[6], idx[7]]; let vi = _mm256_loadu_si256(sw.as_ptr() as *const __m256i);'
expect "gather with two lanes swapped" --lib gather_from
swap src/wavefront/queues.rs 'let mut b = [0u32; LANES];' 'let mut b = [1u32; LANES];'
expect "gather padding not zero" --lib gather_from
# scale_out8 without its ulp on normal lanes, and a block's octant with its y and z bits swapped (unit tests in src/geometry/slab.rs, src/wavefront/traverse.rs)
swap src/geometry/slab.rs '    bytemuck::cast(y - finite)' '    bytemuck::cast(y - (finite & (y.cmp_lt(I8::splat(0x0080_0000)))))'
expect "scale_out8 without its ulp" --lib scale_out8
swap src/wavefront/traverse.rs 'bit(neg(inv.y), 2) | bit(neg(inv.z), 4)' 'bit(neg(inv.y), 4) | bit(neg(inv.z), 2)'
expect "a block's octant bits swapped" --lib block_lanes
swap src/wavefront/traverse.rs 'I8::splat(2) + m(ray.kz_x) + m(ray.kz_x) + m(ray.kz_y)' 'I8::splat(2) + m(ray.kz_x) + m(ray.kz_y) + m(ray.kz_y)'
expect "a block's shear axis miscounted" --lib block_lanes
# The huge-page allocator (src/memory.rs unit test): alloc_zeroed handing out a kept (dirty) block, the pool past its byte bound, realloc keeping a mapping too small, a longer kept mapping reused
swap src/memory.rs '        imp::map(imp::mapped_len(l.size()))
    }' '        self.alloc(l)
    }'
expect "alloc_zeroed from the pool" --lib large_blocks
swap src/memory.rs 'if held + len <= super::KEPT_BYTES {' 'if held + len <= usize::MAX {'
expect "the pool unbounded" --lib large_blocks
swap src/memory.rs 'imp::mapped_len(l.size()) == imp::mapped_len(new_size)' 'imp::mapped_len(l.size()) + (2 << 20) >= imp::mapped_len(new_size)'
expect "realloc into a mapping too small" --lib large_blocks
# The packet's extents (src/wavefront/packet64.rs unit test): inactive lanes counted as not finite, inactive lanes' values reaching the upper bounds, no rays taken as usable, an infinite 1/D not seen, another axis's 1/D
swap src/wavefront/packet64.rs 'bad = bad + F8::select(act, (o - o) + (i - i), F8::ZERO);' 'bad = bad + ((o - o) + (i - i));'
expect "inactive lanes in the finite flags" --lib packet_extents
swap src/wavefront/packet64.rs 'oh = F8::select(act, o, -inf).max_cs(oh);' 'oh = o.max_cs(oh);'
expect "inactive lanes in the upper bounds" --lib packet_extents
swap src/wavefront/packet64.rs 'self.finite[a] && lo <= hi && (lo > 0.0 || hi < 0.0)' 'self.finite[a] && (lo > 0.0 || hi < 0.0)'
expect "extents of no rays usable" --lib packet_extents
swap src/wavefront/packet64.rs 'F8::select(act, (o - o) + (i - i), F8::ZERO)' 'F8::select(act, o - o, F8::ZERO)'
expect "extents blind to an infinite 1/D" --lib packet_extents
swap src/wavefront/packet64.rs 'let (o, i) = ([r.o.x, r.o.y, r.o.z][a], [r.inv.x, r.inv.y, r.inv.z][a]);' 'let (o, i) = ([r.o.x, r.o.y, r.o.z][a], [r.inv.x, r.inv.y, r.inv.z][(a + 1) % 3]);'
expect "extents of another axis's 1/D" --lib packet_extents
swap src/memory.rs 'e.0 != 0 && e.1 == len' 'e.0 != 0 && e.1 >= len'
expect "a longer kept mapping reused" --lib large_blocks
# The film's one-test fast path ignoring a sum's high word (tests/film.rs: sums past ±2^64 resolve as their low word)
swap src/frame/film.rs 'let (lo, hi) = (n as i64, (n >> 64) as i64);' 'let (lo, hi) = (n as i64, (n >> 64) as i64 & 0);'
expect "the film's fast path without the high word" --test film
# The triangle test's early miss (rays against one triangle) decided on the wrong edge signs, and a block that goes on without the early miss's zeros in its outside lanes (tests/lanes.rs)
swap src/geometry/triangle.rs 'if EARLY_MISS && !T::mask_any(!outside) {' 'if EARLY_MISS && !T::mask_any(!pos) {'
expect "triangle early miss on the wrong edges" --test lanes triangle
swap src/geometry/triangle.rs '            t: T::select(keep, t, zero),' '            t,'
expect "triangle block going on without the early miss's zeros" --test lanes triangle
# The shade stage's block path (src/wavefront/shade.rs, block_group): lanes spawned past the depth cap, every lane given lane 0's material, an ε off by a factor (tests/equivalence.rs)
swap src/wavefront/shade.rs 'if k < max_depth { u32::MAX }' 'if k <= max_depth { u32::MAX }'
expect "shade block spawning past the depth cap" --test equivalence
swap src/wavefront/shade.rs '        material,
        spawn:' '        material: [material[0]; LANES],
        spawn:'
expect "shade block with lane 0's material in every lane" --test equivalence
swap src/wavefront/shade.rs 'g.eps[l] = h.eps;' 'g.eps[l] = h.eps * 1.0001;'
expect "shade block with its offsets scaled" --test equivalence
# The shadow packets' cached blocker (src/wavefront/packet64.rs, occluded64_cached; tests/packet64.rs): tested past each ray's t_max, a primitive kept that blocks nothing, the single-ray fallback forgetting the lanes it blocked
swap src/wavefront/packet64.rs 'let h = prim.intersect_fast(ray, t_max[g]);' 'let h = prim.intersect_fast(ray, t_max[g] * F8::splat(4.0));'
expect "cached blocker tested past t_max" --test packet64
swap src/wavefront/packet64.rs '*last = if all { q.blocker } else { u32::MAX };' '*last = if all { q.blocker } else { 0 };'
expect "cached blocker: kept a primitive that blocks nothing" --test packet64
swap src/wavefront/packet64.rs 'let mut b = q.blocked[g].to_array();' 'let mut b = [0.0f32; LANES];'
expect "cached blocker: single-ray fallback forgets its lanes" --test packet64
# The packet cull without branches (src/wavefront/packet64.rs, cull_boxes; tests/frustum.rs): near and far planes swapped, exits bounded on axes that are not usable
swap src/wavefront/packet64.rs 'let (near, far) = (F8::select(neg, max[a], min[a]), F8::select(neg, min[a], max[a]));' 'let (near, far) = (F8::select(neg, min[a], max[a]), F8::select(neg, max[a], min[a]));'
expect "packet cull with near and far swapped" --test frustum
swap src/wavefront/packet64.rs 'reach = F8::select(usable, hi, F8::splat(f32::INFINITY)).min_cs(reach);' 'reach = hi.min_cs(reach);'
expect "packet cull bounding exits on unusable axes" --test frustum
# The workers' prepare step (src/wavefront/mod.rs, prepare_worker; tests/prepare.rs): the queues written but not reserved at the render's bounds
swap src/wavefront/mod.rs '        ws.reserve(&bounds);
        ws.touch(&bounds);' '        ws.touch(&bounds);'
expect "prepare without reserving" --test prepare
# The prepare step without writing the queues' room (tests/prepare_pages.rs: resident memory must grow by most of a worker's queues)
swap src/wavefront/mod.rs '        ws.reserve(&bounds);
        ws.touch(&bounds);' '        ws.reserve(&bounds);'
expect "prepare without touching the queues" --test prepare_pages
# The least-area collapse (src/accel/wide.rs, Plan; its unit test plan_is_the_least_area_collapse): a cover kept when opening costs less, nodes given seven slots
swap src/accel/wide.rs 'if open < one { (open, j as u8) } else { (one, 0) }' 'if open > one { (open, j as u8) } else { (one, 0) }'
expect "collapse keeping the dearer cover" --lib accel::wide
swap src/accel/wide.rs 'let (inner, j) = share(&p, WIDTH).expect("WIDTH ≥ 2");' 'let (inner, j) = share(&p, WIDTH - 1).expect("WIDTH ≥ 2");'
expect "collapse into nodes of seven slots" --lib accel::wide
# Single rays over the wide tree (src/wavefront/traverse.rs; tests/bvh.rs against brute force): the far one of two entered children dropped; a hit lane's primitive taken from the leaf's first lane
swap src/wavefront/traverse.rs '                        stack[sp] = far;
                        sp += 1;
                        cur = near;' '                        let _ = far;
                        cur = near;'
expect "two entered children: the far one dropped" --test bvh traversal_
swap src/wavefront/traverse.rs '        self.all[self.first as usize + l]' '        self.all[self.first as usize + l * 0]'
expect "leaf ids: every lane the first primitive" --test bvh traversal_
# The 64-ray packets' closest-hit take (src/wavefront/packet64.rs; tests/packet64.rs against the reference): hits offered only when no lane hits
swap src/wavefront/packet64.rs '        if (h.mask & lanes).any() {
            self.best[g].offer(' '        if (h.mask & lanes).none() {
            self.best[g].offer('
expect "packet take skipping every hit" --test packet64
# The eye rays' shared origin (src/wavefront/packet64.rs, common_origin; its unit test): lane 0 of the first active group taken whether active or not
swap src/wavefront/packet64.rs 'let l0 = active[g0].move_mask().trailing_zeros() as usize;' 'let l0 = active[g0].move_mask().trailing_zeros() as usize * 0;'
expect "common origin: lane 0 whether active or not" --lib a_common_origin
# ... and equal up to the sign (so +0 stands for -0)
swap src/wavefront/packet64.rs 'let bits = o.map(|x| I8::splat(x.to_bits() as i32));' 'let bits = o.map(|x| I8::splat((x.to_bits() & 0x7fff_ffff) as i32));'
swap src/wavefront/packet64.rs 'bytemuck::cast::<F8, I8>(v).cmp_eq(b)' '(bytemuck::cast::<F8, I8>(v) & I8::splat(0x7fff_ffff)).cmp_eq(b)'
expect "common origin: signs ignored" --lib a_common_origin
# The leaf's vertices relative to the shared origin (tests/packet64.rs against the reference): the wrong axis subtracted
swap src/wavefront/packet64.rs 'F8::splat(o[r % 3])' 'F8::splat(o[(r + 1) % 3])'
expect "relative vertices: the wrong axis" --test packet64
