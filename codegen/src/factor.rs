//! Sum factoring: rewrites a traced DAG so that every sum collects its like terms and pulls
//! shared multipliers out (greedy Horner), e.g. `c2·k₁·x − c2·k₂·y` → `c2·(k₁·x − k₂·y)` and
//! `k₁·x − k₂·x` → `(k₁ − k₂)·x`.
//!
//! A sum is flattened through the sums, negations and products that are used once (a node
//! used more than once stays one shared term, so sharing is never undone, except as
//! [`SharedScaled::Dissolved`] says) into signed terms `coefficient · Π factors`; a constant
//! multiple of a sum, k·(x + y), with the sum used only there, is distributed (k·x + k·y), so
//! that its terms meet their like terms outside it. Terms with equal factors are merged by
//! adding their coefficients. Then, recursively, the factor that appears in the most terms (at
//! least two) is pulled out of those terms; when no factor is shared, terms with an equal
//! |coefficient| ≠ 1 share that coefficient. Each pull over k terms saves k − 1
//! multiplications. Optionally ([`SharedScaled::Dissolved`]) a shared constant multiple `k·y`
//! enters a term as k and y, so that it can merge or be pulled with the other terms in y. The
//! rewrite changes the order of floating-point operations, not the value: results differ from
//! the unfactored graph by rounding only.

use crate::fast_hash::FastMap as HashMap;
use std::collections::BTreeMap;

use crate::coefficients::Numbers;
use crate::expr::{ExprId, Graph, Node};

/// One term of a flattened sum: coefficient · Π factors (factors are ids in the new graph,
/// sorted, repeats allowed).
#[derive(Clone, Debug)]
struct Term {
    coefficient: f64,
    factors: Vec<ExprId>,
}

/// What a term does with a factor `k·y` (a constant times a node) that other nodes use too.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SharedScaled {
    /// Keeps `k·y` as one factor (the shared node is reused).
    Kept,
    /// Multiplies k into the term's coefficient and collects y as if the term read it directly,
    /// so the term can merge with others in y (`a·(k·y) + b·y` → `(a k + b)·y`) or join the
    /// Horner pulls of y's factors. Every user does so, so k·y itself is built only where it
    /// is an output or the operand of a reciprocal; and a product y that only k·y reads is
    /// flattened into each user, its multiplications repeated there. Not always shorter,
    /// hence the generator's refactoring rounds, which try both modes.
    Dissolved,
}

struct Rewriter<'a> {
    source: &'a Graph,
    shared_scaled: SharedScaled,
    target: Graph,
    uses: Vec<u32>,
    done: HashMap<ExprId, ExprId>,
}

/// Rewrites the DAG of `outputs` in `source` into a new graph; returns it with the outputs'
/// ids in it (same order). `shared_scaled` says how shared constant multiples enter a sum.
pub fn factor_sums(
    source: &Graph,
    outputs: &[ExprId],
    shared_scaled: SharedScaled,
) -> (Graph, Vec<ExprId>) {
    let nodes = source.nodes();
    let mut uses = vec![0u32; nodes.len()];
    let mut reachable = vec![false; nodes.len()];
    for o in outputs {
        reachable[o.0 as usize] = true;
        uses[o.0 as usize] += 1;
    }
    for k in (0..nodes.len()).rev() {
        if !reachable[k] {
            continue;
        }
        for c in children(&nodes[k]) {
            reachable[c.0 as usize] = true;
            uses[c.0 as usize] += 1;
        }
    }
    let mut rewriter = Rewriter {
        source,
        shared_scaled,
        target: source.sibling(),
        uses,
        done: HashMap::default(),
    };
    let new_outputs = outputs.iter().map(|&o| rewriter.rebuild(o)).collect();
    (rewriter.target, new_outputs)
}

fn children(node: &Node) -> Vec<ExprId> {
    match *node {
        Node::Const(_) | Node::Var(_) => vec![],
        Node::Add(a, b) | Node::Mul(a, b) => vec![a, b],
        Node::Neg(a) | Node::Recip(a) => vec![a],
    }
}

impl Rewriter<'_> {
    /// Arithmetic on coefficients (recording β-dependent ones in a parametric trace).
    fn numbers(&self) -> Numbers<'_> {
        self.target.numbers()
    }

    /// The node `id` of the source graph, rebuilt in the target graph.
    fn rebuild(&mut self, id: ExprId) -> ExprId {
        if let Some(&done) = self.done.get(&id) {
            return done;
        }
        let built = match self.source.node(id) {
            Node::Const(bits) => self.target.constant(f64::from_bits(bits)),
            Node::Var(input) => self.target.var(input),
            Node::Recip(a) => {
                let a = self.rebuild(a);
                self.target.add(Node::Recip(a))
            }
            Node::Add(..) | Node::Neg(_) | Node::Mul(..) => {
                let mut terms = Vec::new();
                self.collect_sum(id, 1.0, true, &mut terms);
                let terms = merge_like_terms(terms, self.numbers());
                self.build_sum(terms)
            }
        };
        self.done.insert(id, built);
        built
    }

    /// True if `id` may be dissolved into its parent (used once, and not the node being built).
    fn dissolves(&self, id: ExprId, root: bool) -> bool {
        root || self.uses[id.0 as usize] == 1
    }

    /// Appends the terms of `sign · id` to `terms`.
    fn collect_sum(&mut self, id: ExprId, sign: f64, root: bool, terms: &mut Vec<Term>) {
        match self.source.node(id) {
            Node::Add(a, b) if self.dissolves(id, root) => {
                self.collect_sum(a, sign, false, terms);
                self.collect_sum(b, sign, false, terms);
            }
            Node::Neg(a) if self.dissolves(id, root) => {
                let negated = self.numbers().neg(sign);
                self.collect_sum(a, negated, false, terms);
            }
            Node::Mul(a, b) if self.dissolves(id, root) => match self.scaled_sum(a, b) {
                // k·(x + y) used once, of a sum used once: its terms join this sum as k·x + k·y
                Some((k, sum)) => {
                    let scaled = self.numbers().mul(sign, k);
                    self.collect_sum(sum, scaled, false, terms);
                }
                None => self.push_term(id, sign, root, terms),
            },
            _ => self.push_term(id, sign, root, terms),
        }
    }

    /// Appends `sign · id` to `terms` as one term (`id` flattened as a product).
    fn push_term(&mut self, id: ExprId, sign: f64, root: bool, terms: &mut Vec<Term>) {
        let mut term = Term {
            coefficient: sign,
            factors: Vec::new(),
        };
        self.collect_product(id, root, &mut term);
        term.factors.sort();
        terms.push(term);
    }

    /// (k, s) if one of `a`, `b` is the constant k and the other a sum s used only here.
    fn scaled_sum(&self, a: ExprId, b: ExprId) -> Option<(f64, ExprId)> {
        let (k, s) = match (self.source.constant_value(a), self.source.constant_value(b)) {
            (Some(k), None) => (k, b),
            (None, Some(k)) => (k, a),
            _ => return None,
        };
        // (a canonical product has no negated operand)
        let is_sum = matches!(self.source.node(s), Node::Add(..));
        (is_sum && self.dissolves(s, false)).then_some((k, s))
    }

    /// Multiplies the factors of `id` into `term`.
    fn collect_product(&mut self, id: ExprId, root: bool, term: &mut Term) {
        match self.source.node(id) {
            Node::Const(bits) => {
                term.coefficient = self.numbers().mul(term.coefficient, f64::from_bits(bits));
            }
            Node::Mul(a, b) if self.dissolves(id, root) => {
                self.collect_product(a, false, term);
                self.collect_product(b, false, term);
            }
            Node::Neg(a) if self.dissolves(id, root) => {
                term.coefficient = self.numbers().neg(term.coefficient);
                self.collect_product(a, false, term);
            }
            Node::Mul(a, b)
                if self.shared_scaled == SharedScaled::Dissolved
                    && (self.source.constant_value(a).is_some()
                        || self.source.constant_value(b).is_some()) =>
            {
                self.collect_product(a, false, term);
                self.collect_product(b, false, term);
            }
            _ => {
                let factor = self.rebuild(id);
                // the rebuilt factor may itself have become a constant or a negation
                match self.target.node(factor) {
                    Node::Const(bits) => {
                        term.coefficient =
                            self.numbers().mul(term.coefficient, f64::from_bits(bits));
                    }
                    Node::Neg(x) => {
                        term.coefficient = self.numbers().neg(term.coefficient);
                        term.factors.push(x);
                    }
                    _ => term.factors.push(factor),
                }
            }
        }
    }

    /// The target node of Σ terms, shared multipliers pulled out.
    fn build_sum(&mut self, terms: Vec<Term>) -> ExprId {
        match terms.len() {
            0 => return self.target.constant(0.0),
            1 => return self.build_term(&terms[0]),
            _ => {}
        }
        // the factor present in most terms (counted once per term); ties: smallest id
        let mut counts: BTreeMap<ExprId, usize> = BTreeMap::new();
        for t in &terms {
            let mut seen = t.factors.clone();
            seen.dedup();
            for f in seen {
                *counts.entry(f).or_default() += 1;
            }
        }
        let best = counts
            .iter()
            .max_by(|(fa, ca), (fb, cb)| ca.cmp(cb).then(fb.cmp(fa)))
            .map(|(&f, &c)| (f, c));
        if let Some((factor, count)) = best.filter(|&(_, c)| c >= 2) {
            debug_assert!(count >= 2);
            let (mut with, without): (Vec<Term>, Vec<Term>) =
                terms.into_iter().partition(|t| t.factors.contains(&factor));
            for t in &mut with {
                let at = t.factors.iter().position(|&f| f == factor).unwrap_or(0);
                t.factors.remove(at);
            }
            let inner = self.build_sum(merge_like_terms(with, self.numbers()));
            let pulled = self.target.add(Node::Mul(factor, inner));
            let rest = self.build_sum(without);
            return self.target.add(Node::Add(pulled, rest));
        }
        // no shared factor: share an equal |coefficient| ≠ 1
        let mut by_coefficient: BTreeMap<u64, usize> = BTreeMap::new();
        for t in &terms {
            let k = self.numbers().abs(t.coefficient);
            if k != 1.0 {
                *by_coefficient.entry(k.to_bits()).or_default() += 1;
            }
        }
        if let Some((&bits, _)) = by_coefficient
            .iter()
            .filter(|(_, c)| **c >= 2)
            .max_by(|(ba, ca), (bb, cb)| ca.cmp(cb).then(bb.cmp(ba)))
        {
            let k = f64::from_bits(bits);
            let (mut with, without): (Vec<Term>, Vec<Term>) = terms
                .into_iter()
                .partition(|t| t.coefficient.abs().to_bits() == bits);
            for t in &mut with {
                t.coefficient = t.coefficient.signum();
            }
            let inner = self.build_sum(with);
            let scale = self.target.constant(k);
            let pulled = self.target.add(Node::Mul(scale, inner));
            let rest = self.build_sum(without);
            return self.target.add(Node::Add(pulled, rest));
        }
        let mut acc = self.build_term(&terms[0]);
        for t in &terms[1..] {
            let next = self.build_term(t);
            acc = self.target.add(Node::Add(acc, next));
        }
        acc
    }

    fn build_term(&mut self, term: &Term) -> ExprId {
        let mut acc = self.target.constant(term.coefficient);
        for &f in &term.factors {
            acc = self.target.add(Node::Mul(acc, f));
        }
        acc
    }
}

/// Merges terms with equal factors by adding their coefficients; drops zero sums. Keeps the
/// first occurrence's position, so the result is deterministic.
fn merge_like_terms(terms: Vec<Term>, numbers: Numbers<'_>) -> Vec<Term> {
    let mut index: HashMap<Vec<ExprId>, usize> = HashMap::default();
    let mut merged: Vec<Term> = Vec::new();
    for t in terms {
        match index.get(&t.factors) {
            Some(&k) => {
                merged[k].coefficient = numbers.add(merged[k].coefficient, t.coefficient);
            }
            None => {
                index.insert(t.factors.clone(), merged.len());
                merged.push(t);
            }
        }
    }
    merged.retain(|t| t.coefficient != 0.0);
    merged
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::expr::{Input, Sym};
    use crate::scalar::Scalar;

    /// Values of `outputs` of `graph` at q̇ = (0.7, −1.3, 0.4).
    fn values(graph: &Graph, outputs: &[ExprId]) -> Vec<f64> {
        let all = graph.evaluate(|input| match input {
            Input::Qd(0) => 0.7,
            Input::Qd(1) => -1.3,
            Input::Qd(2) => 0.4,
            _ => f64::NAN,
        });
        outputs.iter().map(|o| all[o.0 as usize]).collect()
    }

    /// 0.5·(x + 4·y) + 3·y: distributed, 0.5·x + 2·y + 3·y merges to 0.5·x + 5·y, three
    /// operations where the sum as written takes five.
    #[test]
    fn a_constant_multiple_of_a_sum_is_distributed_to_meet_its_like_terms() {
        let g = Graph::new();
        let qd = |j| g.sym(g.var(Input::Qd(j)));
        let (x, y) = (qd(0), qd(1));
        let k = |v| Sym::constant(&g, v);
        let out = k(0.5) * (x + k(4.0) * y) + k(3.0) * y;
        let (graph, outs) = factor_sums(&g, &[out.id], SharedScaled::Kept);
        let total = crate::emit::operation_counts(&graph, &outs).total();
        assert_eq!(total, 3, "0.5·x + 5·y");
        let (v, expected) = (values(&graph, &outs)[0], values(&g, &[out.id])[0]);
        assert!(
            (v - expected).abs() <= 1e-15 * expected.abs(),
            "{v} vs {expected}"
        );
    }

    /// s = 2.5·(x·y) is shared by two outputs; the first also reads x·y itself, 3·(x·y). Kept,
    /// s + 3·(x·y) is a product and a sum over two different factors; dissolved, 2.5·(x·y) and
    /// 3·(x·y) merge into 5.5·(x·y), one product: fewer operations, the same values.
    #[test]
    fn a_dissolved_shared_multiple_merges_with_its_like_term() {
        let g = Graph::new();
        let qd = |j| g.sym(g.var(Input::Qd(j)));
        let (x, y, z) = (qd(0), qd(1), qd(2));
        let p = x * y;
        let s = Sym::constant(&g, 2.5) * p;
        let outputs = [(s + Sym::constant(&g, 3.0) * p).id, (s * z).id];
        let ops = |shared| {
            let (graph, outs) = factor_sums(&g, &outputs, shared);
            let total = crate::emit::operation_counts(&graph, &outs).total();
            (total, values(&graph, &outs))
        };
        let (kept, kept_values) = ops(SharedScaled::Kept);
        let (dissolved, dissolved_values) = ops(SharedScaled::Dissolved);
        assert!(dissolved < kept, "{dissolved} < {kept} operations");
        let traced = values(&g, &outputs);
        for (v, (a, b)) in traced.iter().zip(kept_values.iter().zip(&dissolved_values)) {
            assert!((a - v).abs() <= 1e-15 * v.abs() && (b - v).abs() <= 1e-15 * v.abs());
        }
    }
}
