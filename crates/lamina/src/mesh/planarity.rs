//! Planarity testing with embedding: the left-right algorithm (de Fraysseix and
//! Rosenstiehl; in Brandes' 2009 formulation, "The Left-Right Planarity Test"), linear
//! time. For a planar graph it returns a rotation system — every vertex's neighbours in
//! clockwise order — whose faces are the faces of a plane drawing; for a non-planar one,
//! `None`. The proximity mesher (Dumitriu et al., SPEC §9) takes the faces of the graph of
//! Voronoi-adjacent sites from it.
//!
//! Three depth-first passes (orientation, testing, embedding) run recursively on a thread
//! with a stack sized for the graph, so deep graphs cannot overflow.
//! Must not: know about geometry.

use crate::error::{Error, Result};
use rustc_hash::FxHashMap;

const NIL: u32 = u32::MAX;

#[derive(Clone, Copy, Default, PartialEq, Eq, Debug)]
struct Interval {
    low: Option<u32>,
    high: Option<u32>,
}

impl Interval {
    fn empty(&self) -> bool {
        self.low.is_none() && self.high.is_none()
    }
}

#[derive(Clone, Copy, Debug)]
struct Pair {
    id: u32,
    left: Interval,
    right: Interval,
}

impl Pair {
    fn swap(&mut self) {
        std::mem::swap(&mut self.left, &mut self.right);
    }
}

/// A rotation system: for each vertex, its neighbours in clockwise order.
#[derive(Debug, Clone, PartialEq)]
pub struct Embedding {
    pub rotation: Vec<Vec<u32>>,
}

impl Embedding {
    /// The faces: cycles of vertices, each half-edge (v, w) in exactly one of them.
    pub fn faces(&self) -> Vec<Vec<u32>> {
        let n = self.rotation.len();
        let mut pos: Vec<FxHashMap<u32, usize>> = vec![FxHashMap::default(); n];
        for v in 0..n {
            for (i, &w) in self.rotation[v].iter().enumerate() {
                pos[v].insert(w, i);
            }
        }
        let mut used: FxHashMap<(u32, u32), bool> = FxHashMap::default();
        let mut faces = vec![];
        for v in 0..n as u32 {
            for &w in &self.rotation[v as usize] {
                if used.contains_key(&(v, w)) {
                    continue;
                }
                // walk: from half-edge (a, b), the next is (b, the neighbour of b
                // counter-clockwise after a)
                let mut face = vec![];
                let (mut a, mut b) = (v, w);
                for _ in 0..=2 * self.rotation.iter().map(Vec::len).sum::<usize>() {
                    if used.insert((a, b), true).is_some() {
                        break;
                    }
                    face.push(a);
                    let rb = &self.rotation[b as usize];
                    let i = pos[b as usize][&a];
                    let c = rb[(i + rb.len() - 1) % rb.len()];
                    (a, b) = (b, c);
                }
                faces.push(face);
            }
        }
        faces
    }
}

struct Lr<'g> {
    adj: &'g [Vec<u32>],
    height: Vec<u32>,
    parent_edge: Vec<u32>,
    /// Oriented edges: source, target; their index is looked up by (source, target).
    src: Vec<u32>,
    dst: Vec<u32>,
    index: FxHashMap<(u32, u32), u32>,
    out: Vec<Vec<u32>>,
    lowpt: Vec<u32>,
    lowpt2: Vec<u32>,
    nesting: Vec<i64>,
    refe: Vec<u32>,
    side: Vec<i8>,
    lowpt_edge: Vec<u32>,
    stack_bottom: Vec<u32>,
    stack: Vec<Pair>,
    next_pair: u32,
    left_ref: Vec<u32>,
    right_ref: Vec<u32>,
    /// The embedding under construction: per vertex, a cyclic list (cw / ccw links).
    cw: Vec<FxHashMap<u32, u32>>,
    ccw: Vec<FxHashMap<u32, u32>>,
    first: Vec<u32>,
}

impl<'g> Lr<'g> {
    fn top_id(&self) -> u32 {
        self.stack.last().map_or(NIL, |p| p.id)
    }

    fn conflicting(&self, i: &Interval, b: u32) -> bool {
        !i.empty() && i.high.is_some_and(|h| self.lowpt[h as usize] > self.lowpt[b as usize])
    }

    fn lowest(&self, p: &Pair) -> u32 {
        match (p.left.low, p.right.low) {
            (None, Some(r)) => self.lowpt[r as usize],
            (Some(l), None) => self.lowpt[l as usize],
            (Some(l), Some(r)) => self.lowpt[l as usize].min(self.lowpt[r as usize]),
            (None, None) => u32::MAX,
        }
    }

    fn orient(&mut self, v: u32) {
        let e = self.parent_edge[v as usize];
        for k in 0..self.adj[v as usize].len() {
            let w = self.adj[v as usize][k];
            if self.index.contains_key(&(v, w)) || self.index.contains_key(&(w, v)) {
                continue;
            }
            let vw = self.src.len() as u32;
            self.src.push(v);
            self.dst.push(w);
            self.index.insert((v, w), vw);
            self.out[v as usize].push(vw);
            let hv = self.height[v as usize];
            self.lowpt.push(hv);
            self.lowpt2.push(hv);
            self.nesting.push(0);
            if self.height[w as usize] == NIL {
                self.parent_edge[w as usize] = vw;
                self.height[w as usize] = hv + 1;
                self.orient(w);
            } else {
                self.lowpt[vw as usize] = self.height[w as usize];
            }
            let i = vw as usize;
            self.nesting[i] = 2 * self.lowpt[i] as i64 + i64::from(self.lowpt2[i] < hv);
            if e != NIL {
                let ei = e as usize;
                if self.lowpt[i] < self.lowpt[ei] {
                    self.lowpt2[ei] = self.lowpt[ei].min(self.lowpt2[i]);
                    self.lowpt[ei] = self.lowpt[i];
                } else if self.lowpt[i] > self.lowpt[ei] {
                    self.lowpt2[ei] = self.lowpt2[ei].min(self.lowpt[i]);
                } else {
                    self.lowpt2[ei] = self.lowpt2[ei].min(self.lowpt2[i]);
                }
            }
        }
    }

    fn test(&mut self, v: u32) -> bool {
        let e = self.parent_edge[v as usize];
        let outs = self.out[v as usize].clone();
        for (k, &ei) in outs.iter().enumerate() {
            let w = self.dst[ei as usize];
            self.stack_bottom[ei as usize] = self.top_id();
            if ei == self.parent_edge[w as usize] {
                if !self.test(w) {
                    return false;
                }
            } else {
                self.lowpt_edge[ei as usize] = ei;
                let id = self.next_pair;
                self.next_pair += 1;
                self.stack.push(Pair {
                    id,
                    left: Interval::default(),
                    right: Interval {
                        low: Some(ei),
                        high: Some(ei),
                    },
                });
            }
            if self.lowpt[ei as usize] < self.height[v as usize] {
                if k == 0 {
                    if e != NIL {
                        self.lowpt_edge[e as usize] = self.lowpt_edge[ei as usize];
                    }
                } else if !self.add_constraints(ei, e) {
                    return false;
                }
            }
        }
        if e != NIL {
            self.remove_back_edges(e);
        }
        true
    }

    fn add_constraints(&mut self, ei: u32, e: u32) -> bool {
        let id = self.next_pair;
        self.next_pair += 1;
        let mut p = Pair {
            id,
            left: Interval::default(),
            right: Interval::default(),
        };
        loop {
            let Some(mut q) = self.stack.pop() else { return false };
            if !q.left.empty() {
                q.swap();
            }
            if !q.left.empty() {
                return false;
            }
            let ql = q.right.low.expect("non-empty right");
            if self.lowpt[ql as usize] > self.lowpt[e as usize] {
                if p.right.empty() {
                    p.right = q.right;
                } else if let Some(pl) = p.right.low {
                    self.refe[pl as usize] = q.right.high.unwrap_or(NIL);
                }
                p.right.low = q.right.low;
            } else {
                self.refe[ql as usize] = self.lowpt_edge[e as usize];
            }
            if self.top_id() == self.stack_bottom[ei as usize] {
                break;
            }
        }
        while let Some(top) = self.stack.last().copied() {
            if !(self.conflicting(&top.left, ei) || self.conflicting(&top.right, ei)) {
                break;
            }
            let mut q = self.stack.pop().expect("top exists");
            if self.conflicting(&q.right, ei) {
                q.swap();
            }
            if self.conflicting(&q.right, ei) {
                return false;
            }
            if let Some(pl) = p.right.low {
                self.refe[pl as usize] = q.right.high.unwrap_or(NIL);
            }
            if q.right.low.is_some() {
                p.right.low = q.right.low;
            }
            if p.left.empty() {
                p.left = q.left;
            } else if let Some(pl) = p.left.low {
                self.refe[pl as usize] = q.left.high.unwrap_or(NIL);
            }
            p.left.low = q.left.low;
        }
        if !(p.left.empty() && p.right.empty()) {
            self.stack.push(p);
        }
        true
    }

    fn remove_back_edges(&mut self, e: u32) {
        let u = self.src[e as usize];
        let hu = self.height[u as usize];
        while let Some(top) = self.stack.last().copied() {
            if self.lowest(&top) != hu {
                break;
            }
            self.stack.pop();
            if let Some(l) = top.left.low {
                self.side[l as usize] = -1;
            }
        }
        if let Some(mut p) = self.stack.pop() {
            while let Some(h) = p.left.high {
                if self.dst[h as usize] != u {
                    break;
                }
                let r = self.refe[h as usize];
                p.left.high = (r != NIL).then_some(r);
            }
            if p.left.high.is_none() {
                if let Some(l) = p.left.low {
                    self.refe[l as usize] = p.right.low.unwrap_or(NIL);
                    self.side[l as usize] = -1;
                    p.left.low = None;
                }
            }
            while let Some(h) = p.right.high {
                if self.dst[h as usize] != u {
                    break;
                }
                let r = self.refe[h as usize];
                p.right.high = (r != NIL).then_some(r);
            }
            if p.right.high.is_none() {
                if let Some(r) = p.right.low {
                    self.refe[r as usize] = p.left.low.unwrap_or(NIL);
                    self.side[r as usize] = -1;
                    p.right.low = None;
                }
            }
            self.stack.push(p);
        }
        if self.lowpt[e as usize] < hu {
            if let Some(top) = self.stack.last() {
                let (hl, hr) = (top.left.high, top.right.high);
                self.refe[e as usize] = match (hl, hr) {
                    (Some(l), None) => l,
                    (Some(l), Some(r)) if self.lowpt[l as usize] > self.lowpt[r as usize] => l,
                    (_, Some(r)) => r,
                    (None, None) => NIL,
                };
            }
        }
    }

    /// The final side of an edge, following its reference chain (iteratively).
    fn sign(&mut self, e: u32) -> i8 {
        let mut chain = vec![];
        let mut x = e;
        while self.refe[x as usize] != NIL {
            chain.push(x);
            x = self.refe[x as usize];
        }
        for &y in chain.iter().rev() {
            let r = self.refe[y as usize];
            self.side[y as usize] *= self.side[r as usize];
            self.refe[y as usize] = NIL;
        }
        self.side[e as usize]
    }

    fn add_cw(&mut self, v: u32, w: u32, reference: u32) {
        let vi = v as usize;
        if reference == NIL {
            self.cw[vi].insert(w, w);
            self.ccw[vi].insert(w, w);
            self.first[vi] = w;
            return;
        }
        let after = self.cw[vi][&reference];
        self.cw[vi].insert(reference, w);
        self.cw[vi].insert(w, after);
        self.ccw[vi].insert(after, w);
        self.ccw[vi].insert(w, reference);
    }

    fn add_ccw(&mut self, v: u32, w: u32, reference: u32) {
        if reference == NIL {
            self.add_cw(v, w, NIL);
            return;
        }
        let before = self.ccw[v as usize][&reference];
        self.add_cw(v, w, before);
        if reference == self.first[v as usize] {
            self.first[v as usize] = w;
        }
    }

    fn add_first(&mut self, v: u32, w: u32) {
        let f = self.first[v as usize];
        if f == NIL {
            self.add_cw(v, w, NIL);
        } else {
            self.add_ccw(v, w, f);
        }
        self.first[v as usize] = w;
    }

    fn embed(&mut self, v: u32) {
        let outs = self.out[v as usize].clone();
        for ei in outs {
            let w = self.dst[ei as usize];
            if ei == self.parent_edge[w as usize] {
                self.add_first(w, v);
                self.left_ref[v as usize] = w;
                self.right_ref[v as usize] = w;
                self.embed(w);
            } else if self.side[ei as usize] == 1 {
                let r = self.right_ref[w as usize];
                self.add_cw(w, v, r);
            } else {
                let l = self.left_ref[w as usize];
                self.add_ccw(w, v, l);
                self.left_ref[w as usize] = v;
            }
        }
    }
}

/// A planar embedding of the simple graph on `n` vertices with edges `edges` (self loops,
/// repeated edges and edges to vertices ≥ n are ignored), or `None` if it is not planar.
///
/// # Errors
/// `Error::Invalid` if the worker thread cannot be started or fails (a bug: reported,
/// never mistaken for "not planar").
pub fn planar_embedding(n: usize, edges: &[(u32, u32)]) -> Result<Option<Embedding>> {
    let mut adj: Vec<Vec<u32>> = vec![vec![]; n];
    let mut seen: FxHashMap<(u32, u32), ()> = FxHashMap::default();
    for &(a, b) in edges {
        if a == b || a as usize >= n || b as usize >= n || seen.insert((a.min(b), a.max(b)), ()).is_some() {
            continue;
        }
        adj[a as usize].push(b);
        adj[b as usize].push(a);
    }
    let m = seen.len();
    if n > 2 && m > 3 * n - 6 {
        return Ok(None);
    }
    // the three passes recurse as deep as the graph: give them a stack to match
    let stack = (64 << 20).max(n.saturating_mul(2048));
    std::thread::scope(|s| {
        let h = std::thread::Builder::new()
            .stack_size(stack)
            .spawn_scoped(s, || run(&adj))
            .map_err(|e| Error::invalid(format!("planarity test: cannot start its thread: {e}")))?;
        h.join()
            .map_err(|_| Error::invalid("planarity test: internal error (a bug in lamina, please report it)"))
    })
}

fn run(adj: &[Vec<u32>]) -> Option<Embedding> {
    let n = adj.len();
    let mut lr = Lr {
        adj,
        height: vec![NIL; n],
        parent_edge: vec![NIL; n],
        src: vec![],
        dst: vec![],
        index: FxHashMap::default(),
        out: vec![vec![]; n],
        lowpt: vec![],
        lowpt2: vec![],
        nesting: vec![],
        refe: vec![],
        side: vec![],
        lowpt_edge: vec![],
        stack_bottom: vec![],
        stack: vec![],
        next_pair: 0,
        left_ref: vec![NIL; n],
        right_ref: vec![NIL; n],
        cw: vec![FxHashMap::default(); n],
        ccw: vec![FxHashMap::default(); n],
        first: vec![NIL; n],
    };
    let mut roots = vec![];
    for v in 0..n as u32 {
        if lr.height[v as usize] == NIL {
            lr.height[v as usize] = 0;
            roots.push(v);
            lr.orient(v);
        }
    }
    let me = lr.src.len();
    lr.refe = vec![NIL; me];
    lr.side = vec![1; me];
    lr.lowpt_edge = vec![NIL; me];
    lr.stack_bottom = vec![NIL; me];
    for v in 0..n {
        let mut o = std::mem::take(&mut lr.out[v]);
        o.sort_by_key(|&e| lr.nesting[e as usize]);
        lr.out[v] = o;
    }
    for &r in &roots {
        if !lr.test(r) {
            return None;
        }
    }
    for e in 0..me as u32 {
        let s = lr.sign(e);
        lr.nesting[e as usize] *= i64::from(s);
    }
    for v in 0..n {
        let mut o = std::mem::take(&mut lr.out[v]);
        o.sort_by_key(|&e| lr.nesting[e as usize]);
        lr.out[v] = o.clone();
        let mut prev = NIL;
        for e in o {
            let w = lr.dst[e as usize];
            lr.add_cw(v as u32, w, prev);
            prev = w;
        }
    }
    for &r in &roots {
        lr.embed(r);
    }
    let rotation = (0..n)
        .map(|v| {
            let mut order = vec![];
            let f = lr.first[v];
            if f != NIL {
                let mut w = f;
                loop {
                    order.push(w);
                    w = lr.cw[v][&w];
                    if w == f || order.len() > adj[v].len() {
                        break;
                    }
                }
            }
            order
        })
        .collect();
    Some(Embedding { rotation })
}
