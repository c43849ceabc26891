//! Traces the dynamics terms symbolically: one expression DAG per generated function.
//!
//! * g(q) = τ(q, 0, 0); C(q,q̇)q̇ = τ(q, q̇, 0) without gravity; h = τ(q, q̇, 0);
//! * M(q) by the composite-rigid-body pass or column by column (M e_j = τ(q, 0, e_j) without
//!   gravity), whichever gives fewer operations after dead-code elimination;
//! * the Coriolis matrix from Christoffel symbols of M,
//!   C_ij = ½ Σ_k (∂M_ij/∂q_k + ∂M_ik/∂q_j − ∂M_jk/∂q_i) q̇_k, so that Ṁ − 2C is skew-symmetric;
//! * forward dynamics q̈ = M⁻¹(τ − h) with an unrolled LDLᵀ solve.

use crate::base_parameters::BaseParameters;
use crate::crba;
use crate::diff::Differentiator;
use crate::expr::{ExprId, Graph, Input, Sym};
use crate::inertials::Inertials;
use crate::kinematics;
use crate::model::Model;
use crate::rnea::{self, JointTrig};
use crate::robot::DOF;
use crate::scalar::Scalar;
use crate::solve::solve_spd;

/// A parameter of a generated function: each is `&[T; 6]`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Param {
    /// Joint positions q (rad).
    Q,
    /// Joint velocities q̇ (rad/s).
    Qd,
    /// Joint accelerations q̈ (rad/s²).
    Qdd,
    /// Joint torques τ (N·m).
    Tau,
    /// Base parameters β (`&[T; BASE_PARAMETERS]`).
    Beta,
}

impl Param {
    /// The Rust parameter name.
    pub fn name(self) -> &'static str {
        match self {
            Param::Q => "q",
            Param::Qd => "qd",
            Param::Qdd => "qdd",
            Param::Tau => "tau",
            Param::Beta => "beta",
        }
    }
}

/// The return type of a generated function.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Shape {
    /// `[T; 6]` (6 outputs).
    Vector,
    /// `[[T; 6]; 6]` (36 outputs, row-major).
    Matrix,
    /// `([[T; 6]; 6], [T; 6])` (36 + 6 outputs).
    MatrixAndVector,
    /// `([[T; 3]; 3], [T; 3])` (9 + 3 outputs).
    Pose,
}

/// How M(q) was expanded.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MassMatrixMethod {
    /// Composite-rigid-body algorithm.
    CompositeRigidBody,
    /// One gravity-free Newton–Euler pass per column.
    Columns,
}

/// One traced function: its signature and the DAG of its outputs.
#[derive(Debug)]
pub struct TracedFunction {
    /// Function name (fixed; other crates rely on it).
    pub name: &'static str,
    /// Doc comment: equation and units.
    pub doc: &'static str,
    /// Parameters in order.
    pub params: Vec<Param>,
    /// Return shape.
    pub shape: Shape,
    /// The expression graph.
    pub graph: Graph,
    /// Output nodes in row-major order of `shape`.
    pub outputs: Vec<ExprId>,
}

fn trig(graph: &Graph) -> JointTrig<Sym<'_>> {
    JointTrig {
        sin: std::array::from_fn(|j| graph.sym(graph.var(Input::Sin(j as u8)))),
        cos: std::array::from_fn(|j| graph.sym(graph.var(Input::Cos(j as u8)))),
    }
}

fn inputs(graph: &Graph, make: fn(u8) -> Input) -> [Sym<'_>; DOF] {
    std::array::from_fn(|j| graph.sym(graph.var(make(j as u8))))
}

fn zeros(graph: &Graph) -> [Sym<'_>; DOF] {
    [Sym::constant(graph, 0.0); DOF]
}

fn mass_matrix_sym<'g>(
    model: &Model,
    graph: &'g Graph,
    trig: &JointTrig<Sym<'g>>,
    method: MassMatrixMethod,
) -> [[Sym<'g>; DOF]; DOF] {
    match method {
        MassMatrixMethod::CompositeRigidBody => crba::mass_matrix(model, graph, trig),
        MassMatrixMethod::Columns => {
            let zero = zeros(graph);
            let mut m = [[Sym::constant(graph, 0.0); DOF]; DOF];
            for j in 0..DOF {
                let mut unit = zero;
                unit[j] = Sym::constant(graph, 1.0);
                let column = rnea::inverse_dynamics(model, graph, trig, &zero, &unit, false);
                for i in 0..DOF {
                    m[i][j] = column[i];
                }
            }
            // the columns are symmetric only up to rounding; use the lower triangle for both
            for i in 0..DOF {
                for j in i + 1..DOF {
                    m[i][j] = m[j][i];
                }
            }
            m
        }
    }
}

fn flatten(m: &[[Sym<'_>; DOF]; DOF]) -> Vec<ExprId> {
    m.iter().flatten().map(|s| s.id).collect()
}

fn ids(v: &[Sym<'_>]) -> Vec<ExprId> {
    v.iter().map(|s| s.id).collect()
}

/// The generated functions whose expansion contains M(q) (and so depends on [`MassMatrixMethod`]).
pub const USES_MASS_MATRIX: [&str; 4] = [
    "mass_matrix",
    "coriolis_matrix",
    "mass_matrix_and_bias",
    "forward_dynamics",
];

/// Which functions [`trace_all`] traces.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Selection {
    /// Every generated function.
    All,
    /// Only those listed in [`USES_MASS_MATRIX`].
    WithMassMatrix,
}

fn traced(
    selection: Selection,
    name: &'static str,
    doc: &'static str,
    params: Vec<Param>,
    shape: Shape,
    build: impl for<'g> FnOnce(&'g Graph) -> Vec<ExprId>,
) -> Option<TracedFunction> {
    if selection == Selection::WithMassMatrix && !USES_MASS_MATRIX.contains(&name) {
        return None;
    }
    let graph = Graph::new();
    let outputs = build(&graph);
    Some(TracedFunction {
        name,
        doc,
        params,
        shape,
        graph,
        outputs,
    })
}

/// The inertials of the parametric functions: standard parameter `independent[b]` is the input
/// β_b, every other standard parameter is zero (its effect is carried by the β it is grouped
/// into), so Newton–Euler over them gives τ = Y_b(q, q̇, q̈)·β.
fn base_inertials<'g>(graph: &'g Graph, base: &BaseParameters) -> Inertials<Sym<'g>> {
    let mut pi = vec![Sym::constant(graph, 0.0); base.layout.len()];
    for (b, &k) in base.independent.iter().enumerate() {
        pi[k] = graph.sym(graph.var(Input::Beta(b as u8)));
    }
    Inertials::from_standard(graph, &pi)
}

/// Traces the parametric functions (`…_p`, base parameters β as their first argument).
pub fn trace_parametric(model: &Model, base: &BaseParameters) -> Vec<TracedFunction> {
    use Param::*;
    let all = Selection::All;
    [
        traced(
            all,
            "inverse_dynamics_p",
            "Inverse dynamics τ = Y_b(q, q̇, q̈)·β (N·m) for base parameters β, by recursive Newton–Euler over them.",
            vec![Beta, Q, Qd, Qdd],
            Shape::Vector,
            |g| {
                let inertials = base_inertials(g, base);
                let qd = inputs(g, Input::Qd);
                let qdd = inputs(g, Input::Qdd);
                ids(&rnea::inverse_dynamics_with(model, &inertials, g, &trig(g), &qd, &qdd, true))
            },
        ),
        traced(
            all,
            "mass_matrix_p",
            "Mass matrix M(q) (kg·m²) for base parameters β, composite rigid body.",
            vec![Beta, Q],
            Shape::Matrix,
            |g| {
                let inertials = base_inertials(g, base);
                flatten(&crba::mass_matrix_with(model, &inertials, g, &trig(g)))
            },
        ),
        traced(
            all,
            "bias_p",
            "h(q, q̇) = C(q, q̇)q̇ + g(q) (N·m) for base parameters β.",
            vec![Beta, Q, Qd],
            Shape::Vector,
            |g| {
                let inertials = base_inertials(g, base);
                let qd = inputs(g, Input::Qd);
                ids(&rnea::inverse_dynamics_with(model, &inertials, g, &trig(g), &qd, &zeros(g), true))
            },
        ),
        traced(
            all,
            "mass_matrix_and_bias_p",
            "M(q) (kg·m²) and h(q, q̇) (N·m) for base parameters β, from one fused evaluation.",
            vec![Beta, Q, Qd],
            Shape::MatrixAndVector,
            |g| {
                let inertials = base_inertials(g, base);
                let t = trig(g);
                let qd = inputs(g, Input::Qd);
                let mut out = flatten(&crba::mass_matrix_with(model, &inertials, g, &t));
                out.extend(ids(&rnea::inverse_dynamics_with(model, &inertials, g, &t, &qd, &zeros(g), true)));
                out
            },
        ),
        traced(
            all,
            "forward_dynamics_p",
            "Forward dynamics q̈ = M(q)⁻¹(τ − h(q, q̇)) (rad/s²) for base parameters β, unrolled LDLᵀ.",
            vec![Beta, Q, Qd, Tau],
            Shape::Vector,
            |g| {
                let inertials = base_inertials(g, base);
                let t = trig(g);
                let qd = inputs(g, Input::Qd);
                let tau = inputs(g, Input::Tau);
                let m = crba::mass_matrix_with(model, &inertials, g, &t);
                let h = rnea::inverse_dynamics_with(model, &inertials, g, &t, &qd, &zeros(g), true);
                let rhs: [Sym<'_>; DOF] = std::array::from_fn(|i| tau[i] - h[i]);
                ids(&solve_spd(g, &m, &rhs))
            },
        ),
    ]
    .into_iter()
    .flatten()
    .collect()
}

/// Traces the selected generated functions of `model`, in emission order.
pub fn trace_all(
    model: &Model,
    method: MassMatrixMethod,
    selection: Selection,
) -> Vec<TracedFunction> {
    use Param::*;
    [
        traced(
            selection,
            "mass_matrix",
            "Joint-space mass matrix M(q) (kg·m², symmetric positive definite), armature included.",
            vec![Q],
            Shape::Matrix,
            |g| flatten(&mass_matrix_sym(model, g, &trig(g), method)),
        ),
        traced(
            selection,
            "gravity",
            "Gravity torque g(q) = ∂V/∂q (N·m).",
            vec![Q],
            Shape::Vector,
            |g| {
                ids(&rnea::inverse_dynamics(
                    model,
                    g,
                    &trig(g),
                    &zeros(g),
                    &zeros(g),
                    true,
                ))
            },
        ),
        traced(
            selection,
            "coriolis",
            "Coriolis and centrifugal torque C(q, q̇)q̇ (N·m).",
            vec![Q, Qd],
            Shape::Vector,
            |g| {
                let qd = inputs(g, Input::Qd);
                ids(&rnea::inverse_dynamics(
                    model,
                    g,
                    &trig(g),
                    &qd,
                    &zeros(g),
                    false,
                ))
            },
        ),
        traced(
            selection,
            "bias",
            "Bias torque h(q, q̇) = C(q, q̇)q̇ + g(q) (N·m).",
            vec![Q, Qd],
            Shape::Vector,
            |g| {
                let qd = inputs(g, Input::Qd);
                ids(&rnea::inverse_dynamics(
                    model,
                    g,
                    &trig(g),
                    &qd,
                    &zeros(g),
                    true,
                ))
            },
        ),
        traced(
            selection,
            "coriolis_matrix",
            "Coriolis matrix C(q, q̇) from Christoffel symbols (N·m·s/rad): \
             C_ij = ½ Σ_k (∂M_ij/∂q_k + ∂M_ik/∂q_j − ∂M_jk/∂q_i) q̇_k, so Ṁ − 2C is skew-symmetric.",
            vec![Q, Qd],
            Shape::Matrix,
            |g| {
                let m = mass_matrix_sym(model, g, &trig(g), method);
                let qd = inputs(g, Input::Qd);
                // dm[k][i][j] = ∂M_ij/∂q_k
                let dm: Vec<[[Sym<'_>; DOF]; DOF]> = (0..DOF)
                    .map(|k| {
                        let mut d = Differentiator::new(g, k);
                        std::array::from_fn(|i| {
                            std::array::from_fn(|j| g.sym(d.derivative(m[i][j].id)))
                        })
                    })
                    .collect();
                let half = Sym::constant(g, 0.5);
                let c: [[Sym<'_>; DOF]; DOF] = std::array::from_fn(|i| {
                    std::array::from_fn(|j| {
                        let mut acc = Sym::constant(g, 0.0);
                        for k in 0..DOF {
                            acc = acc + (dm[k][i][j] + dm[j][i][k] - dm[i][j][k]) * qd[k];
                        }
                        half * acc
                    })
                });
                flatten(&c)
            },
        ),
        traced(
            selection,
            "inverse_dynamics",
            "Inverse dynamics τ = M(q)q̈ + C(q, q̇)q̇ + g(q) (N·m), by recursive Newton–Euler.",
            vec![Q, Qd, Qdd],
            Shape::Vector,
            |g| {
                let qd = inputs(g, Input::Qd);
                let qdd = inputs(g, Input::Qdd);
                ids(&rnea::inverse_dynamics(model, g, &trig(g), &qd, &qdd, true))
            },
        ),
        traced(
            selection,
            "mass_matrix_and_bias",
            "M(q) (kg·m²) and h(q, q̇) = C(q, q̇)q̇ + g(q) (N·m) from one fused evaluation.",
            vec![Q, Qd],
            Shape::MatrixAndVector,
            |g| {
                let t = trig(g);
                let qd = inputs(g, Input::Qd);
                let mut out = flatten(&mass_matrix_sym(model, g, &t, method));
                out.extend(ids(&rnea::inverse_dynamics(
                    model,
                    g,
                    &t,
                    &qd,
                    &zeros(g),
                    true,
                )));
                out
            },
        ),
        traced(
            selection,
            "forward_dynamics",
            "Forward dynamics q̈ = M(q)⁻¹(τ − C(q, q̇)q̇ − g(q)) (rad/s²), with an unrolled LDLᵀ solve.",
            vec![Q, Qd, Tau],
            Shape::Vector,
            |g| {
                let t = trig(g);
                let qd = inputs(g, Input::Qd);
                let tau = inputs(g, Input::Tau);
                let m = mass_matrix_sym(model, g, &t, method);
                let h = rnea::inverse_dynamics(model, g, &t, &qd, &zeros(g), true);
                let rhs: [Sym<'_>; DOF] = std::array::from_fn(|i| tau[i] - h[i]);
                ids(&solve_spd(g, &m, &rhs))
            },
        ),
        traced(
            selection,
            "forward_kinematics",
            "Flange pose in the base frame: orientation ^0R_6 (rows) and position ^0p_6 (m).",
            vec![Q],
            Shape::Pose,
            |g| {
                let (r, p) = kinematics::flange_pose(model, g, &trig(g));
                let mut out: Vec<ExprId> = r.iter().flatten().map(|s| s.id).collect();
                out.extend(p.iter().map(|s| s.id));
                out
            },
        ),
    ]
    .into_iter()
    .flatten()
    .collect()
}
