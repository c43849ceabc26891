//! Support for the cross-crate integration tests in `tests/tests/`: the generated code of every
//! robot file (`ur5-dyn-generated`'s modules) behind one registry of function pointers.

pub use ur5_dyn_generated::{Real, sin_cos_f64};

include!(concat!(env!("OUT_DIR"), "/models.rs"));

/// 6-vector of f64.
pub type V6 = [f64; 6];
/// 6×6 matrix of f64, row-major.
pub type M6 = [[f64; 6]; 6];
/// A pose: rotation (rows) and position (m).
pub type Pose = ([[f64; 3]; 3], [f64; 3]);
/// A function of three 6-vectors evaluated over lanes: one state per lane, per-state results.
pub type LaneFn3 = fn(&[V6], &[V6], &[V6]) -> Vec<V6>;
/// The same in f32.
pub type LaneFn3F32 = fn(&[V6], &[V6], &[V6]) -> Vec<[f32; 6]>;
/// A function of q over lanes.
pub type LaneFn1 = fn(&[V6]) -> Vec<V6>;
/// (M, h) over lanes.
pub type LaneMatrixAndBias = fn(&[V6], &[V6]) -> Vec<(M6, V6)>;

/// One family of parametric generated functions of a robot, over β.
#[derive(Clone, Copy)]
pub struct Parametric {
    /// τ(β; q, q̇, q̈).
    pub inverse_dynamics: fn(&[f64], &V6, &V6, &V6) -> V6,
    /// M(β; q).
    pub mass_matrix: fn(&[f64], &V6) -> M6,
    /// h(β; q, q̇).
    pub bias: fn(&[f64], &V6, &V6) -> V6,
    /// (M, h)(β; q, q̇).
    pub mass_matrix_and_bias: fn(&[f64], &V6, &V6) -> (M6, V6),
    /// q̈(β; q, q̇, τ).
    pub forward_dynamics: fn(&[f64], &V6, &V6, &V6) -> V6,
}

/// The generated functions of one robot file, instantiated for `f64`.
#[derive(Clone, Copy)]
pub struct GeneratedRobot {
    /// Path of the robot file relative to the workspace.
    pub file: &'static str,
    /// The file's text.
    pub toml: &'static str,
    /// M(q).
    pub mass_matrix: fn(&V6) -> M6,
    /// g(q).
    pub gravity: fn(&V6) -> V6,
    /// C(q,q̇)q̇.
    pub coriolis: fn(&V6, &V6) -> V6,
    /// C(q,q̇)q̇ + g(q).
    pub bias: fn(&V6, &V6) -> V6,
    /// C(q,q̇).
    pub coriolis_matrix: fn(&V6, &V6) -> M6,
    /// τ(q,q̇,q̈).
    pub inverse_dynamics: fn(&V6, &V6, &V6) -> V6,
    /// (M, h).
    pub mass_matrix_and_bias: fn(&V6, &V6) -> (M6, V6),
    /// q̈(q,q̇,τ).
    pub forward_dynamics: fn(&V6, &V6, &V6) -> V6,
    /// Flange (R, p).
    pub forward_kinematics: fn(&V6) -> Pose,
    /// Friction torque.
    pub friction: fn(&V6) -> V6,
    /// x = M⁻¹b for M as `mass_matrix_and_bias` returns it.
    pub solve_mass_matrix: fn(&M6, &V6) -> V6,
    /// β of the robot file's parameters.
    pub nominal_base_parameters: &'static [f64],
    /// β(π).
    pub base_parameters: fn(&[f64]) -> Vec<f64>,
    /// The parametric functions: the general family (`…_p`, any β) and the sparse one (`…_ps`,
    /// β zero where `sparse_base_parameters` is false), each computing its coefficients from β
    /// on every call.
    pub parametric: [Parametric; 2],
    /// Which β the sparse family takes as they are (`SPARSE_BASE_PARAMETERS`).
    pub sparse_base_parameters: &'static [bool],
    /// Y(q, q̇, q̈) as its rows (6 × P).
    pub regressor: fn(&V6, &V6, &V6) -> Vec<Vec<f64>>,
    /// Y_b(q, q̇, q̈) as its rows (6 × B).
    pub base_regressor: fn(&V6, &V6, &V6) -> Vec<Vec<f64>>,
    /// Lane versions, one state per lane: forward dynamics over f64×4 and f64×8.
    pub forward_dynamics_lanes: [LaneFn3; 2],
    /// τ over f64×4, f64×8.
    pub inverse_dynamics_lanes: [LaneFn3; 2],
    /// g over f64×4, f64×8.
    pub gravity_lanes: [LaneFn1; 2],
    /// Friction (tanh) over f64×4, f64×8.
    pub friction_lanes: [LaneFn1; 2],
    /// (M, h) over f64×4, f64×8.
    pub mass_matrix_and_bias_lanes: [LaneMatrixAndBias; 2],
    /// τ in f32 (states given in f64, rounded to f32).
    pub inverse_dynamics_f32: fn(&V6, &V6, &V6) -> [f32; 6],
    /// τ over f32×8 and f32×16.
    pub inverse_dynamics_f32_lanes: [LaneFn3F32; 2],
}

/// A SIMD lane type of the `wide` crate holding N states (one per lane).
pub trait Lanes: Copy {
    /// The scalar of one lane.
    type Scalar: Copy;
    /// Number of lanes.
    const N: usize;
    /// Lanes from N values (f64, rounded for f32 lanes).
    fn from_values(v: &[f64]) -> Self;
    /// The N values.
    fn values(self) -> Vec<Self::Scalar>;
}

macro_rules! lanes_impl {
    ($t:ty, $s:ty, $n:literal) => {
        impl Lanes for $t {
            type Scalar = $s;
            const N: usize = $n;
            #[allow(clippy::cast_possible_truncation)]
            fn from_values(v: &[f64]) -> Self {
                <$t>::new(std::array::from_fn(|i| v[i] as $s))
            }
            fn values(self) -> Vec<$s> {
                self.to_array().to_vec()
            }
        }
    };
}
lanes_impl!(wide::f64x4, f64, 4);
lanes_impl!(wide::f64x8, f64, 8);
lanes_impl!(wide::f32x8, f32, 8);
lanes_impl!(wide::f32x16, f32, 16);

/// States (N of them) packed into lanes: component j of every state in element j.
pub fn pack<L: Lanes>(states: &[V6]) -> [L; 6] {
    std::array::from_fn(|j| L::from_values(&states.iter().map(|s| s[j]).collect::<Vec<_>>()))
}

/// Lanes unpacked into one 6-vector per state.
pub fn unpack<L: Lanes>(v: [L; 6]) -> Vec<[L::Scalar; 6]> {
    let columns: Vec<Vec<L::Scalar>> = v.iter().map(|l| l.values()).collect();
    (0..L::N)
        .map(|k| std::array::from_fn(|j| columns[j][k]))
        .collect()
}

/// A lane matrix and vector unpacked per state.
pub fn unpack_matrix_and_vector<L: Lanes<Scalar = f64>>(
    (m, v): ([[L; 6]; 6], [L; 6]),
) -> Vec<(M6, V6)> {
    let rows: Vec<Vec<V6>> = m.into_iter().map(unpack).collect();
    unpack(v)
        .into_iter()
        .enumerate()
        .map(|(k, h)| (std::array::from_fn(|i| rows[i][k]), h))
        .collect()
}

impl GeneratedRobot {
    /// The validated robot description of this file.
    pub fn robot(&self) -> codegen::Robot {
        codegen::Robot::from_str_with_extension(self.toml, self.file)
            .unwrap_or_else(|e| panic!("{e}"))
    }
}

/// A small deterministic generator (SplitMix64) so test states are reproducible.
pub struct TestRng(u64);

impl TestRng {
    /// A generator seeded with `seed`.
    pub fn new(seed: u64) -> TestRng {
        TestRng(seed)
    }

    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in [lo, hi).
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }

    /// A 6-vector uniform in [−scale, scale).
    pub fn vector(&mut self, scale: f64) -> V6 {
        std::array::from_fn(|_| self.uniform(-scale, scale))
    }
}

/// ‖v‖∞.
pub fn norm_inf(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |m, x| m.max(x.abs()))
}

/// ‖a − b‖∞.
pub fn diff_inf(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).fold(0.0, |m, (x, y)| m.max((x - y).abs()))
}

/// ‖a − b‖∞ / ‖b‖∞ (‖a − b‖∞ when b = 0).
pub fn relative_error(a: &[f64], b: &[f64]) -> f64 {
    let scale = norm_inf(b);
    let d = diff_inf(a, b);
    if scale > 0.0 { d / scale } else { d }
}
