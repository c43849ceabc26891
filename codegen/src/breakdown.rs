//! Where a generated function's arithmetic goes: its operations grouped by the runtime inputs
//! each one depends on.
//!
//! τ = M(q)q̈ + C(q,q̇)q̇ + g(q) is linear in q̈ and quadratic in q̇, so the class of an operation
//! says which term it serves: one that reads only q (through sin/cos) and constants is position
//! geometry shared by all terms (rotations, g, the entries of M); one that reads q̇ but not q̈ is
//! the velocity product C q̇; q̈ but not q̇, the inertial term M q̈; both, the sums where the two
//! meet. Forward dynamics adds τ (the solve's right-hand side), the parametric functions β.
//! Counted after dead-code elimination exactly as [`crate::emit::operation_counts`] counts
//! (so the classes sum to its total).

use std::fmt;

use crate::emit::operation_nodes;
use crate::expr::{ExprId, Graph, Input, Node};

/// The runtime inputs an operation depends on (sin/cos of q are implied and not listed).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct InputClass(u8);

impl InputClass {
    const BETA: u8 = 1;
    const MASS_MATRIX: u8 = 2;
    const QD: u8 = 4;
    const QDD: u8 = 8;
    const TAU: u8 = 16;
    const RHS: u8 = 32;
    /// The names, in the order they are printed.
    const NAMES: [(u8, &'static str); 6] = [
        (Self::BETA, "β"),
        (Self::MASS_MATRIX, "M"),
        (Self::QD, "q̇"),
        (Self::QDD, "q̈"),
        (Self::TAU, "τ"),
        (Self::RHS, "b"),
    ];

    fn of_input(input: Input) -> InputClass {
        InputClass(match input {
            Input::Sin(_) | Input::Cos(_) => 0,
            // tanh(q̇/v_s) is a function of q̇
            Input::Qd(_) | Input::CoulombTanh(_) => Self::QD,
            Input::Qdd(_) => Self::QDD,
            Input::Tau(_) => Self::TAU,
            Input::Beta(_) | Input::Coefficient(_) => Self::BETA,
            Input::MassMatrix(_) => Self::MASS_MATRIX,
            Input::Rhs(_) => Self::RHS,
        })
    }

    /// Whether operations of this class read q̇.
    pub fn reads_velocity(self) -> bool {
        self.0 & Self::QD != 0
    }

    /// Whether operations of this class read q̈.
    pub fn reads_acceleration(self) -> bool {
        self.0 & Self::QDD != 0
    }

    /// Whether operations of this class read nothing but q (and constants).
    pub fn is_position_only(self) -> bool {
        self.0 == 0
    }
}

impl fmt::Display for InputClass {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.0 == 0 {
            return f.write_str("q only");
        }
        let names: Vec<&str> = Self::NAMES
            .iter()
            .filter(|(bit, _)| self.0 & bit != 0)
            .map(|&(_, name)| name)
            .collect();
        write!(f, "with {}", names.join(","))
    }
}

/// Operation counts of one function by [`InputClass`], classes in a fixed order.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct InputBreakdown {
    /// (class, number of operations), only classes with operations, sorted by class.
    pub classes: Vec<(InputClass, usize)>,
}

impl InputBreakdown {
    /// The breakdown of the outputs of `graph`.
    pub fn of(graph: &Graph, outputs: &[ExprId]) -> InputBreakdown {
        let nodes = graph.nodes();
        // children precede their parents in the graph, so one forward pass propagates the classes
        let mut class = vec![InputClass::default(); nodes.len()];
        for (i, node) in nodes.iter().enumerate() {
            class[i] = match *node {
                Node::Const(_) => InputClass::default(),
                Node::Var(input) => InputClass::of_input(input),
                Node::Neg(a) | Node::Recip(a) => class[a.0 as usize],
                Node::Add(a, b) | Node::Mul(a, b) => {
                    InputClass(class[a.0 as usize].0 | class[b.0 as usize].0)
                }
            };
        }
        let mut counts = std::collections::BTreeMap::new();
        // a division a / y is counted with what it reads, a's inputs and y's
        for reads in operation_nodes(graph, outputs).into_iter().flatten() {
            *counts.entry(class[reads]).or_insert(0) += 1;
        }
        InputBreakdown {
            classes: counts.into_iter().collect(),
        }
    }

    /// All operations.
    pub fn total(&self) -> usize {
        self.classes.iter().map(|&(_, n)| n).sum()
    }

    /// The operations of the classes that `keep` selects.
    pub fn count(&self, keep: impl Fn(InputClass) -> bool) -> usize {
        self.classes
            .iter()
            .filter(|&&(c, _)| keep(c))
            .map(|&(_, n)| n)
            .sum()
    }
}

impl fmt::Display for InputBreakdown {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let parts: Vec<String> = self
            .classes
            .iter()
            .map(|(c, n)| format!("{c} {n}"))
            .collect();
        f.write_str(&parts.join(", "))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::expr::Sym;
    use crate::scalar::Scalar;

    #[test]
    fn classes_follow_the_inputs_and_sum_to_the_operation_count() {
        let g = Graph::new();
        let s = g.sym(g.var(Input::Sin(0)));
        let c = g.sym(g.var(Input::Cos(0)));
        let qd = g.sym(g.var(Input::Qd(0)));
        let qdd = g.sym(g.var(Input::Qdd(0)));
        let k = Sym::constant(&g, 2.5);
        // (s·c)·k position only (2 ops), qd·qd (1), s·qdd (1), and the two sums (2)
        let geometry = s * c * k;
        let velocity = qd * qd;
        let inertia = s * qdd;
        let out = geometry + velocity + inertia;
        let b = InputBreakdown::of(&g, &[out.id]);
        let total = crate::emit::operation_counts(&g, &[out.id]).total();
        assert_eq!(b.total(), total);
        assert_eq!(b.count(InputClass::is_position_only), 2);
        assert_eq!(
            b.count(|c| c.reads_velocity() && !c.reads_acceleration()),
            2,
            "qd·qd and geometry + velocity"
        );
        assert_eq!(
            b.count(|c| c.reads_acceleration() && !c.reads_velocity()),
            1
        );
        assert_eq!(b.count(|c| c.reads_velocity() && c.reads_acceleration()), 1);
        assert_eq!(b.to_string(), "q only 2, with q̇ 2, with q̈ 1, with q̇,q̈ 1");
    }

    #[test]
    fn a_division_counts_with_both_of_its_operands() {
        let g = Graph::new();
        let s = g.sym(g.var(Input::Sin(0)));
        let c = g.sym(g.var(Input::Cos(0)));
        let qd = g.sym(g.var(Input::Qd(0)));
        // qd / (s + c): emitted as one division, reading q̇ and q
        let out = qd * (s + c).recip();
        let b = InputBreakdown::of(&g, &[out.id]);
        assert_eq!(crate::emit::operation_counts(&g, &[out.id]).div, 1);
        assert_eq!(b.to_string(), "q only 1, with q̇ 1");
    }
}
