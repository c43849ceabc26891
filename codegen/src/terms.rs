//! Traces the dynamics terms symbolically: one expression DAG per generated function.
//!
//! * g(q) = τ(q, 0, 0); C(q,q̇)q̇ = τ(q, q̇, 0) without gravity; h = τ(q, q̇, 0);
//! * M(q) by the composite-rigid-body pass or column by column (M e_j = τ(q, 0, e_j) without
//!   gravity), whichever gives fewer operations after dead-code elimination;
//! * the Coriolis matrix from Christoffel symbols of M,
//!   C_ij = ½ Σ_k (∂M_ij/∂q_k + ∂M_ik/∂q_j − ∂M_jk/∂q_i) q̇_k, so that Ṁ − 2C is skew-symmetric;
//! * forward dynamics q̈ = M⁻¹(τ − h) with an unrolled tip-first UDUᵀ solve.

use crate::base_parameters::BaseParameters;
use crate::coefficients::Coefficients;
use crate::crba;
use crate::diff::Differentiator;
use crate::expr::{ExprId, Graph, Input, Node, Sym};
use crate::factor::SharedScaled;
use crate::inertials::Inertials;
use crate::kinematics;
use crate::model::Model;
use crate::regressor::{self, ParameterLayout};
use crate::representative::Representatives;
use crate::rnea::{self, JointTrig, MomentForm, MomentForms};
use crate::robot::DOF;
use crate::scalar::Scalar;
use crate::solve::solve_spd;
use std::rc::Rc;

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
    /// The coefficients k of one family of parametric functions (`&[T; K]`, K the set's
    /// count constant).
    Coefficients(CoefficientSet),
    /// A mass matrix M (`&[[T; 6]; 6]`, kg·m²).
    MassMatrix,
    /// The right-hand side b of M x = b.
    Rhs,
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
            Param::Coefficients(_) => "k",
            Param::MassMatrix => "m",
            Param::Rhs => "b",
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
    /// `[[T; N]; 6]` (6·N outputs, row-major): a regressor, N parameters wide.
    Rows(RowWidth),
    /// `[T; K]`: the coefficients of one family of parametric functions.
    Coefficients(CoefficientSet),
}

/// The width of a regressor's rows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RowWidth {
    /// P, the standard parameters.
    Standard,
    /// B, the base parameters.
    Base,
}

impl RowWidth {
    /// The name of the generated constant that holds the width.
    pub fn constant(self) -> &'static str {
        match self {
            RowWidth::Standard => "STANDARD_PARAMETERS",
            RowWidth::Base => "BASE_PARAMETERS",
        }
    }
}

/// The two families of parametric functions, each with its own coefficients.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CoefficientSet {
    /// `…_p` over `parametric_coefficients(β)`: any β.
    General,
    /// `…_ps` over `sparse_parametric_coefficients(β)`: β that is zero wherever the robot
    /// file's own β is (`SPARSE_BASE_PARAMETERS` false), as perturbations that scale masses
    /// and inertias keep it.
    Sparse,
}

impl CoefficientSet {
    /// The name of the generated constant that holds the number of coefficients.
    pub fn constant(self) -> &'static str {
        match self {
            CoefficientSet::General => "PARAMETRIC_COEFFICIENTS",
            CoefficientSet::Sparse => "SPARSE_PARAMETRIC_COEFFICIENTS",
        }
    }

    /// The generated function that computes the coefficients from β.
    pub fn function(self) -> &'static str {
        match self {
            CoefficientSet::General => "parametric_coefficients",
            CoefficientSet::Sparse => "sparse_parametric_coefficients",
        }
    }

    /// The name of parametric function `index` ([`PARAMETRIC_FUNCTIONS`] order) in this family.
    fn name(self, index: usize) -> &'static str {
        const GENERAL: [&str; 5] = [
            "inverse_dynamics_p",
            "mass_matrix_p",
            "bias_p",
            "mass_matrix_and_bias_p",
            "forward_dynamics_p",
        ];
        const SPARSE: [&str; 5] = [
            "inverse_dynamics_ps",
            "mass_matrix_ps",
            "bias_ps",
            "mass_matrix_and_bias_ps",
            "forward_dynamics_ps",
        ];
        match self {
            CoefficientSet::General => GENERAL[index],
            CoefficientSet::Sparse => SPARSE[index],
        }
    }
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
    inertials: &Inertials<Sym<'g>>,
    graph: &'g Graph,
    trig: &JointTrig<Sym<'g>>,
    method: MassMatrixMethod,
    form: MomentForms,
) -> [[Sym<'g>; DOF]; DOF] {
    match method {
        MassMatrixMethod::CompositeRigidBody => {
            crba::mass_matrix_with(model, inertials, graph, trig)
        }
        MassMatrixMethod::Columns => {
            let zero = zeros(graph);
            let mut m = [[Sym::constant(graph, 0.0); DOF]; DOF];
            for j in 0..DOF {
                let mut unit = zero;
                unit[j] = Sym::constant(graph, 1.0);
                let column = rnea::inverse_dynamics_with(
                    model, inertials, graph, trig, &zero, &unit, false, form,
                );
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
    build: impl for<'g> Fn(&'g Graph, MomentForms) -> Vec<ExprId>,
) -> Option<TracedFunction> {
    traced_in(selection, name, doc, params, shape, None, None, build)
}

/// [`traced`] with the link-moment forms given (`Some`) or chosen for `build` (`None`): each
/// link's moment written through U, then per link the other way where that is shorter as
/// emitted (one pass, links in order). With `coefficients`, the trace is parametric (its
/// graphs record the β-dependent numbers there, see [`crate::coefficients`]).
#[allow(clippy::too_many_arguments)]
fn traced_in(
    selection: Selection,
    name: &'static str,
    doc: &'static str,
    params: Vec<Param>,
    shape: Shape,
    forms: Option<MomentForms>,
    coefficients: Option<&Rc<Coefficients>>,
    build: impl for<'g> Fn(&'g Graph, MomentForms) -> Vec<ExprId>,
) -> Option<TracedFunction> {
    if selection == Selection::WithMassMatrix && !USES_MASS_MATRIX.contains(&name) {
        return None;
    }
    let (_, graph, outputs) = refactored(match forms {
        Some(forms) => trace_in_form(&build, forms, coefficients),
        None => shortest_forms(&build, coefficients).1,
    });
    Some(TracedFunction {
        name,
        doc,
        params,
        shape,
        graph,
        outputs,
    })
}

/// The per-link moment forms that make `build` shortest as emitted (module docs of
/// [`traced_in`]), with that trace.
#[allow(clippy::type_complexity)]
fn shortest_forms(
    build: &impl for<'g> Fn(&'g Graph, MomentForms) -> Vec<ExprId>,
    coefficients: Option<&Rc<Coefficients>>,
) -> (MomentForms, (Option<usize>, Graph, Vec<ExprId>)) {
    let mut forms = MomentForms::default();
    let (fewest, mut graph, mut outputs) = trace_in_form(build, forms, coefficients);
    if let Some(mut best) = fewest {
        for link in 0..DOF {
            let mut trial = forms;
            trial.0[link] = MomentForm::Separate;
            if let (Some(total), other_graph, other_outputs) =
                trace_in_form(build, trial, coefficients)
                && total < best
            {
                (best, forms, graph, outputs) = (total, trial, other_graph, other_outputs);
            }
        }
        return (forms, (Some(best), graph, outputs));
    }
    (forms, (fewest, graph, outputs))
}

/// Traces `build` with the link moments in `forms` and factors it, shared constant multiples
/// dissolved ([`SharedScaled::Dissolved`]): the operation count as emitted and the graph, or no
/// count and the graph as traced if it overflowed (generation reports it).
fn trace_in_form(
    build: &impl for<'g> Fn(&'g Graph, MomentForms) -> Vec<ExprId>,
    forms: MomentForms,
    coefficients: Option<&Rc<Coefficients>>,
) -> (Option<usize>, Graph, Vec<ExprId>) {
    let traced = match coefficients {
        Some(c) => Graph::with_coefficients(Rc::clone(c)),
        None => Graph::new(),
    };
    let outputs = build(&traced, forms);
    if traced.overflow().is_some() {
        return (None, traced, outputs);
    }
    factored(&traced, &outputs, SharedScaled::Dissolved)
}

/// `outputs` of `graph` factored ([`crate::factor::factor_sums`]), with their operation count
/// as emitted.
fn factored(
    graph: &Graph,
    outputs: &[ExprId],
    shared: SharedScaled,
) -> (Option<usize>, Graph, Vec<ExprId>) {
    let (graph, outputs) = crate::factor::factor_sums(graph, outputs, shared);
    let total = crate::emit::operation_counts(&graph, &outputs).total();
    (Some(total), graph, outputs)
}

/// Most rounds of [`refactored`].
const REFACTORING_ROUNDS: usize = 3;

/// Factors a factored function again, shared multiples kept, then dissolved, keeping each pass
/// that makes it shorter as emitted (at most [`REFACTORING_ROUNDS`] rounds; a pass whose
/// constants overflowed is never kept):
/// nodes that were shared in the trace but are used once after factoring (or became constant
/// multiples) dissolve into their users now, so like terms the first pass could not see meet.
/// Only the final trace of each function gets this (the searches compare single passes, for
/// time).
#[allow(clippy::type_complexity)]
fn refactored(
    mut best: (Option<usize>, Graph, Vec<ExprId>),
) -> (Option<usize>, Graph, Vec<ExprId>) {
    if best.0.is_none() {
        return best;
    }
    for _ in 0..REFACTORING_ROUNDS {
        let mut improved = false;
        for shared in [SharedScaled::Kept, SharedScaled::Dissolved] {
            let candidate = factored(&best.1, &best.2, shared);
            if candidate.1.overflow().is_none() && candidate.0 < best.0 {
                best = candidate;
                improved = true;
            }
        }
        if !improved {
            break;
        }
    }
    best
}

/// The inertials over the base parameters at the point β* of `graph`'s coefficients:
/// standard parameter `independent[b]` is the number β*_b (recorded as β_b), every other
/// standard parameter is zero (its effect is carried by the β it is grouped into), so
/// Newton–Euler over them gives τ = Y_b(q, q̇, q̈)·β* with every β-dependent number recorded
/// (the parametric functions).
fn base_inertials<'g>(graph: &'g Graph, base: &BaseParameters) -> Inertials<Sym<'g>> {
    let coefficients = graph
        .coefficients()
        .expect("the parametric functions are traced with coefficients");
    let mut pi = vec![Sym::constant(graph, 0.0); base.layout.len()];
    for (b, &k) in base.independent.iter().enumerate() {
        pi[k] = Sym::constant(graph, coefficients.point(b));
    }
    Inertials::from_standard(graph, &pi)
}

/// The inertials of the standard parameters `pi`, folded in as constants (the fixed functions).
fn constant_inertials<'g>(graph: &'g Graph, pi: &[f64]) -> Inertials<Sym<'g>> {
    let pi: Vec<Sym<'g>> = pi.iter().map(|&v| Sym::constant(graph, v)).collect();
    Inertials::from_standard(graph, &pi)
}

/// The standard parameters of the nominal base parameters (folded, see
/// [`folded_base_parameters`]) in their own slots and zero elsewhere: Newton–Euler over them
/// drops every product with a parameter that grouping made zero.
fn grouped_standard_parameters(model: &Model, base: &BaseParameters) -> Vec<f64> {
    let mut pi = vec![0.0; base.layout.len()];
    for (b, &k) in folded_base_parameters(model, base)
        .iter()
        .zip(&base.independent)
    {
        pi[k] = *b;
    }
    pi
}

/// Which torque a Newton–Euler pass with gravity computes.
#[derive(Clone, Copy)]
enum Torque {
    /// g(q): q̇ = q̈ = 0 (the outputs of `gravity`).
    Gravity,
    /// h(q, q̇): q̈ = 0 (the outputs of `bias`).
    Bias,
    /// τ(q, q̇, q̈) (the outputs of `inverse_dynamics`).
    InverseDynamics,
}

/// `torque` by Newton–Euler over `inertials`, gravity included.
fn newton_euler_outputs(
    model: &Model,
    g: &Graph,
    inertials: &Inertials<Sym<'_>>,
    forms: MomentForms,
    torque: Torque,
) -> Vec<ExprId> {
    let (qd, qdd) = match torque {
        Torque::Gravity => (zeros(g), zeros(g)),
        Torque::Bias => (inputs(g, Input::Qd), zeros(g)),
        Torque::InverseDynamics => (inputs(g, Input::Qd), inputs(g, Input::Qdd)),
    };
    ids(&rnea::inverse_dynamics_with(
        model,
        inertials,
        g,
        &trig(g),
        &qd,
        &qdd,
        true,
        forms,
    ))
}

/// The standard parameters each part of the fixed functions folds in: per part, the
/// representative of the robot's parameters that makes it shortest ([`crate::representative`]),
/// starting from the base parameters' own zeros.
#[derive(Clone, Debug)]
pub struct FixedParameters {
    /// For M(q) by the composite-rigid-body algorithm (every function that forms M so).
    mass_matrix_composite: Vec<f64>,
    /// For M(q) by columns.
    mass_matrix_columns: Vec<f64>,
    /// For g(q).
    gravity: Vec<f64>,
    /// For C(q, q̇)q̇ and h(q, q̇) (also the h of the fused functions).
    bias: Vec<f64>,
    /// For τ(q, q̇, q̈).
    inverse_dynamics: Vec<f64>,
}

impl FixedParameters {
    /// Searches the parts that `methods` and `selection` need (the others keep the start).
    pub fn search(
        model: &Model,
        base: &BaseParameters,
        methods: &[MassMatrixMethod],
        selection: Selection,
    ) -> FixedParameters {
        let start = grouped_standard_parameters(model, base);
        let reps = Representatives::new(model, base);
        let shortest =
            |build: &dyn for<'g> Fn(&'g Graph, &Inertials<Sym<'g>>) -> Vec<ExprId>| match &reps {
                None => start.clone(),
                Some(reps) => reps.shortest(start.clone(), |pi| {
                    let (total, _, _) = trace_in_form(
                        &|g, _form| build(g, &constant_inertials(g, pi)),
                        MomentForms::default(),
                        None,
                    );
                    total.unwrap_or(usize::MAX)
                }),
            };
        let form = MomentForms::default();
        let mass = |method: MassMatrixMethod| {
            if methods.contains(&method) {
                shortest(&|g, inertials| {
                    flatten(&mass_matrix_sym(
                        model,
                        inertials,
                        g,
                        &trig(g),
                        method,
                        form,
                    ))
                })
            } else {
                start.clone()
            }
        };
        let mass_matrix_composite = mass(MassMatrixMethod::CompositeRigidBody);
        let mass_matrix_columns = mass(MassMatrixMethod::Columns);
        let bias =
            shortest(&|g, inertials| newton_euler_outputs(model, g, inertials, form, Torque::Bias));
        let (gravity, inverse_dynamics) = if selection == Selection::All {
            (
                shortest(&|g, inertials| {
                    newton_euler_outputs(model, g, inertials, form, Torque::Gravity)
                }),
                shortest(&|g, inertials| {
                    newton_euler_outputs(model, g, inertials, form, Torque::InverseDynamics)
                }),
            )
        } else {
            (start.clone(), start)
        };
        FixedParameters {
            mass_matrix_composite,
            mass_matrix_columns,
            gravity,
            bias,
            inverse_dynamics,
        }
    }

    fn mass_matrix(&self, method: MassMatrixMethod) -> &[f64] {
        match method {
            MassMatrixMethod::CompositeRigidBody => &self.mass_matrix_composite,
            MassMatrixMethod::Columns => &self.mass_matrix_columns,
        }
    }
}

/// |β_b| at or below this many ulps of the size of its own sum (|π_i| + Σ|K·π_d|) is the
/// rounding of a combination that is exactly zero (Ixx − Iyy of a symmetric link, say) and is
/// folded as 0.
pub const FOLDED_ZERO_ULPS: f64 = 64.0;

/// The nominal base parameters as the fixed functions fold them in (rounding-level values
/// snapped to 0, see [`FOLDED_ZERO_ULPS`]).
pub fn folded_base_parameters(model: &Model, base: &BaseParameters) -> Vec<f64> {
    let pi = crate::regressor::standard_parameters(model);
    let beta = base.nominal(model);
    beta.iter()
        .zip(base.independent.iter().zip(&base.grouping))
        .map(|(&b, (&i, group))| {
            let size = group
                .iter()
                .fold(pi[i].abs(), |acc, &(d, k)| acc + (k * pi[d]).abs());
            if b.abs() <= FOLDED_ZERO_ULPS * f64::EPSILON * size {
                0.0
            } else {
                b
            }
        })
        .collect()
}

/// One lower-triangle entry of a mass matrix as `solve_mass_matrix` reads it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum MassMatrixEntry {
    /// The same number at every q: folded in.
    Constant(f64),
    /// Read from the argument at row-major index `6·i + j`; entries that are one expression share
    /// the index of the first of them.
    Read(u8),
}

/// The structure of the M that `function` returns first (its first 36 outputs, row-major):
/// which lower-triangle entries are constants and which are one node, as emitted.
pub fn mass_matrix_structure(function: &TracedFunction) -> [[MassMatrixEntry; DOF]; DOF] {
    let mut first_read: std::collections::HashMap<ExprId, u8> = std::collections::HashMap::new();
    let mut entries = [[MassMatrixEntry::Read(0); DOF]; DOF];
    for i in 0..DOF {
        for j in 0..=i {
            let id = function.outputs[DOF * i + j];
            entries[i][j] = match function.graph.constant_value(id) {
                Some(value) => MassMatrixEntry::Constant(value),
                None => MassMatrixEntry::Read(*first_read.entry(id).or_insert((DOF * i + j) as u8)),
            };
            entries[j][i] = entries[i][j];
        }
    }
    entries
}

/// Whether [`trace_mass_matrix_solve`] folds M's structural entries.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Folding {
    /// Constants folded in, repeated entries read once.
    Structural,
    /// Every lower-triangle entry read (the plain solve).
    None,
}

/// Traces `solve_mass_matrix`: x = M⁻¹b by [`solve_spd`] for an M of the given `structure` (that
/// of the generated `mass_matrix_and_bias`: the plant's first Runge–Kutta stage solves with the
/// controller's M̂ when the two are one model).
///
/// With [`Folding::Structural`] the entries the robot's structure fixes at every q are folded in
/// (the tip's M₆₆; on the UR5 also M₅₅ and M₅₆ = 0) and entries that are one expression (the
/// UR5's M₂₆ = M₃₆ = M₄₆) are read once, so the solve is only for matrices of that structure.
/// The trace is not factored; whether the graph's rewrites of it keep the bits of `solve_spd`
/// (commuted operands, products with 0 and 1 and folded constants do; re-associated constant
/// products do not) is checked by the generator, which falls back to [`Folding::None`].
pub fn trace_mass_matrix_solve(
    structure: &[[MassMatrixEntry; DOF]; DOF],
    folding: Folding,
) -> TracedFunction {
    let graph = Graph::new();
    let zero = Sym::constant(&graph, 0.0);
    let mut m = [[zero; DOF]; DOF];
    for i in 0..DOF {
        for j in 0..=i {
            let read = |k: u8| graph.sym(graph.var(Input::MassMatrix(k)));
            m[i][j] = match (folding, structure[i][j]) {
                (Folding::Structural, MassMatrixEntry::Constant(value)) => {
                    Sym::constant(&graph, value)
                }
                (Folding::Structural, MassMatrixEntry::Read(k)) => read(k),
                (Folding::None, _) => read((DOF * i + j) as u8),
            };
            m[j][i] = m[i][j];
        }
    }
    let b = inputs(&graph, Input::Rhs);
    let outputs = ids(&solve_spd(&graph, &m, &b));
    TracedFunction {
        name: "solve_mass_matrix",
        doc: match folding {
            Folding::Structural => {
                "x = M⁻¹b for M this robot's mass matrix as `mass_matrix_and_bias` returns it \
                 (kg·m²; the lower triangle is read), e.g. q̈ = M⁻¹(τ − h) in rad/s² for \
                 b = τ − h in N·m: the tip-first UDUᵀ solve with the entries the robot's \
                 structure fixes folded in, bit for bit the solve that reads them all (finite \
                 values, up to the sign of a zero; checked when generated). Not for any other \
                 matrix."
            }
            Folding::None => {
                "x = M⁻¹b for a symmetric positive definite M (kg·m²; the lower triangle is \
                 read), e.g. q̈ = M⁻¹(τ − h) in rad/s² for b = τ − h in N·m: the tip-first \
                 UDUᵀ solve (for this robot, folding M's structural entries would change its \
                 rounding, so none is folded)."
            }
        },
        params: vec![Param::MassMatrix, Param::Rhs],
        shape: Shape::Vector,
        graph,
        outputs,
    }
}

/// Doc comments of the parametric functions, in [`CoefficientSet::name`] order.
const PARAMETRIC_DOCS: [&str; 5] = [
    "Inverse dynamics τ = Y_b(q, q̇, q̈)·β (N·m), by recursive Newton–Euler, for the coefficients \
     k of base parameters β (`parametric_coefficients(β)` for `…_p`, \
     `sparse_parametric_coefficients(β)` for `…_ps`).",
    "Mass matrix M(q) (kg·m²), composite rigid body, for the coefficients k of base parameters β \
     (`parametric_coefficients(β)` for `…_p`, `sparse_parametric_coefficients(β)` for `…_ps`).",
    "h(q, q̇) = C(q, q̇)q̇ + g(q) (N·m) for the coefficients k of base parameters β \
     (`parametric_coefficients(β)` for `…_p`, `sparse_parametric_coefficients(β)` for `…_ps`).",
    "M(q) (kg·m²) and h(q, q̇) (N·m) from one fused evaluation, for the coefficients k of base \
     parameters β (`parametric_coefficients(β)` for `…_p`, `sparse_parametric_coefficients(β)` \
     for `…_ps`).",
    "Forward dynamics q̈ = M(q)⁻¹(τ − h(q, q̇)) (rad/s²), unrolled tip-first UDUᵀ solve, for the \
     coefficients k of base parameters β (`parametric_coefficients(β)` for `…_p`, \
     `sparse_parametric_coefficients(β)` for `…_ps`).",
];

/// The parametric functions of `set` as traced at one generic point β* (the point of
/// `coefficients`), before their β-dependent numbers become coefficient inputs.
fn trace_parametric_at(
    model: &Model,
    base: &BaseParameters,
    set: CoefficientSet,
    coefficients: &Rc<Coefficients>,
) -> Vec<TracedFunction> {
    use Param::{Q, Qd, Qdd, Tau};
    let k = Param::Coefficients(set);
    let c = Some(coefficients);
    let traced = |index: usize,
                  params,
                  shape,
                  build: &dyn for<'g> Fn(&'g Graph, MomentForms) -> Vec<ExprId>| {
        let (name, doc) = (set.name(index), PARAMETRIC_DOCS[index]);
        traced_in(Selection::All, name, doc, params, shape, None, c, build)
    };
    // the functions that contain M(q): both expansions, the shorter kept (as the fixed ones)
    let either =
        |index: usize,
         params: Vec<Param>,
         shape,
         build: &dyn for<'g> Fn(&'g Graph, MomentForms, MassMatrixMethod) -> Vec<ExprId>| {
            let mut best: Option<TracedFunction> = None;
            for method in [
                MassMatrixMethod::CompositeRigidBody,
                MassMatrixMethod::Columns,
            ] {
                let candidate = traced(index, params.clone(), shape, &|g, form| {
                    build(g, form, method)
                });
                let cost = |f: &TracedFunction| {
                    crate::emit::operation_counts(&f.graph, &f.outputs).total()
                };
                best = match (best, candidate) {
                    (Some(b), Some(c)) if cost(&c) < cost(&b) => Some(c),
                    (Some(b), _) => Some(b),
                    (None, c) => c,
                };
            }
            best
        };
    fn mass<'g>(
        model: &Model,
        g: &'g Graph,
        inertials: &Inertials<Sym<'g>>,
        form: MomentForms,
        method: MassMatrixMethod,
    ) -> [[Sym<'g>; DOF]; DOF] {
        mass_matrix_sym(model, inertials, g, &trig(g), method, form)
    }
    [
        traced(0, vec![k, Q, Qd, Qdd], Shape::Vector, &|g, form| {
            newton_euler_outputs(
                model,
                g,
                &base_inertials(g, base),
                form,
                Torque::InverseDynamics,
            )
        }),
        either(1, vec![k, Q], Shape::Matrix, &|g, form, method| {
            flatten(&mass(model, g, &base_inertials(g, base), form, method))
        }),
        traced(2, vec![k, Q, Qd], Shape::Vector, &|g, form| {
            newton_euler_outputs(model, g, &base_inertials(g, base), form, Torque::Bias)
        }),
        either(
            3,
            vec![k, Q, Qd],
            Shape::MatrixAndVector,
            &|g, form, method| {
                let inertials = base_inertials(g, base);
                let mut out = flatten(&mass(model, g, &inertials, form, method));
                out.extend(newton_euler_outputs(
                    model,
                    g,
                    &inertials,
                    form,
                    Torque::Bias,
                ));
                out
            },
        ),
        either(4, vec![k, Q, Qd, Tau], Shape::Vector, &|g, form, method| {
            let inertials = base_inertials(g, base);
            let tau = inputs(g, Input::Tau);
            let m = mass(model, g, &inertials, form, method);
            let h = newton_euler_outputs(model, g, &inertials, form, Torque::Bias);
            let rhs: [Sym<'_>; DOF] = std::array::from_fn(|i| tau[i] - g.sym(h[i]));
            ids(&solve_spd(g, &m, &rhs))
        }),
    ]
    .into_iter()
    .flatten()
    .collect()
}

/// Seeds of the generic points tried by [`trace_parametric`], in order.
const PARAMETRIC_POINT_SEEDS: [u64; 4] = [1, 2, 3, 4];

/// Which base parameters the sparse parametric functions take as non-zero: those the robot
/// file's own β has non-zero (as folded into the fixed functions, [`folded_base_parameters`]).
pub fn sparse_support(model: &Model, base: &BaseParameters) -> Vec<bool> {
    folded_base_parameters(model, base)
        .iter()
        .map(|&b| b != 0.0)
        .collect()
}

/// A generic point β*: β*_b = 0.3 + 1.4·u_b with u_b pseudo-random in [0, 1) (`seed`), except
/// that a β the robot file has zero is 0 for [`CoefficientSet::Sparse`]. The magnitudes do not
/// copy the nominal ones: a tiny nominal β (the UR5 paper set has 1e-25) added to an O(1)
/// coefficient would vanish in f64, and its β-dependence with it. So no number of the trace
/// equals another, 0 or ±1, or absorbs another, by accident.
fn generic_point(model: &Model, base: &BaseParameters, set: CoefficientSet, seed: u64) -> Vec<f64> {
    let mut state = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ 0xD1B5_4A32_D192_ED03;
    let mut next = move || {
        state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    sparse_support(model, base)
        .into_iter()
        .map(|kept| {
            let value = 0.3 + 1.4 * next();
            match (kept, set) {
                (false, CoefficientSet::Sparse) => 0.0,
                _ => value,
            }
        })
        .collect()
}

/// Why [`trace_parametric`] failed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ParametricTraceError {
    /// Every generic point tried was degenerate (a number that depends on β equalled another,
    /// 0 or ±1 there).
    Degenerate,
    /// Constant folding in `function` produced the non-finite `value`.
    Overflow {
        /// The parametric function.
        function: &'static str,
        /// The non-finite value.
        value: f64,
    },
}

/// Traces one family of parametric functions: `parametric_coefficients(β) -> k` (or the
/// sparse one: the numbers of the functions that depend on β, computed once per β) first,
/// then the functions over k, which have the arithmetic of the fixed functions at a generic
/// point (see [`crate::coefficients`]). Only coefficients some function reads are kept.
///
/// # Errors
/// [`ParametricTraceError`]: every generic point tried was degenerate, or folding overflowed.
pub fn trace_parametric(
    model: &Model,
    base: &BaseParameters,
    set: CoefficientSet,
) -> Result<Vec<TracedFunction>, ParametricTraceError> {
    for &seed in &PARAMETRIC_POINT_SEEDS {
        let point = generic_point(model, base, set, seed);
        let coefficients = Rc::new(Coefficients::new(point));
        let functions = trace_parametric_at(model, base, set, &coefficients);
        if let Some((function, value)) = functions
            .iter()
            .find_map(|f| f.graph.overflow().map(|v| (f.name, v)))
        {
            return Err(ParametricTraceError::Overflow { function, value });
        }
        let mut slots = CoefficientSlots::default();
        let functions: Vec<TracedFunction> = functions
            .into_iter()
            .map(|f| with_coefficient_inputs(f, &coefficients, &mut slots))
            .collect();
        // after the rewrite, which records the negated coefficients it uses too
        let probe = generic_point(model, base, set, seed + 1000);
        if !conflicts_vanish(&coefficients, &probe) {
            continue;
        }
        let (functions, read) = only_read_coefficients(functions, &slots.expressions);
        let (graph, outputs) =
            crate::factor::factor_sums(coefficients.graph(), &read, SharedScaled::Kept);
        let mut all = vec![TracedFunction {
            name: set.function(),
            doc: "The coefficients k of one family of parametric functions for base parameters β \
                  (`BASE_PARAMETERS` long): the numbers of those functions that depend on β, to \
                  compute once per β (`parametric_coefficients` for the `…_p` functions, any β; \
                  `sparse_parametric_coefficients` for the `…_ps` functions, β zero where \
                  `SPARSE_BASE_PARAMETERS` is false).",
            params: vec![Param::Beta],
            shape: Shape::Coefficients(set),
            graph,
            outputs,
        }];
        all.extend(functions);
        return Ok(all);
    }
    Err(ParametricTraceError::Degenerate)
}

/// `functions` with their coefficient inputs renumbered so that only those some output reaches
/// remain, and the expressions of those, in the new order.
fn only_read_coefficients(
    functions: Vec<TracedFunction>,
    expressions: &[ExprId],
) -> (Vec<TracedFunction>, Vec<ExprId>) {
    let mut read = vec![false; expressions.len()];
    for f in &functions {
        let nodes = f.graph.nodes();
        for (i, reached) in crate::emit::reachable(&nodes, &f.outputs)
            .into_iter()
            .enumerate()
        {
            if let (true, Node::Var(Input::Coefficient(k))) = (reached, nodes[i]) {
                read[k as usize] = true;
            }
        }
    }
    let mut renumbered = vec![None; expressions.len()];
    let mut kept = Vec::new();
    for (k, &r) in read.iter().enumerate() {
        if r {
            renumbered[k] = Some(u16::try_from(kept.len()).expect("fewer than 65536 coefficients"));
            kept.push(expressions[k]);
        }
    }
    let functions = functions
        .into_iter()
        .map(|f| {
            rebuilt_verbatim(f, |graph, node, _| match node {
                Node::Var(Input::Coefficient(k)) => Some(match renumbered[k as usize] {
                    Some(k) => graph.var(Input::Coefficient(k)),
                    // unread: a placeholder no output reaches
                    None => graph.constant(0.0),
                }),
                _ => None,
            })
        })
        .collect();
    (functions, kept)
}

/// Whether every pair of expressions recorded under one number (see
/// [`Coefficients::conflicts`]) agrees at the second point `probe` (to 1e-9 relative, or
/// 1e-12·max |β| absolute).
fn conflicts_vanish(coefficients: &Coefficients, probe: &[f64]) -> bool {
    let conflicts = coefficients.conflicts();
    if conflicts.is_empty() {
        return true;
    }
    let values = coefficients.graph().evaluate(|input| match input {
        Input::Beta(b) => probe[b as usize],
        _ => f64::NAN,
    });
    // rounding residues of combinations that are exactly zero (|x| ~ ε·|β|) differ at random
    let floor = 1e-12 * probe.iter().fold(0.0f64, |m, b| m.max(b.abs()));
    conflicts.iter().all(|&(a, b)| {
        let (x, y) = (values[a.0 as usize], values[b.0 as usize]);
        (x - y).abs() <= 1e-9 * x.abs().max(y.abs()) + floor
    })
}

/// The coefficient inputs of the parametric functions: their expressions over β, in slot
/// order, and the slot of each.
#[derive(Default)]
struct CoefficientSlots {
    expressions: Vec<ExprId>,
    slot: std::collections::HashMap<ExprId, u16>,
}

impl CoefficientSlots {
    fn of(&mut self, expression: ExprId) -> u16 {
        let next = self.expressions.len();
        *self.slot.entry(expression).or_insert_with(|| {
            self.expressions.push(expression);
            u16::try_from(next).expect("fewer than 65536 coefficients")
        })
    }
}

/// `f` with each β-dependent number an input k_i (`Input::Coefficient`); a negated unshared
/// product of one, −(k·y), becomes (−k)·y, as the emitter writes a negated constant multiple.
fn with_coefficient_inputs(
    f: TracedFunction,
    coefficients: &Coefficients,
    slots: &mut CoefficientSlots,
) -> TracedFunction {
    let nodes = f.graph.nodes();
    let reached = crate::emit::reachable(&nodes, &f.outputs);
    let mut uses = vec![0u32; nodes.len()];
    for o in &f.outputs {
        uses[o.0 as usize] += 1;
    }
    for (node, _) in nodes.iter().zip(&reached).filter(|(_, r)| **r) {
        for c in crate::emit::children(node) {
            uses[c.0 as usize] += 1;
        }
    }
    let numbers = crate::coefficients::Numbers(Some(coefficients));
    let mut input = |graph: &Graph, value: f64| -> Option<ExprId> {
        coefficients
            .expression(value)
            .map(|e| graph.var(Input::Coefficient(slots.of(e))))
    };
    let scaled = |a: ExprId| match nodes[a.0 as usize] {
        Node::Mul(x, y) if uses[a.0 as usize] == 1 => {
            match (nodes[x.0 as usize], nodes[y.0 as usize]) {
                (Node::Const(bits), _) => Some((f64::from_bits(bits), y)),
                (_, Node::Const(bits)) => Some((f64::from_bits(bits), x)),
                _ => None,
            }
        }
        _ => None,
    };
    rebuilt_verbatim(f, |graph, node, map| match node {
        Node::Const(bits) => input(graph, f64::from_bits(bits)),
        Node::Neg(a) => match scaled(a) {
            Some((k, y)) if coefficients.expression(k).is_some() => {
                let negated = numbers.neg(k);
                let k = input(graph, negated).expect("−k of a coefficient is one");
                Some(graph.add_verbatim(Node::Mul(k, map[y.0 as usize])))
            }
            _ => None,
        },
        _ => None,
    })
}

/// `f` rebuilt node by node into a new graph without canonicalising (so a factored structure
/// stays as it is): `special(graph, node, map)` builds a node its own way (`Some`, `map` giving
/// the new ids of the nodes before it); every other node is copied with its operands mapped.
fn rebuilt_verbatim(
    f: TracedFunction,
    mut special: impl FnMut(&Graph, Node, &[ExprId]) -> Option<ExprId>,
) -> TracedFunction {
    let graph = Graph::new();
    let mut map: Vec<ExprId> = Vec::with_capacity(f.graph.len());
    for node in f.graph.nodes() {
        let built = match special(&graph, node, &map) {
            Some(id) => id,
            None => {
                let m = |id: ExprId| map[id.0 as usize];
                match node {
                    Node::Const(bits) => graph.constant(f64::from_bits(bits)),
                    Node::Var(v) => graph.var(v),
                    Node::Neg(a) => graph.add_verbatim(Node::Neg(m(a))),
                    Node::Add(a, b) => graph.add_verbatim(Node::Add(m(a), m(b))),
                    Node::Mul(a, b) => graph.add_verbatim(Node::Mul(m(a), m(b))),
                    Node::Recip(a) => graph.add_verbatim(Node::Recip(m(a))),
                }
            }
        };
        map.push(built);
    }
    let outputs = f.outputs.iter().map(|o| map[o.0 as usize]).collect();
    TracedFunction {
        graph,
        outputs,
        ..f
    }
}

/// The P columns of the regressor as traced expressions: the link columns by Newton–Euler,
/// then per joint (when the layout has drive terms) q̈_i, q̇_i and tanh(q̇_i/v_s) on row i.
fn regressor_columns<'g>(model: &Model, g: &'g Graph, form: MomentForms) -> Vec<[Sym<'g>; DOF]> {
    let qd = inputs(g, Input::Qd);
    let qdd = inputs(g, Input::Qdd);
    let mut columns = regressor::link_regressor_columns(model, g, &trig(g), &qd, &qdd, form);
    if ParameterLayout::of(model).drive {
        let zero = Sym::constant(g, 0.0);
        for i in 0..DOF {
            let on_row = |v: Sym<'g>| {
                let mut c = [zero; DOF];
                c[i] = v;
                c
            };
            columns.push(on_row(qdd[i]));
            columns.push(on_row(qd[i]));
            columns.push(on_row(g.sym(g.var(Input::CoulombTanh(i as u8)))));
        }
    }
    columns
}

/// Row-major outputs of the regressor restricted to `columns` (Y[i][k] at i·N + k).
fn rows_of(columns: &[[Sym<'_>; DOF]], keep: &[usize]) -> Vec<ExprId> {
    (0..DOF)
        .flat_map(|i| keep.iter().map(move |&k| columns[k][i].id))
        .collect()
}

/// Traces `regressor` (Y, P columns) and `base_regressor` (Y_b, the B independent columns).
pub fn trace_regressors(model: &Model, base: &BaseParameters) -> Vec<TracedFunction> {
    use Param::*;
    let all = Selection::All;
    let p = base.layout.len();
    // one choice of moment forms for both, so every base column is a column of Y bit for bit
    let (forms, _) = shortest_forms(
        &|g, form| {
            rows_of(
                &regressor_columns(model, g, form),
                &(0..p).collect::<Vec<_>>(),
            )
        },
        None,
    );
    [
        traced_in(
            all,
            "regressor",
            "Regressor Y(q, q̇, q̈) (N·m per unit parameter): τ + τ_friction = Y·π for the standard \
             parameters π (`STANDARD_PARAMETER_NAMES`); structurally zero entries are the literal 0.",
            vec![Q, Qd, Qdd],
            Shape::Rows(RowWidth::Standard),
            Some(forms),
            None,
            |g, form| rows_of(&regressor_columns(model, g, form), &(0..p).collect::<Vec<_>>()),
        ),
        traced_in(
            all,
            "base_regressor",
            "Base regressor Y_b(q, q̇, q̈) (N·m per unit parameter): τ + τ_friction = Y_b·β for the \
             base parameters β = `base_parameters(π)`; the columns of Y named by `BASE_PARAMETER_NAMES`.",
            vec![Q, Qd, Qdd],
            Shape::Rows(RowWidth::Base),
            Some(forms),
            None,
            |g, form| rows_of(&regressor_columns(model, g, form), &base.independent),
        ),
    ]
    .into_iter()
    .flatten()
    .collect()
}

/// Traces the selected generated functions of `model`, in emission order.
///
/// The inertial parameters enter as constants: per part (M, g, h, τ) the representative of the
/// robot's parameters (nominal base parameters of `base` moved along the regressor's null
/// vectors) that makes that part shortest, see [`FixedParameters`].
pub fn trace_all(
    model: &Model,
    base: &BaseParameters,
    method: MassMatrixMethod,
    selection: Selection,
) -> Vec<TracedFunction> {
    let fixed = FixedParameters::search(model, base, &[method], selection);
    trace_all_with(model, &fixed, method, selection)
}

/// [`trace_all`] with the fixed parameters already searched (for every method it is called with).
pub fn trace_all_with(
    model: &Model,
    fixed: &FixedParameters,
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
            |g, form| flatten(&mass_matrix_sym(model, &constant_inertials(g, fixed.mass_matrix(method)), g, &trig(g), method, form)),
        ),
        traced(
            selection,
            "gravity",
            "Gravity torque g(q) = ∂V/∂q (N·m).",
            vec![Q],
            Shape::Vector,
            |g, form| newton_euler_outputs(model, g, &constant_inertials(g, &fixed.gravity), form, Torque::Gravity),
        ),
        traced(
            selection,
            "coriolis",
            "Coriolis and centrifugal torque C(q, q̇)q̇ (N·m).",
            vec![Q, Qd],
            Shape::Vector,
            |g, form| {
                let qd = inputs(g, Input::Qd);
                ids(&rnea::inverse_dynamics_with(model, &constant_inertials(g, &fixed.bias), g,
                    &trig(g),
                    &qd,
                    &zeros(g),
                    false,
                    form,
                ))
            },
        ),
        traced(
            selection,
            "bias",
            "Bias torque h(q, q̇) = C(q, q̇)q̇ + g(q) (N·m).",
            vec![Q, Qd],
            Shape::Vector,
            |g, form| newton_euler_outputs(model, g, &constant_inertials(g, &fixed.bias), form, Torque::Bias),
        ),
        traced(
            selection,
            "coriolis_matrix",
            "Coriolis matrix C(q, q̇) from Christoffel symbols (N·m·s/rad): \
             C_ij = ½ Σ_k (∂M_ij/∂q_k + ∂M_ik/∂q_j − ∂M_jk/∂q_i) q̇_k, so Ṁ − 2C is skew-symmetric.",
            vec![Q, Qd],
            Shape::Matrix,
            |g, form| {
                let m = mass_matrix_sym(model, &constant_inertials(g, fixed.mass_matrix(method)), g, &trig(g), method, form);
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
            |g, form| {
                newton_euler_outputs(model, g, &constant_inertials(g, &fixed.inverse_dynamics), form, Torque::InverseDynamics)
            },
        ),
        traced(
            selection,
            "mass_matrix_and_bias",
            "M(q) (kg·m²) and h(q, q̇) = C(q, q̇)q̇ + g(q) (N·m) from one fused evaluation.",
            vec![Q, Qd],
            Shape::MatrixAndVector,
            |g, form| {
                let t = trig(g);
                let qd = inputs(g, Input::Qd);
                let mut out = flatten(&mass_matrix_sym(model, &constant_inertials(g, fixed.mass_matrix(method)), g, &t, method, form));
                out.extend(ids(&rnea::inverse_dynamics_with(model, &constant_inertials(g, &fixed.bias), g,
                    &t,
                    &qd,
                    &zeros(g),
                    true,
                    form,
                )));
                out
            },
        ),
        traced(
            selection,
            "forward_dynamics",
            "Forward dynamics q̈ = M(q)⁻¹(τ − C(q, q̇)q̇ − g(q)) (rad/s²), with an unrolled tip-first UDUᵀ solve.",
            vec![Q, Qd, Tau],
            Shape::Vector,
            |g, form| {
                let t = trig(g);
                let qd = inputs(g, Input::Qd);
                let tau = inputs(g, Input::Tau);
                let m = mass_matrix_sym(model, &constant_inertials(g, fixed.mass_matrix(method)), g, &t, method, form);
                let h = rnea::inverse_dynamics_with(model, &constant_inertials(g, &fixed.bias), g, &t, &qd, &zeros(g), true, form);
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
            |g, _form| {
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
