//! Geodesic distances across a mesh's faces by fast marching (Kimmel & Sethian 1998, in
//! the unfolding form): a vertex's distance comes through a triangle whose two other
//! vertices are known, as if from the virtual source that both their distances place in
//! the triangle's plane, unfolded across their edge; along an edge where no such front
//! crosses the opposite edge (obtuse triangles, the first ring, ridges). A march settles
//! a vertex before its best triangle may be known (obtuse corners), so a refinement
//! follows: every vertex again from each of its triangles and edges, from a work list
//! that a vertex which improves refills with its neighbours (values only fall), within
//! [`PASSES`] × V updates. On a jittered plane the march is 7 % off at worst and 0.5 %
//! on average, refined 0.3 % and 0.07 % (the edge graph: 35 % and 7 %; test
//! `geodesics_cross_the_faces_on_a_plane_and_a_sphere`); the refinement costs about what
//! the march does.
//!
//! Guarantees: the keys leave the heap in order (an update is never below the vertex
//! being settled), so every value is at most the edge graph's Dijkstra distance (each
//! edge update is taken too, and induction runs along Dijkstra's path); it is exact on
//! a flat mesh wherever the front reaches a vertex through a triangle from one straight
//! source (the virtual source is then the true one). Each vertex is settled once and
//! each settling makes at most `deg + 2·faces` updates: one heap pass, O((V + F) log V),
//! then at most `passes` × V refinement updates; it cannot loop. It must not change the
//! mesh.

use super::mu::{Item, Surface};
use std::collections::{BinaryHeap, VecDeque};

/// The distance to `c` through the triangle (a, b, c) with sides `ab`, `ac`, `bc`, a and
/// b at distances `ta`, `tb` from the source: the unfolded virtual source's distance when
/// its straight line to `c` crosses the edge ab, otherwise `None` (the edges carry it).
fn through_triangle(ab: f64, ac: f64, bc: f64, ta: f64, tb: f64) -> Option<f64> {
    if ab <= f64::EPSILON * (1.0 + ta.abs()) {
        return None;
    }
    // the plane: a at the origin, b at (ab, 0), c above the axis
    let cx = (ac * ac - bc * bc + ab * ab) / (2.0 * ab);
    let cy2 = ac * ac - cx * cx;
    if !(cy2 > 0.0) {
        return None;
    }
    let cy = cy2.sqrt();
    // the virtual source below the axis, at ta from a and tb from b
    let sx = (ta * ta - tb * tb + ab * ab) / (2.0 * ab);
    let sy2 = ta * ta - sx * sx;
    if !(sy2 >= 0.0) {
        return None;
    }
    let sy = -sy2.sqrt();
    // where the segment source → c crosses the axis; it must fall on the edge
    let px = sx + (cx - sx) * (-sy / (cy - sy));
    if !(0.0..=ab).contains(&px) {
        return None;
    }
    Some(((cx - sx).powi(2) + (cy - sy).powi(2)).sqrt())
}

/// Distances from `src` over the surface (`f64::INFINITY` off its component), the march
/// followed by a refinement of at most `passes` × V vertex updates.
pub(super) fn fast_marching(s: &Surface, src: u32, passes: usize) -> Vec<f64> {
    let nv = s.adj.len();
    let mut d = vec![f64::INFINITY; nv];
    let mut done = vec![false; nv];
    let mut h = BinaryHeap::new();
    d[src as usize] = 0.0;
    h.push(Item(0.0, src));
    while let Some(Item(dv, v)) = h.pop() {
        if done[v as usize] || dv > d[v as usize] {
            continue;
        }
        done[v as usize] = true;
        for &(w, l) in &s.adj[v as usize] {
            let nd = dv + l;
            if !done[w as usize] && nd < d[w as usize] {
                d[w as usize] = nd;
                h.push(Item(nd, w));
            }
        }
        for &([x, y], [xy, vx, vy]) in &s.fan[v as usize] {
            // the two other corners, each the target once
            for (known, target, vk, vt, kt) in [(x, y, vx, vy, xy), (y, x, vy, vx, xy)] {
                if done[known as usize] && !done[target as usize] {
                    if let Some(nd) = through_triangle(vk, vt, kt, dv, d[known as usize]) {
                        // never below the settled front: the keys leave the heap in order
                        let nd = nd.max(dv);
                        if nd < d[target as usize] {
                            d[target as usize] = nd;
                            h.push(Item(nd, target));
                        }
                    }
                }
            }
        }
    }
    // refinement: every vertex again from each of its triangles and edges, a vertex that
    // improves putting its neighbours back on the work list (where the march settled a
    // vertex before its best triangle was known: obtuse corners); at most `passes` × V
    // vertex updates
    if passes > 0 {
        let mut queue: VecDeque<u32> = (0..nv as u32).filter(|&v| d[v as usize].is_finite()).collect();
        let mut queued = vec![false; nv];
        for &v in &queue {
            queued[v as usize] = true;
        }
        let mut budget = passes * nv;
        while let Some(c) = queue.pop_front() {
            if budget == 0 {
                break;
            }
            budget -= 1;
            queued[c as usize] = false;
            let before = d[c as usize];
            let mut best = before;
            for &(w, l) in &s.adj[c as usize] {
                best = best.min(d[w as usize] + l);
            }
            for &([a, b], [ab, ac, bc]) in &s.fan[c as usize] {
                let (ta, tb) = (d[a as usize], d[b as usize]);
                if ta.is_finite() && tb.is_finite() {
                    if let Some(nd) = through_triangle(ab, ac, bc, ta, tb) {
                        best = best.min(nd);
                    }
                }
            }
            if best < before * (1.0 - TOLERANCE) {
                d[c as usize] = best;
                for &(w, _) in &s.adj[c as usize] {
                    if !queued[w as usize] {
                        queued[w as usize] = true;
                        queue.push_back(w);
                    }
                }
            }
        }
    }
    d
}

/// The refinement's budget for full accuracy: at most this many updates per vertex on
/// average (it stops earlier when nothing improves).
pub(super) const PASSES: usize = 3;

/// A refinement update counts (and refills the work list) when it lowers a distance by
/// more than this fraction: smaller gains only ripple.
const TOLERANCE: f64 = 1e-3;
