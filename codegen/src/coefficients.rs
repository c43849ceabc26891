//! Coefficients of the parametric functions: the numbers of a trace at a generic β* that stand
//! for functions of the base parameters β, each carried as an expression over β.
//!
//! The parametric functions are traced and factored exactly as the fixed ones, with the base
//! parameters folded in as numbers — but numbers of a generic point β* (the nominal values
//! scattered by a fixed pseudo-random factor, zeros made non-zero), so that no value coincides
//! with another, with 0 or with ±1 by accident. Every folded number that depends on β* (a
//! product β*₃·a₂·d₄, a merged like-term coefficient β*₁ + β*₇, a reciprocal of a constant
//! mass-matrix entry) is recorded here, keyed by its bits, with its expression over the inputs
//! β_b in a separate graph ([`Coefficients::graph`]). The emitted `…_p` functions read those
//! numbers from an array that `parametric_coefficients(β)` fills once per β, so they do the
//! arithmetic of the fixed functions, not the arithmetic of the inertial parameters.
//!
//! Two different expressions recorded under one number (the same value built along two
//! roundings, or an accidental coincidence) are kept as a [`Coefficients::conflicts`] pair that
//! the generator checks by evaluation at a second point.

use crate::expr::{ExprId, Graph, Input, Node};
use crate::fast_hash::FastMap as HashMap;
use std::cell::RefCell;

/// The record of β-dependent numbers of one parametric trace.
#[derive(Debug)]
pub struct Coefficients {
    /// Expressions over `Input::Beta` (and constants).
    graph: Graph,
    /// β*_b.
    point: Vec<f64>,
    /// Bits of a recorded number → its expression in `graph`.
    expressions: RefCell<HashMap<u64, ExprId>>,
    /// Expressions recorded under the same number (or under 0 or ±1), which must be equal.
    conflicts: RefCell<Vec<(ExprId, ExprId)>>,
}

impl Coefficients {
    /// A record whose inputs β_b are the numbers `point[b]`; a zero entry is a β taken as zero,
    /// not an input. Entries that are equal or ±1 are recorded as conflicts (a degenerate point).
    pub fn new(point: Vec<f64>) -> Coefficients {
        let graph = Graph::new();
        let mut expressions = HashMap::default();
        let mut conflicts = Vec::new();
        for (b, &v) in point.iter().enumerate() {
            if v == 0.0 {
                // a β the trace takes as zero (the sparse family) is the number 0, no input
                continue;
            }
            let var = graph.var(Input::Beta(b as u8));
            if let Some(previous) = expressions.insert(v.to_bits(), var) {
                conflicts.push((previous, var));
            }
            if v.abs() == 1.0 {
                // the graphs fold ±1 structurally: β_b would be lost
                conflicts.push((var, graph.constant(v)));
            }
        }
        Coefficients {
            graph,
            point,
            expressions: RefCell::new(expressions),
            conflicts: RefCell::new(conflicts),
        }
    }

    /// β*_b, the number the trace folds in for β_b.
    pub fn point(&self, b: usize) -> f64 {
        self.point[b]
    }

    /// The graph of the expressions over β.
    pub fn graph(&self) -> &Graph {
        &self.graph
    }

    /// The expression of `value` over β if it is a recorded β-dependent number.
    pub fn expression(&self, value: f64) -> Option<ExprId> {
        self.expressions.borrow().get(&value.to_bits()).copied()
    }

    /// Pairs of expressions that were recorded under one number (the second possibly the
    /// constant 0 or ±1 that a recorded result equalled): equal functions of β unless β* was
    /// degenerate.
    pub fn conflicts(&self) -> Vec<(ExprId, ExprId)> {
        self.conflicts.borrow().clone()
    }

    /// The expression of any number: its record, or the number itself as a constant.
    fn of(&self, value: f64) -> ExprId {
        self.expression(value)
            .unwrap_or_else(|| self.graph.constant(value))
    }

    /// Records `result` = `node` (built over the operands' expressions) if an operand is
    /// recorded.
    fn record(&self, result: f64, operands: &[f64], node: impl FnOnce(&Self) -> Node) {
        if !operands.iter().any(|&v| self.expression(v).is_some()) || !result.is_finite() {
            return;
        }
        let expr = self.graph.add(node(self));
        if self.graph.constant_value(expr).is_some() {
            // β cancelled: a plain number
            return;
        }
        let result = if result == 0.0 { 0.0 } else { result };
        if result == 0.0 || result.abs() == 1.0 {
            // the graphs treat 0 and ±1 structurally; a β-dependent value may not equal one
            let constant = self.graph.constant(result);
            self.conflicts.borrow_mut().push((expr, constant));
            return;
        }
        let mut expressions = self.expressions.borrow_mut();
        match expressions.get(&result.to_bits()) {
            Some(&previous) if previous != expr => {
                self.conflicts.borrow_mut().push((previous, expr));
            }
            Some(_) => {}
            None => {
                expressions.insert(result.to_bits(), expr);
            }
        }
    }
}

/// Arithmetic on the numbers of a trace: plain `f64` arithmetic that also records results that
/// depend on β when the trace has [`Coefficients`].
#[derive(Clone, Copy)]
pub struct Numbers<'a>(pub Option<&'a Coefficients>);

impl Numbers<'_> {
    /// −a.
    pub fn neg(self, a: f64) -> f64 {
        let r = -a;
        if let Some(c) = self.0 {
            c.record(r, &[a], |c| Node::Neg(c.of(a)));
        }
        r
    }

    /// a + b.
    pub fn add(self, a: f64, b: f64) -> f64 {
        let r = a + b;
        if let Some(c) = self.0 {
            c.record(r, &[a, b], |c| Node::Add(c.of(a), c.of(b)));
        }
        r
    }

    /// a · b.
    pub fn mul(self, a: f64, b: f64) -> f64 {
        let r = a * b;
        if let Some(c) = self.0 {
            c.record(r, &[a, b], |c| Node::Mul(c.of(a), c.of(b)));
        }
        r
    }

    /// 1 / a.
    pub fn recip(self, a: f64) -> f64 {
        let r = 1.0 / a;
        if let Some(c) = self.0 {
            c.record(r, &[a], |c| Node::Recip(c.of(a)));
        }
        r
    }

    /// |a|.
    pub fn abs(self, a: f64) -> f64 {
        if a < 0.0 { self.neg(a) } else { a }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_folded_number_carries_its_expression_over_beta() {
        let c = Coefficients::new(vec![1.7, -0.3]);
        let n = Numbers(Some(&c));
        // (β₀·0.5 + β₁)·β₀ is not linear, but any function of β is a coefficient
        let k = n.mul(n.add(n.mul(c.point(0), 0.5), c.point(1)), c.point(0));
        let e = c.expression(k).expect("recorded");
        let at = |b0: f64, b1: f64| {
            c.graph().evaluate(|i| match i {
                Input::Beta(0) => b0,
                Input::Beta(1) => b1,
                _ => f64::NAN,
            })[e.0 as usize]
        };
        assert_eq!(at(1.7, -0.3), k);
        assert_eq!(at(2.0, 1.0), (2.0 * 0.5 + 1.0) * 2.0);
        // plain numbers are not recorded
        assert_eq!(c.expression(n.mul(2.0, 3.0)), None);
        assert!(c.conflicts().is_empty());
    }

    #[test]
    fn a_dependent_number_equal_to_one_is_a_conflict() {
        let c = Coefficients::new(vec![0.5]);
        let n = Numbers(Some(&c));
        let one = n.mul(c.point(0), 2.0);
        assert_eq!(one, 1.0);
        assert_eq!(c.conflicts().len(), 1);
    }
}
