//! An incremental Delaunay triangulation on a Guibas–Stolfi quad-edge, made robust —
//! the data structure and insertion of the thesis's §4.1, without its failures:
//! - predicates are Shewchuk's exact adaptive orient2d/incircle (`robust`), so every
//!   left/right and in-circle answer is the true one for the given doubles;
//! - degenerate cases have explicit rules: a point equal to a vertex is dropped (its id
//!   maps to that vertex), a point on an edge splits it, four cocircular points are
//!   left unflipped (incircle = 0 is not a violation);
//! - point location is a visibility walk, which terminates on a Delaunay triangulation
//!   with exact predicates (Edelsbrunner 1989); it is also capped at a number of steps
//!   proportional to the edge count, after which the face is found by a pass over all
//!   edges — so location always terminates, whatever happens.
//!
//! Points are inserted in the order given (scan by scan: each walk starts where the last
//! insertion ended). A bounding triangle far outside the points is the initial
//! subdivision, as in the thesis; triangles touching it are left out of the output.
//! Must not: know about scans or 3D (the viewpoint mesher maps points to 2D first).

use crate::error::{Error, Result};

const NONE: u32 = u32::MAX;

fn orient(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> f64 {
    robust::orient2d(
        robust::Coord { x: a[0], y: a[1] },
        robust::Coord { x: b[0], y: b[1] },
        robust::Coord { x: c[0], y: c[1] },
    )
}

/// > 0 when d is strictly inside the circle through a, b, c (counter-clockwise).
fn incircle(a: [f64; 2], b: [f64; 2], c: [f64; 2], d: [f64; 2]) -> f64 {
    robust::incircle(
        robust::Coord { x: a[0], y: a[1] },
        robust::Coord { x: b[0], y: b[1] },
        robust::Coord { x: c[0], y: c[1] },
        robust::Coord { x: d[0], y: d[1] },
    )
}

/// The subdivision. Directed edge e = 4q + r is rotation r of quad-edge q.
#[derive(Debug, Clone)]
pub struct Delaunay {
    pts: Vec<[f64; 2]>,
    /// onext of each directed edge.
    next: Vec<u32>,
    /// Origin vertex of each primal directed edge (NONE for dual edges and free slots).
    org: Vec<u32>,
    free: Vec<u32>,
    /// For each input point, the vertex that holds it (a duplicate maps to the first).
    pub vertex_of: Vec<u32>,
    start: u32,
    /// Walks that hit the step cap and fell back to the full search.
    pub fallbacks: usize,
}

#[inline]
fn rot(e: u32) -> u32 {
    (e & !3) | ((e + 1) & 3)
}
#[inline]
fn sym(e: u32) -> u32 {
    (e & !3) | ((e + 2) & 3)
}
#[inline]
fn rot_inv(e: u32) -> u32 {
    (e & !3) | ((e + 3) & 3)
}

impl Delaunay {
    fn onext(&self, e: u32) -> u32 {
        self.next[e as usize]
    }
    fn oprev(&self, e: u32) -> u32 {
        rot(self.onext(rot(e)))
    }
    fn lnext(&self, e: u32) -> u32 {
        rot(self.onext(rot_inv(e)))
    }
    fn dest(&self, e: u32) -> u32 {
        self.org[sym(e) as usize]
    }
    fn p(&self, v: u32) -> [f64; 2] {
        self.pts[v as usize]
    }

    fn make_edge(&mut self, a: u32, b: u32) -> u32 {
        let q = match self.free.pop() {
            Some(q) => q,
            None => {
                let q = (self.next.len() / 4) as u32;
                self.next.extend_from_slice(&[0; 4]);
                self.org.extend_from_slice(&[NONE; 4]);
                q
            }
        };
        let e = 4 * q;
        self.next[e as usize] = e;
        self.next[e as usize + 1] = e + 3;
        self.next[e as usize + 2] = e + 2;
        self.next[e as usize + 3] = e + 1;
        self.org[e as usize] = a;
        self.org[e as usize + 2] = b;
        e
    }

    fn splice(&mut self, a: u32, b: u32) {
        let alpha = rot(self.onext(a));
        let beta = rot(self.onext(b));
        let (an, bn) = (self.onext(a), self.onext(b));
        let (aln, bln) = (self.onext(alpha), self.onext(beta));
        self.next[a as usize] = bn;
        self.next[b as usize] = an;
        self.next[alpha as usize] = bln;
        self.next[beta as usize] = aln;
    }

    fn connect(&mut self, a: u32, b: u32) -> u32 {
        let e = self.make_edge(self.dest(a), self.org[b as usize]);
        let ln = self.lnext(a);
        self.splice(e, ln);
        self.splice(sym(e), b);
        e
    }

    fn delete_edge(&mut self, e: u32) {
        let op = self.oprev(e);
        self.splice(e, op);
        let ops = self.oprev(sym(e));
        self.splice(sym(e), ops);
        let q = e / 4;
        for k in 0..4 {
            self.org[(4 * q + k) as usize] = NONE;
        }
        self.free.push(q);
    }

    fn swap(&mut self, e: u32) {
        let a = self.oprev(e);
        let b = self.oprev(sym(e));
        self.splice(e, a);
        self.splice(sym(e), b);
        let la = self.lnext(a);
        self.splice(e, la);
        let lb = self.lnext(b);
        self.splice(sym(e), lb);
        self.org[e as usize] = self.dest(a);
        self.org[sym(e) as usize] = self.dest(b);
    }

    fn right_of(&self, x: [f64; 2], e: u32) -> bool {
        orient(x, self.p(self.dest(e)), self.p(self.org[e as usize])) > 0.0
    }

    fn on_edge(&self, x: [f64; 2], e: u32) -> bool {
        let (a, b) = (self.p(self.org[e as usize]), self.p(self.dest(e)));
        orient(a, b, x) == 0.0
            && x[0] >= a[0].min(b[0])
            && x[0] <= a[0].max(b[0])
            && x[1] >= a[1].min(b[1])
            && x[1] <= a[1].max(b[1])
    }

    /// A triangulation of the box [lo, hi] grown far out (the initial subdivision).
    ///
    /// # Errors
    /// `Error::Invalid` for non-finite bounds.
    pub fn new(lo: [f64; 2], hi: [f64; 2]) -> Result<Delaunay> {
        if !lo.iter().chain(&hi).all(|v| v.is_finite()) {
            return Err(Error::invalid("quad-edge: the bounds must be finite"));
        }
        let c = [(lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0];
        let r = ((hi[0] - lo[0]).max(hi[1] - lo[1])).max(1e-9) * 1e3;
        let mut d = Delaunay {
            pts: vec![
                [c[0] - 2.0 * r, c[1] - r],
                [c[0] + 2.0 * r, c[1] - r],
                [c[0], c[1] + 2.0 * r],
            ],
            next: vec![],
            org: vec![],
            free: vec![],
            vertex_of: vec![],
            start: 0,
            fallbacks: 0,
        };
        let a = d.make_edge(0, 1);
        let b = d.make_edge(1, 2);
        d.splice(sym(a), b);
        d.connect(b, a);
        d.start = a;
        Ok(d)
    }

    fn dprev(&self, e: u32) -> u32 {
        rot_inv(self.onext(rot_inv(e)))
    }

    /// An edge whose left triangle contains x (on its boundary or inside): Guibas and
    /// Stolfi's walk, capped at `4·edges + 16` steps, then a pass over all edges.
    fn locate(&mut self, x: [f64; 2]) -> u32 {
        let mut e = self.start;
        let cap = 4 * self.next.len() + 16;
        for _ in 0..cap {
            if self.org[e as usize] == NONE {
                break;
            }
            if x == self.p(self.org[e as usize]) || x == self.p(self.dest(e)) {
                return e;
            }
            if self.right_of(x, e) {
                e = sym(e);
            } else if !self.right_of(x, self.onext(e)) {
                e = self.onext(e);
            } else if !self.right_of(x, self.dprev(e)) {
                e = self.dprev(e);
            } else {
                return e;
            }
        }
        self.fallbacks += 1;
        for q in 0..(self.next.len() / 4) as u32 {
            for e in [4 * q, 4 * q + 2] {
                if self.org[e as usize] == NONE {
                    continue;
                }
                let b = self.lnext(e);
                let c = self.lnext(b);
                let inner = !(self.org[e as usize] < 3 && self.org[b as usize] < 3 && self.org[c as usize] < 3)
                    || orient(
                        self.p(self.org[e as usize]),
                        self.p(self.org[b as usize]),
                        self.p(self.org[c as usize]),
                    ) > 0.0;
                if inner && self.lnext(c) == e && !self.right_of(x, e) && !self.right_of(x, b) && !self.right_of(x, c) {
                    return e;
                }
            }
        }
        self.start
    }

    /// Inserts a point (Guibas and Stolfi's InsertSite); returns the vertex that holds it
    /// (an existing one for a duplicate).
    ///
    /// # Errors
    /// `Error::Invalid` for a non-finite point or one outside the bounding triangle.
    pub fn insert(&mut self, x: [f64; 2]) -> Result<u32> {
        if !crate::geom::all_finite(&x) {
            return Err(Error::invalid("quad-edge: a point is not finite"));
        }
        let (s0, s1, s2) = (self.pts[0], self.pts[1], self.pts[2]);
        if orient(s0, s1, x) <= 0.0 || orient(s1, s2, x) <= 0.0 || orient(s2, s0, x) <= 0.0 {
            return Err(Error::invalid("quad-edge: a point lies outside the bounding triangle"));
        }
        let mut e = self.locate(x);
        for v in [self.org[e as usize], self.dest(e)] {
            if x == self.p(v) {
                self.vertex_of.push(v);
                return Ok(v);
            }
        }
        // on an edge of its triangle: remove that edge, so x lies inside a quadrilateral
        let mut t = e;
        for _ in 0..3 {
            if self.on_edge(x, t) {
                e = self.oprev(t);
                self.delete_edge(t);
                break;
            }
            t = self.lnext(t);
        }
        let v = self.pts.len() as u32;
        self.pts.push(x);
        self.vertex_of.push(v);
        // connect x to every vertex of the face
        let mut base = self.make_edge(self.org[e as usize], v);
        self.splice(base, e);
        let start = base;
        loop {
            base = self.connect(e, sym(base));
            e = self.oprev(base);
            if self.lnext(e) == start {
                break;
            }
        }
        // legalize the edges opposite x (a bounded loop: each step flips or moves on
        // around x's star; the cap is a guard)
        let cap = 8 * self.next.len() + 64;
        for _ in 0..cap {
            let t = self.oprev(e);
            let td = self.dest(t);
            if self.right_of(self.p(td), e)
                && incircle(self.p(self.org[e as usize]), self.p(td), self.p(self.dest(e)), x) > 0.0
            {
                self.swap(e);
                e = self.oprev(e);
            } else if self.onext(e) == start {
                break;
            } else {
                e = sym(self.onext(self.onext(e)));
            }
        }
        self.start = start;
        Ok(v)
    }

    /// Every live primal directed edge e with the next two edges around its left face,
    /// and whether that face closes after three (a triangle).
    fn left_faces(&self) -> impl Iterator<Item = (u32, u32, u32, bool)> + '_ {
        (0..(self.next.len() / 4) as u32)
            .flat_map(|q| [4 * q, 4 * q + 2])
            .filter(|&e| self.org[e as usize] != NONE)
            .map(|e| {
                let b = self.lnext(e);
                let c = self.lnext(b);
                (e, b, c, self.lnext(c) == e)
            })
    }

    /// The triangles (vertex ids, counter-clockwise) not touching the bounding triangle.
    pub fn triangles(&self) -> Vec<[u32; 3]> {
        self.left_faces()
            // each triangle once: from its smallest directed edge
            .filter(|&(e, b, c, tri)| tri && e < b && e < c)
            .map(|(e, b, c, _)| [self.org[e as usize], self.org[b as usize], self.org[c as usize]])
            .filter(|t| t.iter().all(|&v| v >= 3) && orient(self.p(t[0]), self.p(t[1]), self.p(t[2])) > 0.0)
            .collect()
    }

    /// The vertices' coordinates (the first three are the bounding triangle).
    pub fn points(&self) -> &[[f64; 2]] {
        &self.pts
    }

    /// Checks the subdivision: every face incident to a live edge is a counter-clockwise
    /// triangle (or the outer face of the bounding triangle), and no edge fails the
    /// Delaunay test (the far vertex strictly inside the circumcircle).
    pub fn check(&self) -> std::result::Result<(), String> {
        for (e, b, c, tri) in self.left_faces() {
            if !tri {
                return Err(format!("face of edge {e} is not a triangle"));
            }
            let t = [self.org[e as usize], self.org[b as usize], self.org[c as usize]];
            let o = orient(self.p(t[0]), self.p(t[1]), self.p(t[2]));
            let outer = t.iter().all(|&v| v < 3);
            if o <= 0.0 && !outer {
                return Err(format!("triangle {t:?} is not counter-clockwise"));
            }
            if !outer {
                // the triangle across edge e
                let s = sym(e);
                let far = self.dest(self.lnext(s));
                let t2 = [self.org[s as usize], self.dest(s), far];
                let outer2 = t2.iter().all(|&v| v < 3);
                if !outer2 && incircle(self.p(t[0]), self.p(t[1]), self.p(t[2]), self.p(far)) > 0.0 {
                    return Err(format!("edge {:?} is not locally Delaunay", (t[0], t[1])));
                }
            }
        }
        Ok(())
    }
}
