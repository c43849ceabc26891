//! Symbolic partial derivatives ∂/∂q_j of expressions in the DAG.
//!
//! q_j enters only through s_j = sin q_j and c_j = cos q_j, so ∂s_j/∂q_j = c_j and
//! ∂c_j/∂q_j = −s_j; every other input is independent of q. Results are memoised per node, so
//! differentiating many entries of one matrix shares work and nodes.

use crate::fast_hash::FastMap as HashMap;

use crate::expr::{ExprId, Graph, Input, Node};

/// Differentiates expressions of `graph` with respect to one joint coordinate.
pub struct Differentiator<'g> {
    graph: &'g Graph,
    joint: u8,
    memo: HashMap<ExprId, ExprId>,
}

impl<'g> Differentiator<'g> {
    /// A differentiator for ∂/∂q_joint (0-based).
    pub fn new(graph: &'g Graph, joint: usize) -> Differentiator<'g> {
        Differentiator {
            graph,
            joint: u8::try_from(joint).expect("joint index fits u8"),
            memo: HashMap::default(),
        }
    }

    /// ∂e/∂q_joint.
    pub fn derivative(&mut self, e: ExprId) -> ExprId {
        if let Some(&d) = self.memo.get(&e) {
            return d;
        }
        let g = self.graph;
        let d = match g.node(e) {
            Node::Const(_) => g.constant(0.0),
            Node::Var(Input::Sin(j)) if j == self.joint => g.var(Input::Cos(j)),
            Node::Var(Input::Cos(j)) if j == self.joint => {
                let s = g.var(Input::Sin(j));
                g.add(Node::Neg(s))
            }
            Node::Var(_) => g.constant(0.0),
            Node::Add(a, b) => {
                let da = self.derivative(a);
                let db = self.derivative(b);
                g.add(Node::Add(da, db))
            }
            Node::Mul(a, b) => {
                let da = self.derivative(a);
                let db = self.derivative(b);
                let l = g.add(Node::Mul(da, b));
                let r = g.add(Node::Mul(a, db));
                g.add(Node::Add(l, r))
            }
            Node::Neg(a) => {
                let da = self.derivative(a);
                g.add(Node::Neg(da))
            }
            Node::Recip(a) => {
                // ∂(1/a) = −∂a · (1/a)²
                let da = self.derivative(a);
                let r2 = g.add(Node::Mul(e, e));
                let p = g.add(Node::Mul(da, r2));
                g.add(Node::Neg(p))
            }
        };
        self.memo.insert(e, d);
        d
    }
}
