//! RRT-Connect (Kuffner & LaValle 2000) with preallocated struct-of-arrays trees.

use std::time::{Duration, Instant};

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::{MotionValidator, PlanStatus};

/// Options. Defaults in brackets.
#[derive(Debug, Clone, PartialEq)]
pub struct RrtConnectOptions {
    /// Largest joint-space step of one extension (Euclidean, rad) [1.0].
    pub range: f64,
    /// Iteration budget [200000].
    pub max_iterations: usize,
    /// Time budget [1 s].
    pub timeout: Duration,
    /// Seed of the sampler [0].
    pub seed: u64,
}

impl Default for RrtConnectOptions {
    fn default() -> Self {
        RrtConnectOptions {
            range: 1.0,
            max_iterations: 200_000,
            timeout: Duration::from_secs(1),
            seed: 0,
        }
    }
}

/// Outcome of one extension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Extend {
    /// The target was reached.
    Reached,
    /// A step towards it was added.
    Advanced,
    /// The step collided.
    Trapped,
}

/// A tree: nodes in one flat buffer, parents by index.
struct Tree {
    dof: usize,
    nodes: Vec<f64>,
    parents: Vec<u32>,
}

impl Tree {
    fn new(dof: usize, cap: usize) -> Tree {
        Tree {
            dof,
            nodes: Vec::with_capacity(cap * dof),
            parents: Vec::with_capacity(cap),
        }
    }
    fn len(&self) -> usize {
        self.parents.len()
    }
    fn node(&self, i: usize) -> &[f64] {
        &self.nodes[i * self.dof..(i + 1) * self.dof]
    }
    fn push(&mut self, q: &[f64], parent: u32) -> usize {
        self.nodes.extend_from_slice(q);
        self.parents.push(parent);
        self.len() - 1
    }
    fn nearest(&self, q: &[f64]) -> usize {
        let mut best = (f64::INFINITY, 0);
        for i in 0..self.len() {
            let n = self.node(i);
            let mut d = 0.0;
            for j in 0..self.dof {
                let e = n[j] - q[j];
                d += e * e;
            }
            if d < best.0 {
                best = (d, i);
            }
        }
        best.1
    }
    fn path_to_root(&self, mut i: usize) -> Vec<Vec<f64>> {
        let mut out = vec![self.node(i).to_vec()];
        while self.parents[i] != u32::MAX {
            i = self.parents[i] as usize;
            out.push(self.node(i).to_vec());
        }
        out
    }
}

/// The planner over a motion validator.
pub struct RrtConnect<'a> {
    validator: &'a MotionValidator,
    opts: RrtConnectOptions,
}

impl<'a> RrtConnect<'a> {
    /// A planner with its options.
    pub fn new(validator: &'a MotionValidator, opts: RrtConnectOptions) -> Self {
        RrtConnect { validator, opts }
    }

    fn extend(&self, tree: &mut Tree, target: &[f64], new: &mut [f64]) -> (Extend, usize) {
        let near = tree.nearest(target);
        let qn = tree.node(near).to_vec();
        let d: f64 = qn
            .iter()
            .zip(target)
            .map(|(a, b)| (a - b) * (a - b))
            .sum::<f64>()
            .sqrt();
        let reached = d <= self.opts.range;
        let t = if reached { 1.0 } else { self.opts.range / d };
        for j in 0..new.len() {
            new[j] = qn[j] + (target[j] - qn[j]) * t;
        }
        if self.validator.edge_valid(&qn, new) {
            let id = tree.push(new, near as u32);
            (
                if reached {
                    Extend::Reached
                } else {
                    Extend::Advanced
                },
                id,
            )
        } else {
            (Extend::Trapped, near)
        }
    }

    /// Grows trees from `start` and from every goal; returns status, raw path, iterations.
    pub fn solve(
        &mut self,
        start: &[f64],
        goals: &[Vec<f64>],
        t0: Instant,
    ) -> (PlanStatus, Vec<Vec<f64>>, usize) {
        let dof = start.len();
        let c = self.validator.checker().chain();
        let (lo, hi) = (c.lower().to_vec(), c.upper().to_vec());
        let mut rng = ChaCha8Rng::seed_from_u64(self.opts.seed);
        let cap = 4096;
        let mut ta = Tree::new(dof, cap);
        let mut tb = Tree::new(dof, cap);
        ta.push(start, u32::MAX);
        for g in goals {
            tb.push(g, u32::MAX);
        }
        // Direct connection first.
        for g in goals {
            if self.validator.edge_valid(start, g) {
                return (PlanStatus::Solved, vec![start.to_vec(), g.clone()], 0);
            }
        }
        let mut a_is_start = true;
        let mut q_rand = vec![0.0; dof];
        let mut q_new = vec![0.0; dof];
        let mut q_conn = vec![0.0; dof];
        for it in 1..=self.opts.max_iterations {
            if it % 8 == 0 && t0.elapsed() > self.opts.timeout {
                return (PlanStatus::Timeout, Vec::new(), it);
            }
            for j in 0..dof {
                q_rand[j] = if hi[j] > lo[j] {
                    rng.random_range(lo[j]..hi[j])
                } else {
                    lo[j]
                };
            }
            let (ext, ia) = self.extend(&mut ta, &q_rand, &mut q_new);
            if ext != Extend::Trapped {
                let target = ta.node(ia).to_vec();
                // Connect: extend the other tree towards the new node until reached or trapped.
                loop {
                    let (e, ib) = self.extend(&mut tb, &target, &mut q_conn);
                    match e {
                        Extend::Reached => {
                            let mut pa = ta.path_to_root(ia);
                            let pb = tb.path_to_root(ib);
                            pa.reverse();
                            // pb starts at the node equal to target: skip the duplicate.
                            pa.extend(pb.into_iter().skip(1));
                            if !a_is_start {
                                pa.reverse();
                            }
                            return (PlanStatus::Solved, pa, it);
                        }
                        Extend::Advanced => continue,
                        Extend::Trapped => break,
                    }
                }
            }
            std::mem::swap(&mut ta, &mut tb);
            a_is_start = !a_is_start;
        }
        (
            PlanStatus::IterationLimit,
            Vec::new(),
            self.opts.max_iterations,
        )
    }
}
