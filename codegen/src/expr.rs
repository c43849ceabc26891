//! The expression DAG: a flat arena of hash-consed, canonicalised nodes.
//!
//! Nodes are addressed by [`ExprId`]; children always precede parents, so the arena order is
//! a topological order. The only way to create a node is [`Graph::add`], which canonicalises
//! (sorted commutative operands, folded constants, x·0, x·1, x+0, −(−x), signs pulled out of
//! products) and then looks the node up in one memo: equal subexpressions get the same id, so
//! common subexpressions are shared by construction.

use crate::fast_hash::FastMap as HashMap;
use std::cell::RefCell;
use std::ops::{Add, Mul, Neg, Sub};

use crate::coefficients::{Coefficients, Numbers};
use crate::poly::{Poly, PolyKey, TERM_LIMIT};
use crate::scalar::Scalar;
use std::rc::Rc;

/// Index of a node in a [`Graph`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct ExprId(pub u32);

/// An input variable of a generated function.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Input {
    /// sin(q_j) (0-based joint index).
    Sin(u8),
    /// cos(q_j).
    Cos(u8),
    /// q̇_j (rad/s).
    Qd(u8),
    /// q̈_j (rad/s²).
    Qdd(u8),
    /// τ_j (N·m).
    Tau(u8),
    /// β_b, the b-th base parameter (0-based) of the parametric functions.
    Beta(u8),
    /// tanh(q̇_j / v_s), the Coulomb friction column of the regressor (v_s the robot file's
    /// `coulomb-velocity-scale`, emitted as `COULOMB_VELOCITY_SCALE`).
    CoulombTanh(u8),
    /// M_ij of a mass matrix given as input, index 6·i + j (0-based row i, column j).
    MassMatrix(u8),
    /// k_i, the i-th coefficient of the parametric functions (a function of β computed once per
    /// β by `parametric_coefficients`, see [`crate::coefficients`]).
    Coefficient(u16),
    /// b_j, the right-hand side of a solve M x = b.
    Rhs(u8),
}

/// One node of the DAG.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Node {
    /// A constant, stored as the bits of a finite `f64` (never −0.0).
    Const(u64),
    /// An input variable.
    Var(Input),
    /// a + b with a ≤ b.
    Add(ExprId, ExprId),
    /// a · b with a ≤ b; neither operand is a `Neg`, and a constant operand is positive.
    Mul(ExprId, ExprId),
    /// −a.
    Neg(ExprId),
    /// 1 / a.
    Recip(ExprId),
}

/// The arena plus the hash-consing memo.
#[derive(Default, Debug)]
pub struct Graph {
    inner: RefCell<GraphInner>,
    /// The record of β-dependent numbers this graph's constants belong to (parametric traces).
    coefficients: Option<Rc<Coefficients>>,
}

#[derive(Default, Debug)]
struct GraphInner {
    nodes: Vec<Node>,
    memo: HashMap<Node, ExprId>,
    /// Expansion of each node over atoms, `None` when the node is itself an atom.
    polys: Vec<Option<std::rc::Rc<Poly>>>,
    /// Nodes by the key of their expansion: equal values built along different paths.
    poly_memo: HashMap<PolyKey, ExprId>,
    /// The first non-finite value constant folding produced, if any (see [`Graph::overflow`]).
    overflow: Option<f64>,
}

impl Graph {
    /// An empty graph.
    pub fn new() -> Graph {
        Graph::default()
    }

    /// An empty graph whose folded constants are recorded in `coefficients` (a parametric
    /// trace at the point β* the record holds).
    pub fn with_coefficients(coefficients: Rc<Coefficients>) -> Graph {
        Graph {
            coefficients: Some(coefficients),
            ..Graph::default()
        }
    }

    /// An empty graph with this graph's record of coefficients, if any (the target of a
    /// rewrite of this graph).
    pub fn sibling(&self) -> Graph {
        Graph {
            coefficients: self.coefficients.clone(),
            ..Graph::default()
        }
    }

    /// The record of β-dependent numbers, for a parametric trace.
    pub fn coefficients(&self) -> Option<&Coefficients> {
        self.coefficients.as_deref()
    }

    /// Arithmetic on this graph's numbers (recording β-dependent results, if any).
    pub fn numbers(&self) -> Numbers<'_> {
        Numbers(self.coefficients.as_deref())
    }

    /// Creates `node` as it is, without canonicalising it (its operands must exist): for
    /// rewrites that must keep a factored structure, such as the coefficient inputs of the
    /// parametric functions.
    pub fn add_verbatim(&self, node: Node) -> ExprId {
        self.intern(node)
    }

    /// Number of nodes created so far.
    pub fn len(&self) -> usize {
        self.inner.borrow().nodes.len()
    }

    /// True if no node exists yet.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The node behind `id`.
    pub fn node(&self, id: ExprId) -> Node {
        self.inner.borrow().nodes[id.0 as usize]
    }

    /// A snapshot of all nodes in topological order.
    pub fn nodes(&self) -> Vec<Node> {
        self.inner.borrow().nodes.clone()
    }

    /// The value of a constant node, if it is one.
    pub fn constant_value(&self, id: ExprId) -> Option<f64> {
        match self.node(id) {
            Node::Const(bits) => Some(f64::from_bits(bits)),
            _ => None,
        }
    }

    fn intern(&self, node: Node) -> ExprId {
        if let Some(&id) = self.inner.borrow().memo.get(&node) {
            return id;
        }
        let poly = self.expansion_of(&node);
        let mut inner = self.inner.borrow_mut();
        let id =
            ExprId(u32::try_from(inner.nodes.len()).expect("expression graph exceeds u32 ids"));
        inner.nodes.push(node);
        inner.memo.insert(node, id);
        if let Some(p) = &poly {
            inner.poly_memo.entry(p.key()).or_insert(id);
        }
        inner.polys.push(poly.map(std::rc::Rc::new));
        id
    }

    /// The sine node of the angle whose cosine node is `id`, if `id` is a cosine input.
    fn sin_of_cos(&self, id: u32) -> Option<u32> {
        let inner = self.inner.borrow();
        match inner.nodes.get(id as usize) {
            Some(Node::Var(Input::Cos(j))) => {
                inner.memo.get(&Node::Var(Input::Sin(*j))).map(|s| s.0)
            }
            _ => None,
        }
    }

    /// The expansion of node `id` over atoms (the node itself when it is an atom).
    fn poly_of(&self, id: ExprId) -> std::rc::Rc<Poly> {
        let inner = self.inner.borrow();
        match &inner.polys[id.0 as usize] {
            Some(p) => p.clone(),
            None => std::rc::Rc::new(Poly::atom(id.0)),
        }
    }

    /// The expansion of a node about to be created, `None` if it is an atom.
    fn expansion_of(&self, node: &Node) -> Option<Poly> {
        let f = |a: u32| self.sin_of_cos(a);
        let n = self.numbers();
        let p = match *node {
            Node::Const(bits) => Poly::constant(f64::from_bits(bits)),
            Node::Var(_) | Node::Recip(_) => return None,
            Node::Neg(a) => self.poly_of(a).neg(n),
            Node::Add(a, b) => self.poly_of(a).add(&self.poly_of(b), &f, n),
            Node::Mul(a, b) => self.poly_of(a).mul(&self.poly_of(b), &f, n),
        };
        if let Some(&(_, c)) = p.terms.iter().find(|(_, c)| !c.is_finite()) {
            // the expanded value overflows although no single constant did: same error
            self.inner.borrow_mut().overflow.get_or_insert(c);
            return None;
        }
        (p.terms.len() <= TERM_LIMIT).then_some(p)
    }

    /// Creates a sum or a product of two non-constant operands, unless its expansion shows a
    /// simpler or an existing equal node.
    fn combine(&self, node: Node) -> ExprId {
        if let Some(&id) = self.inner.borrow().memo.get(&node) {
            return id;
        }
        if let Some(p) = self.expansion_of(&node) {
            if let Some(c) = p.as_constant() {
                return self.constant(c);
            }
            if let Some((k, atom)) = p.as_scaled_atom() {
                return self.scaled(k, ExprId(atom));
            }
            if let Some(&id) = self.inner.borrow().poly_memo.get(&p.key()) {
                return id;
            }
        }
        self.intern(node)
    }

    /// The first non-finite value (±inf or NaN) that a constant, constant folding or the
    /// polynomial expansion of a node produced, `None` while every constant is finite. Such a value is recorded here and replaced by 0 in
    /// the graph, so tracing never panics; a graph with an overflow must not be emitted.
    pub fn overflow(&self) -> Option<f64> {
        self.inner.borrow().overflow
    }

    /// The constant `value`. −0.0 is stored as 0.0. A non-finite value is recorded as the
    /// graph's [`overflow`](Graph::overflow) and stored as 0.
    pub fn constant(&self, value: f64) -> ExprId {
        let value = if value.is_finite() {
            value
        } else {
            let mut inner = self.inner.borrow_mut();
            inner.overflow.get_or_insert(value);
            0.0
        };
        let value = if value == 0.0 { 0.0 } else { value };
        self.intern(Node::Const(value.to_bits()))
    }

    /// The input variable `input`.
    pub fn var(&self, input: Input) -> ExprId {
        self.intern(Node::Var(input))
    }

    /// Canonicalises `node` and returns the id of the equivalent shared node.
    pub fn add(&self, node: Node) -> ExprId {
        match node {
            Node::Const(bits) => self.constant(f64::from_bits(bits)),
            Node::Var(input) => self.var(input),
            Node::Neg(a) => self.neg(a),
            Node::Add(a, b) => self.sum(a, b),
            Node::Mul(a, b) => self.product(a, b),
            Node::Recip(a) => self.reciprocal(a),
        }
    }

    fn neg(&self, a: ExprId) -> ExprId {
        match self.node(a) {
            Node::Const(bits) => self.constant(self.numbers().neg(f64::from_bits(bits))),
            Node::Neg(x) => x,
            _ => self.intern(Node::Neg(a)),
        }
    }

    fn sum(&self, a: ExprId, b: ExprId) -> ExprId {
        match (self.constant_value(a), self.constant_value(b)) {
            (Some(x), Some(y)) => return self.constant(self.numbers().add(x, y)),
            (Some(0.0), None) => return b,
            (None, Some(0.0)) => return a,
            _ => {}
        }
        match (self.node(a), self.node(b)) {
            // x + (−x) = 0
            (Node::Neg(x), _) if x == b => return self.constant(0.0),
            (_, Node::Neg(y)) if y == a => return self.constant(0.0),
            // (−x) + (−y) = −(x + y)
            (Node::Neg(x), Node::Neg(y)) => {
                let s = self.sum(x, y);
                return self.neg(s);
            }
            _ => {}
        }
        let (a, b) = if a <= b { (a, b) } else { (b, a) };
        self.combine(Node::Add(a, b))
    }

    fn product(&self, a: ExprId, b: ExprId) -> ExprId {
        match (self.constant_value(a), self.constant_value(b)) {
            (Some(x), Some(y)) => return self.constant(self.numbers().mul(x, y)),
            (Some(x), None) => return self.scaled(x, b),
            (None, Some(y)) => return self.scaled(y, a),
            _ => {}
        }
        match (self.node(a), self.node(b)) {
            (Node::Neg(x), Node::Neg(y)) => self.product(x, y),
            (Node::Neg(x), _) => {
                let p = self.product(x, b);
                self.neg(p)
            }
            (_, Node::Neg(y)) => {
                let p = self.product(a, y);
                self.neg(p)
            }
            _ => {
                let (a, b) = if a <= b { (a, b) } else { (b, a) };
                self.combine(Node::Mul(a, b))
            }
        }
    }

    /// k·x for a constant k and a non-constant x.
    fn scaled(&self, k: f64, x: ExprId) -> ExprId {
        if k == 0.0 {
            return self.constant(0.0);
        }
        if k == 1.0 {
            return x;
        }
        if k == -1.0 {
            return self.neg(x);
        }
        if k < 0.0 {
            let p = self.scaled(self.numbers().neg(k), x);
            return self.neg(p);
        }
        match self.node(x) {
            Node::Neg(y) => {
                let p = self.scaled(k, y);
                self.neg(p)
            }
            // k·(c·y) = (k c)·y
            Node::Mul(a, b) if self.constant_value(a).or(self.constant_value(b)).is_some() => {
                let (c, y) = match self.constant_value(a) {
                    Some(c) => (c, b),
                    None => (self.constant_value(b).unwrap_or(1.0), a),
                };
                self.scaled(self.numbers().mul(k, c), y)
            }
            _ => {
                let c = self.constant(k);
                let (a, b) = if c <= x { (c, x) } else { (x, c) };
                self.intern(Node::Mul(a, b))
            }
        }
    }

    fn reciprocal(&self, a: ExprId) -> ExprId {
        match self.node(a) {
            Node::Const(bits) => self.constant(self.numbers().recip(f64::from_bits(bits))),
            Node::Neg(x) => {
                let r = self.reciprocal(x);
                self.neg(r)
            }
            Node::Recip(x) => x,
            _ => self.intern(Node::Recip(a)),
        }
    }

    /// A symbolic handle for `id` in this graph.
    pub fn sym(&self, id: ExprId) -> Sym<'_> {
        Sym { id, graph: self }
    }

    /// Evaluates every node numerically for the given input values (used by tests and to
    /// check the emitter against the graph).
    pub fn evaluate(&self, input: impl Fn(Input) -> f64) -> Vec<f64> {
        let nodes = self.nodes();
        let mut values: Vec<f64> = Vec::with_capacity(nodes.len());
        for node in nodes {
            let v = match node {
                Node::Const(bits) => f64::from_bits(bits),
                Node::Var(i) => input(i),
                Node::Add(a, b) => values[a.0 as usize] + values[b.0 as usize],
                Node::Mul(a, b) => values[a.0 as usize] * values[b.0 as usize],
                Node::Neg(a) => -values[a.0 as usize],
                Node::Recip(a) => 1.0 / values[a.0 as usize],
            };
            values.push(v);
        }
        values
    }
}

/// A symbolic scalar: a node id plus the graph it lives in. Arithmetic on `Sym` builds nodes.
#[derive(Clone, Copy, Debug)]
pub struct Sym<'g> {
    /// The node.
    pub id: ExprId,
    graph: &'g Graph,
}

impl<'g> Sym<'g> {
    /// The graph this symbol belongs to.
    pub fn graph(&self) -> &'g Graph {
        self.graph
    }
}

impl Add for Sym<'_> {
    type Output = Self;
    fn add(self, rhs: Self) -> Self {
        let id = self.graph.add(Node::Add(self.id, rhs.id));
        self.graph.sym(id)
    }
}

impl Sub for Sym<'_> {
    type Output = Self;
    fn sub(self, rhs: Self) -> Self {
        self + (-rhs)
    }
}

impl Mul for Sym<'_> {
    type Output = Self;
    fn mul(self, rhs: Self) -> Self {
        let id = self.graph.add(Node::Mul(self.id, rhs.id));
        self.graph.sym(id)
    }
}

impl Neg for Sym<'_> {
    type Output = Self;
    fn neg(self) -> Self {
        let id = self.graph.add(Node::Neg(self.id));
        self.graph.sym(id)
    }
}

impl<'g> Scalar for Sym<'g> {
    type Context = &'g Graph;
    fn constant(ctx: &'g Graph, value: f64) -> Self {
        let id = ctx.constant(value);
        ctx.sym(id)
    }
    fn recip(self) -> Self {
        let id = self.graph.add(Node::Recip(self.id));
        self.graph.sym(id)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn common_subexpressions_are_shared_and_commutative_operands_sorted() {
        let g = Graph::new();
        let x = g.sym(g.var(Input::Sin(0)));
        let y = g.sym(g.var(Input::Cos(0)));
        assert_eq!((x * y).id, (y * x).id);
        assert_eq!((x + y).id, (y + x).id);
        let before = g.len();
        let _ = x * y + y * x;
        assert_eq!(g.len(), before + 1, "only the new Add node is created");
    }

    #[test]
    fn identities_fold() {
        let g = Graph::new();
        let x = g.sym(g.var(Input::Qd(2)));
        let zero = Sym::constant(&g, 0.0);
        let one = Sym::constant(&g, 1.0);
        assert_eq!((x * zero).id, zero.id);
        assert_eq!((x * one).id, x.id);
        assert_eq!((x + zero).id, x.id);
        assert_eq!((-(-x)).id, x.id);
        assert_eq!((x - x).id, zero.id);
        let two = Sym::constant(&g, 2.0);
        let three = Sym::constant(&g, 3.0);
        assert_eq!(g.constant_value((two * three).id), Some(6.0));
        assert_eq!((two * (three * x)).id, (Sym::constant(&g, 6.0) * x).id);
        // signs are pulled out of products, so −(x y) and (−x) y are the same node
        let y = g.sym(g.var(Input::Qd(3)));
        assert_eq!(((-x) * y).id, (-(x * y)).id);
        assert_eq!((Sym::constant(&g, -2.0) * x).id, (-(two * x)).id);
    }

    #[test]
    fn non_finite_constant_folding_is_recorded_not_a_panic() {
        let g = Graph::new();
        assert_eq!(g.overflow(), None);
        let big = Sym::constant(&g, 1e200);
        let _ = big * big;
        assert_eq!(g.overflow(), Some(f64::INFINITY));
        let _ = Sym::constant(&g, f64::NAN);
        assert_eq!(
            g.overflow(),
            Some(f64::INFINITY),
            "the first overflow is kept"
        );
    }

    #[test]
    fn negative_zero_is_canonical_zero() {
        let g = Graph::new();
        assert_eq!(g.constant(-0.0), g.constant(0.0));
    }

    #[test]
    fn evaluation_matches_arithmetic() {
        let g = Graph::new();
        let x = g.sym(g.var(Input::Sin(1)));
        let y = g.sym(g.var(Input::Cos(1)));
        let e = (x * y - Sym::constant(&g, 0.5) * x).recip();
        let v = g.evaluate(|i| match i {
            Input::Sin(_) => 0.3,
            _ => 0.7,
        });
        let expect = 1.0 / (0.3 * 0.7 - 0.5 * 0.3);
        assert!((v[e.id.0 as usize] - expect).abs() < 1e-15);
    }
}
