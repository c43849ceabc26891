//! Emission: traced DAGs to flat, branch-free, loop-free Rust source.
//!
//! Per function: dead-code elimination from the outputs, sin/cos of each used joint computed once
//! at the top, one `let` per node that is used more than once, everything else inlined, literals
//! as `T::lit(..)`. Tokens are built with `quote!`, parsed as a `syn::File` and formatted with
//! `prettyplease`. The result is deterministic: node order is the arena order, which depends only
//! on the robot file.

use std::fmt;

use proc_macro2::{Ident, Literal, Span, TokenStream};
use quote::{format_ident, quote};

use crate::base_parameters::BaseParameters;
use crate::expr::{ExprId, Graph, Input, Node};
use crate::model::Model;
use crate::robot::{DOF, Robot};
use crate::terms::{CoefficientSet, MassMatrixMethod, Param, Selection, Shape, TracedFunction};

/// Operation counts of one generated function after dead-code elimination.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct OperationCounts {
    /// Multiplications.
    pub mul: usize,
    /// Additions and subtractions.
    pub add: usize,
    /// Negations that are not folded into a subtraction.
    pub neg: usize,
    /// Divisions and reciprocals.
    pub div: usize,
    /// sin_cos calls (one per joint whose angle is used).
    pub sincos: usize,
    /// `let` bindings (shared subexpressions).
    pub lets: usize,
}

impl OperationCounts {
    /// Arithmetic operations in total (trig calls not included).
    pub fn total(&self) -> usize {
        self.mul + self.add + self.neg + self.div
    }
}

impl fmt::Display for OperationCounts {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{:>5} mul {:>5} add {:>4} neg {:>3} div {:>2} sincos {:>5} lets",
            self.mul, self.add, self.neg, self.div, self.sincos, self.lets
        )
    }
}

/// Reachability, use counts and the let-binding decision for one function.
/// A negation emitted for free (see [`Plan::free_negation`]).
enum FreeNegation {
    /// −(k·x) = (−k)·x.
    Scale(f64, ExprId),
    /// −(p − q) = q − p: (q, p).
    Swap(ExprId, ExprId),
}

struct Plan {
    nodes: Vec<Node>,
    reachable: Vec<bool>,
    bound: Vec<bool>,
}

impl Plan {
    fn new(graph: &Graph, outputs: &[ExprId]) -> Plan {
        let nodes = graph.nodes();
        let n = nodes.len();
        let mut reachable = vec![false; n];
        let mut uses = vec![0usize; n];
        // an output is a use too: a node that is an output and also feeds another output (or
        // appears twice, as M's symmetric entries do) is bound once and named, not printed twice
        for o in outputs {
            reachable[o.0 as usize] = true;
            uses[o.0 as usize] += 1;
        }
        for i in (0..n).rev() {
            if !reachable[i] {
                continue;
            }
            for c in children(&nodes[i]) {
                reachable[c.0 as usize] = true;
                uses[c.0 as usize] += 1;
            }
        }
        let bound = (0..n)
            .map(|i| {
                reachable[i] && !matches!(nodes[i], Node::Const(_) | Node::Var(_)) && uses[i] >= 2
            })
            .collect();
        Plan {
            nodes,
            reachable,
            bound,
        }
    }

    /// How −a is emitted without a negation when `a` is unshared: `k·x` as `(−k)·x`, `p − q`
    /// (a sum with a negated term) as `q − p`; `None` when a real negation is needed.
    fn free_negation(&self, a: ExprId) -> Option<FreeNegation> {
        if self.bound[a.0 as usize] {
            return None;
        }
        let unbound_neg = |x: ExprId| match self.nodes[x.0 as usize] {
            Node::Neg(y) if !self.bound[x.0 as usize] => Some(y),
            _ => None,
        };
        match self.nodes[a.0 as usize] {
            Node::Mul(a, b) => match (self.nodes[a.0 as usize], self.nodes[b.0 as usize]) {
                (Node::Const(bits), _) => Some(FreeNegation::Scale(-f64::from_bits(bits), b)),
                (_, Node::Const(bits)) => Some(FreeNegation::Scale(-f64::from_bits(bits), a)),
                _ => None,
            },
            Node::Add(p, q) => match (unbound_neg(p), unbound_neg(q)) {
                (_, Some(y)) => Some(FreeNegation::Swap(y, p)),
                (Some(x), _) => Some(FreeNegation::Swap(x, q)),
                _ => None,
            },
            _ => None,
        }
    }

    /// `(a, y)` when node `i` is a product `a · (1/y)` with an unshared reciprocal, which is
    /// emitted as the one division `a / y`.
    fn division(&self, i: usize) -> Option<(ExprId, ExprId)> {
        match self.nodes[i] {
            Node::Mul(a, b) if !self.bound[b.0 as usize] => match self.nodes[b.0 as usize] {
                Node::Recip(y) => Some((a, y)),
                _ => None,
            },
            _ => None,
        }
    }

    /// The arithmetic operation node `i` is emitted as, if any (reachable nodes only).
    fn operation(&self, i: usize, outputs: &[ExprId]) -> Option<Operation> {
        if !self.reachable[i] {
            return None;
        }
        match self.nodes[i] {
            Node::Add(..) => Some(Operation::Add),
            // a · (1/b) with an unshared reciprocal is emitted as one division (counted there)
            Node::Mul(..) if self.division(i).is_some() => None,
            Node::Mul(..) => Some(Operation::Mul),
            Node::Recip(_) => Some(Operation::Div),
            // an unshared negation under a sum becomes a subtraction and costs nothing;
            // canonical products and reciprocals never have a negated operand
            // a bound or output negation of a constant multiple or of a difference is
            // emitted without one (`free_negation`)
            Node::Neg(a)
                if (self.bound[i] || outputs.contains(&ExprId(i as u32)))
                    && self.free_negation(a).is_none() =>
            {
                Some(Operation::Neg)
            }
            Node::Neg(_) | Node::Const(_) | Node::Var(_) => None,
        }
    }

    fn counts(&self, outputs: &[ExprId]) -> OperationCounts {
        let mut c = OperationCounts::default();
        let mut joints = [false; DOF];
        for (i, node) in self.nodes.iter().enumerate() {
            if !self.reachable[i] {
                continue;
            }
            if self.bound[i] {
                c.lets += 1;
            }
            if let Node::Var(Input::Sin(j) | Input::Cos(j)) = *node {
                joints[j as usize] = true;
            }
            match self.operation(i, outputs) {
                Some(Operation::Add) => c.add += 1,
                Some(Operation::Mul) => c.mul += 1,
                Some(Operation::Div) => c.div += 1,
                Some(Operation::Neg) => c.neg += 1,
                None => {}
            }
        }
        c.sincos = joints.iter().filter(|&&u| u).count();
        c
    }
}

/// An emitted arithmetic operation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Operation {
    Add,
    Mul,
    Div,
    Neg,
}

/// Every reachable node of `graph` evaluated in f64 as the emitted code computes it: as
/// [`Graph::evaluate`], except that a product with an unshared reciprocal is one division (as
/// the renderer writes it); sums with a negated term, and negated products and differences, are
/// the same bits either way.
fn evaluate_as_emitted(
    graph: &Graph,
    outputs: &[ExprId],
    input: impl Fn(Input) -> f64,
) -> Vec<f64> {
    let plan = Plan::new(graph, outputs);
    let mut v = vec![0.0; plan.nodes.len()];
    for i in 0..plan.nodes.len() {
        if !plan.reachable[i] {
            continue;
        }
        v[i] = match plan.nodes[i] {
            Node::Const(bits) => f64::from_bits(bits),
            Node::Var(x) => input(x),
            Node::Add(a, b) => v[a.0 as usize] + v[b.0 as usize],
            Node::Neg(a) => -v[a.0 as usize],
            Node::Recip(a) => 1.0 / v[a.0 as usize],
            Node::Mul(a, b) => match plan.division(i) {
                Some((a, y)) => v[a.0 as usize] / v[y.0 as usize],
                None => v[a.0 as usize] * v[b.0 as usize],
            },
        };
    }
    v
}

/// `solve_mass_matrix` for the M that `fused` (`mass_matrix_and_bias`) returns: with M's
/// structural entries folded in if that solve, as emitted, reproduces the full solve
/// ([`reproduces_full_solve`]), else the plain solve, which reads every entry.
pub(crate) fn mass_matrix_solve(fused: &TracedFunction) -> TracedFunction {
    use crate::terms::{Folding, mass_matrix_structure, trace_mass_matrix_solve};
    let structure = mass_matrix_structure(fused);
    let folded = trace_mass_matrix_solve(&structure, Folding::Structural);
    if reproduces_full_solve(&folded, &structure) {
        folded
    } else {
        trace_mass_matrix_solve(&structure, Folding::None)
    }
}

/// Whether the traced solve `solve`, as emitted, gives the bits of `solve_spd` on the full matrix
/// for 64 pseudo-random matrices of `structure` (its constants and repeated entries; the other
/// off-diagonal entries and b in [−1, 1], diagonal ones in [2, 4]), zeros of either sign and
/// NaNs counted equal.
pub(crate) fn reproduces_full_solve(
    solve: &TracedFunction,
    structure: &[[crate::terms::MassMatrixEntry; DOF]; DOF],
) -> bool {
    use crate::terms::MassMatrixEntry;
    let mut state = 0x5EED_5017_u64;
    let mut next = move || {
        state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (state >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    (0..64).all(|_| {
        let drawn: [f64; DOF * DOF] = std::array::from_fn(|k| {
            let x = next();
            if k % (DOF + 1) == 0 { 3.0 + x } else { x }
        });
        let m: [[f64; DOF]; DOF] = std::array::from_fn(|i| {
            std::array::from_fn(|j| match structure[i][j] {
                MassMatrixEntry::Constant(value) => value,
                MassMatrixEntry::Read(k) => drawn[k as usize],
            })
        });
        let b: [f64; DOF] = std::array::from_fn(|_| next());
        let values = evaluate_as_emitted(&solve.graph, &solve.outputs, |input| match input {
            Input::MassMatrix(k) => m[k as usize / DOF][k as usize % DOF],
            Input::Rhs(j) => b[j as usize],
            _ => f64::NAN,
        });
        let full = crate::solve::solve_spd((), &m, &b);
        solve.outputs.iter().zip(full).all(|(o, x)| {
            let v = values[o.0 as usize];
            v.to_bits() == x.to_bits() || v == x || (v.is_nan() && x.is_nan())
        })
    })
}

/// Per node of `graph`: whether it is emitted as one arithmetic operation for `outputs` (the
/// operations [`operation_counts`] counts, node by node), and if so the node whose operands the
/// operation reads: itself, or for a reciprocal emitted inside a division `a / y` the product
/// `a · (1/y)` it stands for.
pub(crate) fn operation_nodes(graph: &Graph, outputs: &[ExprId]) -> Vec<Option<usize>> {
    let plan = Plan::new(graph, outputs);
    let mut operations: Vec<Option<usize>> = (0..plan.nodes.len())
        .map(|i| plan.operation(i, outputs).map(|_| i))
        .collect();
    for i in 0..plan.nodes.len() {
        if let (true, Some(_), Node::Mul(_, b)) =
            (plan.reachable[i], plan.division(i), plan.nodes[i])
        {
            operations[b.0 as usize] = Some(i);
        }
    }
    operations
}

/// Which nodes of `nodes` (topologically ordered) the `outputs` reach.
pub(crate) fn reachable(nodes: &[Node], outputs: &[ExprId]) -> Vec<bool> {
    let mut reached = vec![false; nodes.len()];
    for o in outputs {
        reached[o.0 as usize] = true;
    }
    for i in (0..nodes.len()).rev() {
        if reached[i] {
            for c in children(&nodes[i]) {
                reached[c.0 as usize] = true;
            }
        }
    }
    reached
}

pub(crate) fn children(node: &Node) -> Vec<ExprId> {
    match *node {
        Node::Const(_) | Node::Var(_) => vec![],
        Node::Neg(a) | Node::Recip(a) => vec![a],
        Node::Add(a, b) | Node::Mul(a, b) => vec![a, b],
    }
}

/// Operation counts of the outputs of `graph` after dead-code elimination.
pub fn operation_counts(graph: &Graph, outputs: &[ExprId]) -> OperationCounts {
    Plan::new(graph, outputs).counts(outputs)
}

/// Precedence of an emitted expression.
#[derive(Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
enum Prec {
    Sum,
    Product,
    Unary,
    Atom,
}

struct Renderer<'p> {
    plan: &'p Plan,
    names: Vec<Option<Ident>>,
}

fn float_literal(v: f64) -> Literal {
    Literal::f64_unsuffixed(v)
}

impl Renderer<'_> {
    fn wrap(&self, id: ExprId, min: Prec) -> TokenStream {
        let (ts, p) = self.render(id);
        if p < min { quote!((#ts)) } else { ts }
    }

    fn render(&self, id: ExprId) -> (TokenStream, Prec) {
        let i = id.0 as usize;
        if let Some(name) = &self.names[i] {
            return (quote!(#name), Prec::Atom);
        }
        match self.plan.nodes[i] {
            Node::Const(bits) => {
                let lit = float_literal(f64::from_bits(bits));
                (quote!(T::lit(#lit)), Prec::Atom)
            }
            Node::Var(input) => (input_tokens(input), Prec::Atom),
            Node::Add(a, b) => {
                let neg_of = |x: ExprId| match self.plan.nodes[x.0 as usize] {
                    Node::Neg(y) if !self.plan.bound[x.0 as usize] => Some(y),
                    _ => None,
                };
                if let Some(y) = neg_of(b) {
                    let l = self.wrap(a, Prec::Sum);
                    let r = self.wrap(y, Prec::Product);
                    (quote!(#l - #r), Prec::Sum)
                } else if let Some(x) = neg_of(a) {
                    let l = self.wrap(b, Prec::Sum);
                    let r = self.wrap(x, Prec::Product);
                    (quote!(#l - #r), Prec::Sum)
                } else {
                    let l = self.wrap(a, Prec::Sum);
                    let r = self.wrap(b, Prec::Product);
                    (quote!(#l + #r), Prec::Sum)
                }
            }
            Node::Mul(a, b) => {
                if let Some((a, y)) = self.plan.division(i) {
                    let l = self.wrap(a, Prec::Product);
                    let r = self.wrap(y, Prec::Unary);
                    return (quote!(#l / #r), Prec::Product);
                }
                let l = self.wrap(a, Prec::Product);
                let r = self.wrap(b, Prec::Unary);
                (quote!(#l * #r), Prec::Product)
            }
            Node::Neg(a) => match self.plan.free_negation(a) {
                Some(FreeNegation::Scale(k, x)) => {
                    let lit = float_literal(k);
                    let r = self.wrap(x, Prec::Unary);
                    (quote!(T::lit(#lit) * #r), Prec::Product)
                }
                Some(FreeNegation::Swap(q, p)) => {
                    let l = self.wrap(q, Prec::Sum);
                    let r = self.wrap(p, Prec::Product);
                    (quote!(#l - #r), Prec::Sum)
                }
                None => {
                    let x = self.wrap(a, Prec::Unary);
                    (quote!(-#x), Prec::Unary)
                }
            },
            Node::Recip(a) => {
                let x = self.wrap(a, Prec::Unary);
                (quote!(T::lit(1.0) / #x), Prec::Product)
            }
        }
    }
}

fn input_tokens(input: Input) -> TokenStream {
    match input {
        Input::Sin(j) => {
            let s = format_ident!("s{}", j as usize + 1);
            quote!(#s)
        }
        Input::Cos(j) => {
            let c = format_ident!("c{}", j as usize + 1);
            quote!(#c)
        }
        Input::Qd(j) => {
            let j = Literal::usize_unsuffixed(j as usize);
            quote!(qd[#j])
        }
        Input::Qdd(j) => {
            let j = Literal::usize_unsuffixed(j as usize);
            quote!(qdd[#j])
        }
        Input::Tau(j) => {
            let j = Literal::usize_unsuffixed(j as usize);
            quote!(tau[#j])
        }
        Input::Beta(j) => {
            let j = Literal::usize_unsuffixed(j as usize);
            quote!(beta[#j])
        }
        Input::CoulombTanh(j) => {
            let j = Literal::usize_unsuffixed(j as usize);
            quote!((qd[#j] * T::lit(1.0 / COULOMB_VELOCITY_SCALE)).tanh())
        }
        Input::MassMatrix(k) => {
            let i = Literal::usize_unsuffixed(k as usize / DOF);
            let j = Literal::usize_unsuffixed(k as usize % DOF);
            quote!(m[#i][#j])
        }
        Input::Rhs(j) => {
            let j = Literal::usize_unsuffixed(j as usize);
            quote!(b[#j])
        }
        Input::Coefficient(i) => {
            let i = Literal::usize_unsuffixed(i as usize);
            quote!(k[#i])
        }
    }
}

fn emit_function(f: &TracedFunction) -> TokenStream {
    let plan = Plan::new(&f.graph, &f.outputs);
    let mut sin_used = [false; DOF];
    let mut cos_used = [false; DOF];
    for (i, node) in plan.nodes.iter().enumerate() {
        if !plan.reachable[i] {
            continue;
        }
        match *node {
            Node::Var(Input::Sin(j)) => sin_used[j as usize] = true,
            Node::Var(Input::Cos(j)) => cos_used[j as usize] = true,
            _ => {}
        }
    }
    let mut body = TokenStream::new();
    if sin_used.iter().chain(&cos_used).any(|&u| u) {
        body.extend(quote!(let (sin_q, cos_q) = T::sin_cos6(q);));
        for j in 0..DOF {
            let jl = Literal::usize_unsuffixed(j);
            if sin_used[j] {
                let s = format_ident!("s{}", j + 1);
                body.extend(quote!(let #s = sin_q[#jl];));
            }
            if cos_used[j] {
                let c = format_ident!("c{}", j + 1);
                body.extend(quote!(let #c = cos_q[#jl];));
            }
        }
    }
    let mut renderer = Renderer {
        plan: &plan,
        names: vec![None; plan.nodes.len()],
    };
    let mut counter = 0usize;
    for i in 0..plan.nodes.len() {
        if plan.bound[i] {
            let (value, _) = renderer.render(ExprId(i as u32));
            let name = format_ident!("t{}", counter);
            counter += 1;
            body.extend(quote!(let #name = #value;));
            renderer.names[i] = Some(name);
        }
    }
    let out: Vec<TokenStream> = f.outputs.iter().map(|&o| renderer.render(o).0).collect();
    let (ret_ty, ret) = match f.shape {
        Shape::Vector => (quote!([T; 6]), quote!([#(#out),*])),
        Shape::Matrix => {
            let rows = out.chunks(DOF).map(|r| quote!([#(#r),*]));
            (quote!([[T; 6]; 6]), quote!([#(#rows),*]))
        }
        Shape::MatrixAndVector => {
            let rows = out[..36].chunks(DOF).map(|r| quote!([#(#r),*]));
            let v = &out[36..];
            (
                quote!(([[T; 6]; 6], [T; 6])),
                quote!(([#(#rows),*], [#(#v),*])),
            )
        }
        Shape::Rows(width) => {
            let n = out.len() / DOF;
            let rows = out.chunks(n).map(|r| quote!([#(#r),*]));
            let w = Ident::new(width.constant(), Span::call_site());
            (quote!([[T; #w]; 6]), quote!([#(#rows),*]))
        }
        Shape::Coefficients(set) => {
            let count = Ident::new(set.constant(), Span::call_site());
            (quote!([T; #count]), quote!([#(#out),*]))
        }
        Shape::Pose => {
            let rows = out[..9].chunks(3).map(|r| quote!([#(#r),*]));
            let p = &out[9..];
            (
                quote!(([[T; 3]; 3], [T; 3])),
                quote!(([#(#rows),*], [#(#p),*])),
            )
        }
    };
    let name = format_ident!("{}", f.name);
    let doc = f.doc;
    let params = f.params.iter().map(|p| {
        let n = Ident::new(p.name(), Span::call_site());
        match p {
            Param::Beta => quote!(#n: &[T; BASE_PARAMETERS]),
            Param::Coefficients(set) => {
                let count = Ident::new(set.constant(), Span::call_site());
                quote!(#n: &[T; #count])
            }
            Param::MassMatrix => quote!(#n: &[[T; 6]; 6]),
            _ => quote!(#n: &[T; 6]),
        }
    });
    quote! {
        #[doc = #doc]
        #[inline]
        #[allow(clippy::too_many_lines, clippy::similar_names, unused_variables)]
        pub fn #name<T: Real>(#(#params),*) -> #ret_ty {
            #body
            #ret
        }
    }
}

fn emit_friction(model: &Model) -> TokenStream {
    let inv_vs = float_literal(1.0 / model.coulomb_velocity_scale);
    let terms = (0..DOF).map(|i| {
        let il = Literal::usize_unsuffixed(i);
        let fv = model.viscous_friction[i];
        let fc = model.coulomb_friction[i];
        let fvl = float_literal(fv);
        let fcl = float_literal(fc);
        match (fv != 0.0, fc != 0.0) {
            (false, false) => quote!(T::lit(0.0)),
            (true, false) => quote!(T::lit(#fvl) * qd[#il]),
            (false, true) => quote!(T::lit(#fcl) * (qd[#il] * T::lit(#inv_vs)).tanh()),
            (true, true) => {
                quote!(T::lit(#fvl) * qd[#il] + T::lit(#fcl) * (qd[#il] * T::lit(#inv_vs)).tanh())
            }
        }
    });
    quote! {
        /// Joint friction τ_f(q̇) = F_v q̇ + F_c tanh(q̇ / v_s) (N·m), from the robot file.
        /// Not part of the rigid-body functions above.
        #[inline]
        #[allow(unused_variables)]
        pub fn friction<T: Real>(qd: &[T; 6]) -> [T; 6] {
            [#(#terms),*]
        }
    }
}

/// The base-parameter items: their count and names, the nominal β, the grouping as text, and
/// `base_parameters(π) -> β` (the grouping as literal linear combinations).
fn emit_base_parameters(model: &Model, base: &BaseParameters) -> TokenStream {
    let b = Literal::usize_unsuffixed(base.len());
    let p = Literal::usize_unsuffixed(base.layout.len());
    let nominal = base.nominal(model).into_iter().map(float_literal);
    let names = base.independent.iter().map(|&k| base.layout.name(k));
    let standard_names = (0..base.layout.len()).map(|k| base.layout.name(k));
    let grouping = base.describe();
    // one expression per β_b: `head(π_i)` then `term(π_d, k)` for each grouped π_d
    let sums = |head: &dyn Fn(&Literal) -> TokenStream,
                term: &dyn Fn(&Literal, f64) -> TokenStream| {
        base.independent
            .iter()
            .zip(&base.grouping)
            .map(|(&i, group)| {
                let head = head(&Literal::usize_unsuffixed(i));
                let terms = group
                    .iter()
                    .map(|&(d, k)| term(&Literal::usize_unsuffixed(d), k));
                quote!(#head #(#terms)*)
            })
            .collect::<Vec<_>>()
    };
    // ±1 written as a plain sum or difference: the same bits as acc + (±1·π_d)
    let beta = sums(&|i| quote!(pi[#i]), &|d, k| {
        if k == 1.0 {
            quote!(+ pi[#d])
        } else if k == -1.0 {
            quote!(- pi[#d])
        } else {
            let kl = float_literal(k);
            quote!(+ T::lit(#kl) * pi[#d])
        }
    });
    let scales = sums(&|i| quote!(pi[#i].abs()), &|d, k| {
        let kl = float_literal(k.abs());
        quote!(+ #kl * pi[#d].abs())
    });
    let zero_ulps = float_literal(crate::terms::FOLDED_ZERO_ULPS);
    quote! {
        /// Number of standard parameters π: ten per link (m, m·c, inertia about the link
        /// origin), then armature, viscous and Coulomb friction per joint when the robot file
        /// has drive terms.
        pub const STANDARD_PARAMETERS: usize = #p;
        /// Names of the standard parameters, in order.
        pub const STANDARD_PARAMETER_NAMES: [&str; STANDARD_PARAMETERS] = [#(#standard_names),*];
        /// Number of base (identifiable) parameters β.
        pub const BASE_PARAMETERS: usize = #b;
        /// Name of the standard parameter each β starts from.
        pub const BASE_PARAMETER_NAMES: [&str; BASE_PARAMETERS] = [#(#names),*];
        /// β of the robot file's own parameters.
        #[allow(clippy::approx_constant, clippy::excessive_precision)]
        pub const NOMINAL_BASE_PARAMETERS: [f64; BASE_PARAMETERS] = [#(#nominal),*];
        /// The grouping, one base parameter per line (β_b = π_i + Σ k·π_d).
        pub const BASE_PARAMETER_GROUPING: &str = #grouping;
        /// Base parameters β(π) of standard parameters π (module docs of `codegen::regressor`
        /// for the order): the grouping with its coefficients folded in.
        #[inline]
        #[allow(clippy::approx_constant, clippy::excessive_precision)]
        pub fn base_parameters<T: Real>(pi: &[T; STANDARD_PARAMETERS]) -> [T; BASE_PARAMETERS] {
            [#(#beta),*]
        }
        /// The size of each β_b's sum, |π_i| + Σ |k|·|π_d|: a β_b within
        /// `FOLDED_ZERO_ULPS`·ε of it is the rounding of a combination that is exactly zero.
        #[inline]
        #[allow(clippy::approx_constant, clippy::excessive_precision)]
        pub fn base_parameter_scales(pi: &[f64; STANDARD_PARAMETERS]) -> [f64; BASE_PARAMETERS] {
            [#(#scales),*]
        }
        /// A |β_b| at or below this many ulps of its sum's size is taken as zero.
        pub const FOLDED_ZERO_ULPS: f64 = #zero_ulps;
    }
}

fn emit_constants(robot: &Robot, robot_toml: &str) -> TokenStream {
    let name = &robot.name;
    let effort = robot.joints.iter().map(|j| float_literal(j.effort_limit));
    let velocity = robot.joints.iter().map(|j| float_literal(j.velocity_limit));
    let position = robot.joints.iter().map(|j| match j.position_limit {
        Some([lo, hi]) => {
            let lo = float_literal(lo);
            let hi = float_literal(hi);
            quote!(Some([#lo, #hi]))
        }
        None => quote!(None),
    });
    let gravity = robot.gravity.iter().map(|&g| float_literal(g));
    let vs = float_literal(robot.coulomb_velocity_scale);
    quote! {
        /// Name of the robot this module was generated from.
        pub const NAME: &str = #name;
        /// The robot description file this module was generated from, verbatim.
        pub const ROBOT_TOML: &str = #robot_toml;
        /// Joint effort limits (N·m).
        #[allow(clippy::approx_constant)]
        pub const EFFORT_LIMIT: [f64; 6] = [#(#effort),*];
        /// Joint velocity limits (rad/s).
        #[allow(clippy::approx_constant)]
        pub const VELOCITY_LIMIT: [f64; 6] = [#(#velocity),*];
        /// Joint position limits [lo, hi] (rad); `None` for a continuous joint.
        #[allow(clippy::approx_constant)]
        pub const POSITION_LIMIT: [Option<[f64; 2]>; 6] = [#(#position),*];
        /// Gravitational acceleration in the base frame (m/s²).
        pub const GRAVITY: [f64; 3] = [#(#gravity),*];
        /// Coulomb friction smoothing velocity v_s (rad/s): τ_c = F_c·tanh(q̇ / v_s).
        #[allow(clippy::approx_constant)]
        pub const COULOMB_VELOCITY_SCALE: f64 = #vs;
    }
}

/// Where the generated module finds the `Real` trait.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RuntimeLocation {
    /// Emit the trait and its f32/f64 implementations into the same file (standalone module).
    Inline,
    /// `use super::Real;` (the including crate defines it, e.g. from [`emit_runtime`]).
    Parent,
}

/// Source of the `Real` trait: the arithmetic the generated code needs, implemented for `f64`
/// and `f32`, with a branch-free sin/cos (Cody–Waite reduction by π/2, minimax polynomials on
/// [−π/4, π/4], quadrant selection by bit masks) and `tanh` from `libm` (works with and without std).
/// `f64`'s six-angle sin/cos is the portable `sin_cos6_f64` (stage by stage over the array).
pub fn emit_runtime() -> TokenStream {
    emit_runtime_with_f64_sin_cos6(quote! { sin_cos6_f64(x) })
}

/// [`emit_runtime`] with `body` as `<f64 as Real>::sin_cos6`'s body (its argument is `x`).
fn emit_runtime_with_f64_sin_cos6(body: TokenStream) -> TokenStream {
    quote! {
        /// Floating-point type the generated dynamics are generic over (`f64`, `f32`).
        pub trait Real:
            Copy
            + core::ops::Add<Output = Self>
            + core::ops::Sub<Output = Self>
            + core::ops::Mul<Output = Self>
            + core::ops::Div<Output = Self>
            + core::ops::Neg<Output = Self>
        {
            /// The literal `x` in this type.
            fn lit(x: f64) -> Self;
            /// (sin x, cos x), branch-free.
            fn sin_cos(self) -> (Self, Self);
            /// (sin xᵢ, cos xᵢ) of six angles at once, branch-free.
            fn sin_cos6(x: &[Self; 6]) -> ([Self; 6], [Self; 6]);
            /// Hyperbolic tangent.
            fn tanh(self) -> Self;
        }

        const FRAC_2_PI: f64 = core::f64::consts::FRAC_2_PI;
        const PIO2_1: f64 = 1.5707963267341256;
        const PIO2_2: f64 = 6.077100506303966e-11;
        const PIO2_3: f64 = 2.0222662487111665e-21;
        const ROUND: f64 = 6755399441055744.0;
        const S1: f64 = -0.16666666666666632;
        const S2: f64 = 0.00833333333332249;
        const S3: f64 = -0.0001984126982985795;
        const S4: f64 = 2.7557313707070068e-06;
        const S5: f64 = -2.5050760253406863e-08;
        const S6: f64 = 1.58969099521155e-10;
        const C1: f64 = 0.0416666666666666;
        const C2: f64 = -0.001388888888887411;
        const C3: f64 = 2.480158728947673e-05;
        const C4: f64 = -2.7557314351390663e-07;
        const C5: f64 = 2.087572321298175e-09;
        const C6: f64 = -1.1359647557788195e-11;

        /// Branch-free (sin x, cos x) for f64, accurate to about 1 ulp for |x| < 2²⁰·π/2:
        /// x = kπ/2 + y by a three-part Cody–Waite reduction, fdlibm's minimax polynomials for
        /// sin y and cos y on [−π/4, π/4], and the quadrant k mod 4 applied by bit masks.
        #[inline(always)]
        pub fn sin_cos_f64(x: f64) -> (f64, f64) {
            let (s, c) = sin_cos6_f64(&[x; 6]);
            (s[0], c[0])
        }

        /// (sin xᵢ, cos xᵢ) of six angles at once, written stage by stage over the array (the
        /// portable form: rustc did not vectorise it on x86-64, so the runtime with lanes gives
        /// `f64` the bit-identical `sin_cos6_f64x4x2` instead).
        #[inline(always)]
        #[allow(clippy::excessive_precision, clippy::unreadable_literal)]
        pub fn sin_cos6_f64(x: &[f64; 6]) -> ([f64; 6], [f64; 6]) {
            let shifted: [f64; 6] = core::array::from_fn(|i| x[i] * FRAC_2_PI + ROUND);
            let y: [f64; 6] = core::array::from_fn(|i| {
                let k = shifted[i] - ROUND;
                ((x[i] - k * PIO2_1) - k * PIO2_2) - k * PIO2_3
            });
            let z: [f64; 6] = core::array::from_fn(|i| y[i] * y[i]);
            // Estrin's scheme: the same polynomials with a short dependency chain
            let z2: [f64; 6] = core::array::from_fn(|i| z[i] * z[i]);
            let z4: [f64; 6] = core::array::from_fn(|i| z2[i] * z2[i]);
            let sin_y: [f64; 6] = core::array::from_fn(|i| {
                let z = z[i];
                let p = (S1 + S2 * z) + z2[i] * (S3 + S4 * z) + z4[i] * (S5 + S6 * z);
                y[i] + y[i] * z * p
            });
            let cos_y: [f64; 6] = core::array::from_fn(|i| {
                let z = z[i];
                let p = (C1 + C2 * z) + z2[i] * (C3 + C4 * z) + z4[i] * (C5 + C6 * z);
                1.0 - 0.5 * z + z2[i] * p
            });
            let quadrant: [u64; 6] = core::array::from_fn(|i| shifted[i].to_bits());
            let sin = core::array::from_fn(|i| {
                let swap = 0u64.wrapping_sub(quadrant[i] & 1);
                let (sb, cb) = (sin_y[i].to_bits(), cos_y[i].to_bits());
                f64::from_bits(((sb & !swap) | (cb & swap)) ^ ((quadrant[i] & 2) << 62))
            });
            let cos = core::array::from_fn(|i| {
                let swap = 0u64.wrapping_sub(quadrant[i] & 1);
                let (sb, cb) = (sin_y[i].to_bits(), cos_y[i].to_bits());
                f64::from_bits(((cb & !swap) | (sb & swap)) ^ (((quadrant[i] + 1) & 2) << 62))
            });
            (sin, cos)
        }

        impl Real for f64 {
            #[inline(always)]
            fn lit(x: f64) -> Self {
                x
            }
            #[inline(always)]
            fn sin_cos(self) -> (Self, Self) {
                sin_cos_f64(self)
            }
            #[inline(always)]
            fn sin_cos6(x: &[Self; 6]) -> ([Self; 6], [Self; 6]) {
                #body
            }
            #[inline(always)]
            fn tanh(self) -> Self {
                libm::tanh(self)
            }
        }

        impl Real for f32 {
            #[inline(always)]
            #[allow(clippy::cast_possible_truncation)]
            fn lit(x: f64) -> Self {
                x as f32
            }
            #[inline(always)]
            #[allow(clippy::cast_possible_truncation)]
            fn sin_cos(self) -> (Self, Self) {
                let (s, c) = sin_cos_f64(f64::from(self));
                (s as f32, c as f32)
            }
            #[inline(always)]
            #[allow(clippy::cast_possible_truncation)]
            fn sin_cos6(x: &[Self; 6]) -> ([Self; 6], [Self; 6]) {
                let (s, c) = sin_cos6_f64(&x.map(f64::from));
                (s.map(|v| v as f32), c.map(|v| v as f32))
            }
            #[inline(always)]
            fn tanh(self) -> Self {
                libm::tanhf(self)
            }
        }
    }
}

/// Statistics of one generation run.
#[derive(Clone, Debug)]
pub struct GenerationStats {
    /// How M(q) was expanded in `mass_matrix`.
    pub mass_matrix_method: MassMatrixMethod,
    /// Per function: name, operation counts, and the M(q) expansion it uses (where it has M).
    pub functions: Vec<(&'static str, OperationCounts, MassMatrixMethod)>,
    /// Per function (same order): its operations by the inputs they depend on.
    pub by_inputs: Vec<crate::breakdown::InputBreakdown>,
    /// Number of standard parameters P.
    pub standard_parameters: usize,
    /// Number of base parameters B.
    pub base_parameters: usize,
    /// How the grouping coefficients were computed.
    pub grouping: crate::base_parameters::GroupingMethod,
}

/// A generated module: formatted source plus statistics.
#[derive(Clone, Debug)]
pub struct GeneratedModule {
    /// Formatted Rust source.
    pub source: String,
    /// Operation counts.
    pub stats: GenerationStats,
}

/// `text` made safe for a `//` comment: letters and digits of any script, ASCII punctuation
/// and the space pass; a backslash becomes `\\`, and every other character (newline, carriage
/// return, NUL, the bidirectional controls U+202A–U+202E, U+2066–U+2069, …) becomes its
/// `\u{…}` escape, so the comment always ends at the end of its own line.
pub fn comment_text(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        if c == '\\' {
            out.push_str("\\\\");
        } else if c == ' ' || c.is_ascii_graphic() || c.is_alphanumeric() {
            out.push(c);
        } else {
            out.extend(c.escape_unicode());
        }
    }
    out
}

/// Why a module could not be generated.
#[derive(Debug, thiserror::Error)]
pub enum GenerateError {
    /// Constant folding produced ±inf or NaN, or a generated function evaluates to ±inf or NaN
    /// at a generic state: the robot's numbers are valid one by one but their products or
    /// quotients leave the range of `f64` (a [`Robot`] built by hand, or one at the edge of the
    /// bounds [`Robot::from_toml_str`] enforces).
    #[error(
        "{origin}: arithmetic overflow in the generated function `{function}` (a value of \
         {value}): the robot's numbers are too large or too small for f64"
    )]
    Overflow {
        /// Where the robot was read from.
        origin: String,
        /// The generated function (or constant) whose expression overflowed.
        function: String,
        /// The non-finite value (inf, -inf or NaN).
        value: f64,
    },
    /// Every generic point the parametric functions were traced at was degenerate: a number
    /// that depends on the base parameters equalled another number, 0 or ±1 there.
    #[error(
        "{origin}: the parametric functions could not be traced: at every generic point tried, \
         a number that depends on the base parameters coincided with another"
    )]
    DegenerateParameters {
        /// Where the robot was read from.
        origin: String,
    },
    /// The emitted tokens do not parse as Rust: a bug in the emitter.
    #[error("{origin}: internal error: the generated tokens do not parse as Rust: {source}")]
    Syntax {
        /// Where the robot was read from.
        origin: String,
        /// The parser's error.
        source: syn::Error,
    },
}

/// Formats tokens as a Rust file with prettyplease.
pub fn format_tokens(tokens: TokenStream) -> Result<String, syn::Error> {
    let file: syn::File = syn::parse2(tokens)?;
    Ok(prettyplease::unparse(&file))
}

/// Products of non-constant terms are not folded, so each function is also evaluated once at a
/// generic state: a robot whose numbers overflow there is not representable in f64. `Err` holds
/// the first non-finite output.
fn check_finite(f: &TracedFunction) -> Result<(), f64> {
    let values = f.graph.evaluate(|input| match input {
        Input::Sin(_) => 0.6,
        Input::Cos(_) => 0.8,
        Input::Qd(_) | Input::Qdd(_) | Input::Tau(_) | Input::Beta(_) => 1.0,
        Input::Coefficient(_) => 1.0,
        Input::CoulombTanh(_) => 0.5,
        // the identity, a mass matrix any solve handles
        Input::MassMatrix(k) => f64::from(u8::from((k as usize).is_multiple_of(DOF + 1))),
        Input::Rhs(_) => 1.0,
    });
    match f
        .outputs
        .iter()
        .map(|o| values[o.0 as usize])
        .find(|v| !v.is_finite())
    {
        Some(value) => Err(value),
        None => Ok(()),
    }
}

/// Random states the base parameters are found from (see [`crate::base_parameters`]).
pub const BASE_PARAMETER_STATES: usize = 60;
/// Their seed.
pub const BASE_PARAMETER_SEED: u64 = 1;

/// Generates the module for `robot`. `robot_file` names the description in the header
/// (use a path relative to the workspace for reproducible output) and `robot_toml` is its text.
pub fn generate_module(
    robot: &Robot,
    robot_file: &str,
    robot_toml: &str,
    runtime: RuntimeLocation,
) -> Result<GeneratedModule, GenerateError> {
    let overflow = |function: &str, value: f64| GenerateError::Overflow {
        origin: robot.origin.clone(),
        function: function.to_string(),
        value,
    };
    let model = Model::new(robot);
    let base = BaseParameters::find(&model, BASE_PARAMETER_STATES, BASE_PARAMETER_SEED)
        .map_err(|e| overflow("base_parameters", e.value))?;
    // Trace with both M(q) expansions and keep, per function that contains M, the one with fewer
    // operations (the fused functions can share more with the column form than M alone does).
    let fixed = crate::terms::FixedParameters::search(
        &model,
        &base,
        &[
            MassMatrixMethod::CompositeRigidBody,
            MassMatrixMethod::Columns,
        ],
        Selection::All,
    );
    let mut functions = crate::terms::trace_all_with(
        &model,
        &fixed,
        MassMatrixMethod::CompositeRigidBody,
        Selection::All,
    );
    let mut methods = vec![MassMatrixMethod::CompositeRigidBody; functions.len()];
    let by_columns = crate::terms::trace_all_with(
        &model,
        &fixed,
        MassMatrixMethod::Columns,
        Selection::WithMassMatrix,
    );
    let cost = |f: &TracedFunction| operation_counts(&f.graph, &f.outputs).total();
    for candidate in by_columns {
        let k = functions
            .iter()
            .position(|f| f.name == candidate.name)
            .expect("both traces list the same functions");
        if cost(&candidate) < cost(&functions[k]) {
            functions[k] = candidate;
            methods[k] = MassMatrixMethod::Columns;
        }
    }
    // the solve for the M that `mass_matrix_and_bias` returns, as emitted
    if let Some(k) = functions
        .iter()
        .position(|f| f.name == "mass_matrix_and_bias")
    {
        functions.push(mass_matrix_solve(&functions[k]));
        methods.push(methods[k]);
    }
    for f in &functions {
        if let Some(value) = f.graph.overflow() {
            return Err(overflow(f.name, value));
        }
        check_finite(f).map_err(|value| overflow(f.name, value))?;
    }
    let limits = robot.joints.iter().flat_map(|j| {
        let p = j.position_limit.unwrap_or([0.0; 2]);
        [j.effort_limit, j.velocity_limit, p[0], p[1]]
    });
    if let Some(value) = limits.chain(robot.gravity).find(|v| !v.is_finite()) {
        return Err(overflow("constants", value));
    }
    let friction = [1.0 / model.coulomb_velocity_scale]
        .into_iter()
        .chain(model.viscous_friction)
        .chain(model.coulomb_friction);
    if let Some(value) = friction.into_iter().find(|v| !v.is_finite()) {
        return Err(overflow("friction", value));
    }
    let method = methods[0];
    let mut tokens = match runtime {
        RuntimeLocation::Inline => emit_runtime(),
        RuntimeLocation::Parent => quote!(
            #[allow(unused_imports)]
            use super::Real;
        ),
    };
    tokens.extend(emit_constants(robot, robot_toml));
    let mut stats = Vec::new();
    let mut by_inputs = Vec::new();
    for (f, m) in functions.iter().zip(&methods) {
        tokens.extend(emit_function(f));
        stats.push((f.name, operation_counts(&f.graph, &f.outputs), *m));
        by_inputs.push(crate::breakdown::InputBreakdown::of(&f.graph, &f.outputs));
    }
    tokens.extend(emit_friction(&model));
    // The parametric functions over the base parameters.
    tokens.extend(emit_base_parameters(&model, &base));
    let mut parametric = Vec::new();
    for set in [CoefficientSet::General, CoefficientSet::Sparse] {
        let functions =
            crate::terms::trace_parametric(&model, &base, set).map_err(|e| match e {
                crate::terms::ParametricTraceError::Degenerate => {
                    GenerateError::DegenerateParameters {
                        origin: robot.origin.clone(),
                    }
                }
                crate::terms::ParametricTraceError::Overflow { function, value } => {
                    overflow(function, value)
                }
            })?;
        for f in &functions {
            check_finite(f).map_err(|value| overflow(f.name, value))?;
        }
        let count = Ident::new(set.constant(), Span::call_site());
        let value = functions[0].outputs.len();
        let doc = format!(
            "Number of coefficients k that `{}` computes from β.",
            set.function()
        );
        tokens.extend(quote! {
            #[doc = #doc]
            pub const #count: usize = #value;
        });
        parametric.extend(functions);
    }
    let support = crate::terms::sparse_support(&model, &base);
    tokens.extend(quote! {
        /// Which base parameters the sparse parametric functions (`…_ps`) take as they are
        /// (true) and which as zero (false): the robot file's own non-zero β.
        pub const SPARSE_BASE_PARAMETERS: [bool; BASE_PARAMETERS] = [#(#support),*];
    });
    for f in parametric
        .into_iter()
        .chain(crate::terms::trace_regressors(&model, &base))
    {
        tokens.extend(emit_function(&f));
        stats.push((
            f.name,
            operation_counts(&f.graph, &f.outputs),
            MassMatrixMethod::CompositeRigidBody,
        ));
        by_inputs.push(crate::breakdown::InputBreakdown::of(&f.graph, &f.outputs));
    }
    let body = format_tokens(tokens).map_err(|source| GenerateError::Syntax {
        origin: robot.origin.clone(),
        source,
    })?;
    // The header is a comment, so nothing in it may end the comment line: the robot file label
    // and the robot name go through `comment_text`, which escapes everything but printable
    // characters (newlines, NUL, bidirectional controls, backslashes). The exact strings are
    // in the `NAME` and `ROBOT_TOML` constants, which are string literal tokens.
    let robot_file = comment_text(robot_file);
    let header = format!(
        "// @generated by the `codegen` crate from `{robot_file}` ({}). Do not edit.\n\
         // Regenerate: `cargo run -p codegen -- {robot_file} -o FILE.rs` (the `ur5-dyn-generated`\n\
         // crate does this in its build script whenever the robot file changes).\n\
         // Needs the `libm` crate (tanh in friction); no std, no allocation, no branches, no loops.\n\n",
        comment_text(&robot.name)
    );
    Ok(GeneratedModule {
        source: header + &body,
        stats: GenerationStats {
            mass_matrix_method: method,
            functions: stats,
            by_inputs,
            standard_parameters: base.layout.len(),
            base_parameters: base.len(),
            grouping: base.method,
        },
    })
}

/// The `Real` implementations for SIMD lanes of the `wide` crate (the including crate depends on
/// it): `f64x4`, `f64x8` evaluate 4 or 8 states per call with the scalar code's sin/cos written
/// lane-wise — the same operations in the same order, the quadrant and signs taken from the same
/// bits by lane masks — so each lane is bit-identical to the `f64` result for every input (no
/// operation is fused); `f32x8`, `f32x16` take sin/cos per lane through the f64 function, as the
/// `f32` scalar does; tanh is `libm`'s per lane in both, as in the scalar.
pub fn emit_lane_runtime() -> TokenStream {
    quote! {
        /// (sin xᵢ, cos xᵢ) of six f64 angles in two passes of the f64x4 `Real::sin_cos` (two
        /// lanes idle): the reduction and polynomials of `sin_cos6_f64`, operation for operation,
        /// so the same bits, in vector instructions the compiler does not find for the array
        /// form. Two 256-bit passes, not one 512-bit one: on this project's AVX-512 machine the
        /// 512-bit pass made the scalar code around it 30–50 % slower (a lower clock), the 256-bit
        /// passes take g(q) from 28 to 20 ns and forward dynamics from 96 to 86 ns.
        #[inline(always)]
        pub fn sin_cos6_f64x4x2(x: &[f64; 6]) -> ([f64; 6], [f64; 6]) {
            let low = wide::f64x4::new([x[0], x[1], x[2], x[3]]);
            let high = wide::f64x4::new([x[4], x[5], 0.0, 0.0]);
            let (s0, c0) = <wide::f64x4 as Real>::sin_cos(low);
            let (s1, c1) = <wide::f64x4 as Real>::sin_cos(high);
            let (s0, c0, s1, c1) = (s0.to_array(), c0.to_array(), s1.to_array(), c1.to_array());
            (
                [s0[0], s0[1], s0[2], s0[3], s1[0], s1[1]],
                [c0[0], c0[1], c0[2], c0[3], c1[0], c1[1]],
            )
        }

        /// (sin xᵢ, cos xᵢ) of six lane vectors, each through the type's own `Real::sin_cos`
        /// (never the lane type's inherent `sin_cos`, which is another polynomial).
        #[inline(always)]
        fn sin_cos_each<T: Real>(x: &[T; 6]) -> ([T; 6], [T; 6]) {
            let both: [(T, T); 6] = core::array::from_fn(|i| <T as Real>::sin_cos(x[i]));
            (core::array::from_fn(|i| both[i].0), core::array::from_fn(|i| both[i].1))
        }

        macro_rules! real_f64_lanes {
            ($lanes:ty, $bits:ty) => {
                impl Real for $lanes {
                    #[inline(always)]
                    fn lit(x: f64) -> Self {
                        <$lanes>::splat(x)
                    }
                    #[inline(always)]
                    fn sin_cos(self) -> (Self, Self) {
                        let s = <$lanes>::splat;
                        let shifted = self * s(FRAC_2_PI) + s(ROUND);
                        let k = shifted - s(ROUND);
                        let y = ((self - k * s(PIO2_1)) - k * s(PIO2_2)) - k * s(PIO2_3);
                        let z = y * y;
                        let z2 = z * z;
                        let z4 = z2 * z2;
                        let ps = (s(S1) + s(S2) * z) + z2 * (s(S3) + s(S4) * z) + z4 * (s(S5) + s(S6) * z);
                        let sin_y = y + y * z * ps;
                        let pc = (s(C1) + s(C2) * z) + z2 * (s(C3) + s(C4) * z) + z4 * (s(C5) + s(C6) * z);
                        let cos_y = s(1.0) - s(0.5) * z + z2 * pc;
                        // the quadrant from the low bits of `shifted` and the signs by bit masks,
                        // exactly as `sin_cos6_f64` does, so both agree for every input
                        let quadrant: $bits = wide::bytemuck::cast(shifted);
                        let one = <$bits>::splat(1);
                        let two = <$bits>::splat(2);
                        let odd: $lanes = wide::bytemuck::cast(<$bits>::splat(0) - (quadrant & one));
                        let sin_abs: $bits = wide::bytemuck::cast(odd.select(cos_y, sin_y));
                        let cos_abs: $bits = wide::bytemuck::cast(odd.select(sin_y, cos_y));
                        (
                            wide::bytemuck::cast(sin_abs ^ ((quadrant & two) << 62u32)),
                            wide::bytemuck::cast(cos_abs ^ (((quadrant + one) & two) << 62u32)),
                        )
                    }
                    #[inline(always)]
                    fn sin_cos6(x: &[Self; 6]) -> ([Self; 6], [Self; 6]) {
                        sin_cos_each(x)
                    }
                    #[inline(always)]
                    fn tanh(self) -> Self {
                        // libm per lane, as the scalar does (`wide`'s tanh differs by ulps)
                        let v = self.to_array();
                        <$lanes>::new(core::array::from_fn(|i| libm::tanh(v[i])))
                    }
                }
            };
        }
        real_f64_lanes!(wide::f64x4, wide::u64x4);
        real_f64_lanes!(wide::f64x8, wide::u64x8);

        macro_rules! real_f32_lanes {
            ($lanes:ty, $n:literal) => {
                impl Real for $lanes {
                    #[inline(always)]
                    #[allow(clippy::cast_possible_truncation)]
                    fn lit(x: f64) -> Self {
                        <$lanes>::splat(x as f32)
                    }
                    #[inline(always)]
                    #[allow(clippy::cast_possible_truncation)]
                    fn sin_cos(self) -> (Self, Self) {
                        let v = self.to_array();
                        let both: [(f64, f64); $n] = core::array::from_fn(|i| sin_cos_f64(f64::from(v[i])));
                        (
                            <$lanes>::new(core::array::from_fn(|i| both[i].0 as f32)),
                            <$lanes>::new(core::array::from_fn(|i| both[i].1 as f32)),
                        )
                    }
                    #[inline(always)]
                    fn sin_cos6(x: &[Self; 6]) -> ([Self; 6], [Self; 6]) {
                        sin_cos_each(x)
                    }
                    #[inline(always)]
                    fn tanh(self) -> Self {
                        let v = self.to_array();
                        <$lanes>::new(core::array::from_fn(|i| libm::tanhf(v[i])))
                    }
                }
            };
        }
        real_f32_lanes!(wide::f32x8, 8);
        real_f32_lanes!(wide::f32x16, 16);
    }
}

/// The `Real` runtime with the lane implementations of [`emit_lane_runtime`] (the including
/// crate depends on `wide`); `f64`'s six-angle sin/cos runs in two f64x4 passes (`sin_cos6_f64x4x2`).
pub fn generate_runtime_with_lanes() -> Result<String, syn::Error> {
    let mut tokens = emit_runtime_with_f64_sin_cos6(quote! { sin_cos6_f64x4x2(x) });
    tokens.extend(emit_lane_runtime());
    let body = format_tokens(tokens)?;
    Ok(format!(
        "// @generated by the `codegen` crate: the `Real` trait the generated dynamics use, with \
         SIMD-lane implementations.\n\n{body}"
    ))
}

/// Generates only the `Real` runtime (for crates that include several models).
pub fn generate_runtime() -> Result<String, syn::Error> {
    let body = format_tokens(emit_runtime())?;
    Ok(format!(
        "// @generated by the `codegen` crate: the `Real` trait the generated dynamics use.\n\n{body}"
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::terms::{Folding, mass_matrix_structure, trace_all, trace_mass_matrix_solve};

    const UR5: &str = include_str!("../../robots/ur5.toml");

    /// `mass_matrix_and_bias` of `toml`, with each M(q) expansion.
    fn fused(toml: &str) -> Vec<TracedFunction> {
        let robot = Robot::from_toml_str(toml, "test.toml").expect("valid robot");
        let model = Model::new(&robot);
        let base = BaseParameters::find(&model, BASE_PARAMETER_STATES, BASE_PARAMETER_SEED)
            .expect("base parameters");
        [
            MassMatrixMethod::CompositeRigidBody,
            MassMatrixMethod::Columns,
        ]
        .into_iter()
        .flat_map(|method| trace_all(&model, &base, method, Selection::WithMassMatrix))
        .filter(|f| f.name == "mass_matrix_and_bias")
        .collect()
    }

    /// The plain solve always reproduces `solve_spd`; the generator's choice does too; on the
    /// UR5 the choice is the folded solve, with fewer operations. A UR5 whose last two axes are
    /// parallel (α₅ = 0; link 6's centre of mass on its axis) has constant M₅₅, M₅₆ and M₆₆, a
    /// structure whose folded trace the graph re-associates, so the check has work to do there.
    #[test]
    fn the_chosen_mass_matrix_solve_reproduces_the_full_solve() {
        let parallel_wrist = UR5.replacen(
            "alpha = -1.5707963267948966  # −π/2",
            "alpha = 0.0  # 0, parallel to joint 6",
            1,
        );
        assert_ne!(parallel_wrist, UR5);
        for (name, toml) in [("ur5", UR5), ("parallel wrist", parallel_wrist.as_str())] {
            for f in fused(toml) {
                let structure = mass_matrix_structure(&f);
                let plain = trace_mass_matrix_solve(&structure, Folding::None);
                assert!(
                    reproduces_full_solve(&plain, &structure),
                    "{name}: plain solve"
                );
                let chosen = mass_matrix_solve(&f);
                assert!(
                    reproduces_full_solve(&chosen, &structure),
                    "{name}: chosen solve"
                );
                let ops = |g: &TracedFunction| operation_counts(&g.graph, &g.outputs).total();
                if name == "ur5" {
                    assert!(
                        ops(&chosen) < ops(&plain),
                        "ur5: the folded solve is chosen"
                    );
                }
                // the folded trace of the parallel wrist is re-associated: the check fails
                // there and the generator falls back to the plain solve
                let folded = trace_mass_matrix_solve(&structure, Folding::Structural);
                assert_eq!(
                    reproduces_full_solve(&folded, &structure),
                    name == "ur5",
                    "{name}: folded solve"
                );
            }
        }
    }
}
