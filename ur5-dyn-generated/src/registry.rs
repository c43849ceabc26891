//! Methods of [`GeneratedRobot`] and [`BaseParameterSet`]: one `match` over the compiled-in
//! robots (written by the build script's dispatch macros), so that callers name no robot.
//!
//! Units and frames as in every generated module: q in rad, q̇ in rad/s, q̈ in rad/s², τ in N·m,
//! standard frames of the robot file, base z up. All functions evaluate f64 and allocate nothing.

use crate::{BaseParameterSet, GeneratedRobot, Real};

/// Flange rotation (base frame) and position (m).
pub type Pose = ([[f64; 3]; 3], [f64; 3]);

/// A parameter vector whose length is not the robot's parameter count.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BaseParameterLengthError {
    /// The robot.
    pub robot: GeneratedRobot,
    /// The length the robot's layout needs.
    pub expected: usize,
    /// The length given.
    pub found: usize,
}

impl core::fmt::Display for BaseParameterLengthError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(
            f,
            "robot `{}` takes {} parameters, got {}",
            self.robot.name(),
            self.expected,
            self.found
        )
    }
}

#[cfg(feature = "std")]
impl std::error::Error for BaseParameterLengthError {}

impl GeneratedRobot {
    /// The compiled-in robot named `name` (file stem, e.g. `ur5-paper`), if any.
    pub fn from_name(name: &str) -> Option<GeneratedRobot> {
        GeneratedRobot::ALL.into_iter().find(|r| r.name() == name)
    }

    /// The compiled-in robot whose file text is exactly `text`, if any (a robot file given by
    /// path that is in fact compiled in).
    pub fn from_file_text(text: &str) -> Option<GeneratedRobot> {
        GeneratedRobot::ALL
            .into_iter()
            .find(|r| r.robot_file_text() == text)
    }

    /// The robot file's text as compiled in.
    pub fn robot_file_text(self) -> &'static str {
        for_robot!(self, m => m::ROBOT_TOML)
    }

    /// The robot's display name from its file.
    pub fn display_name(self) -> &'static str {
        for_robot!(self, m => m::NAME)
    }

    /// Joint effort limits τ_max (N·m).
    pub fn effort_limit(self) -> [f64; 6] {
        for_robot!(self, m => m::EFFORT_LIMIT)
    }

    /// Joint velocity limits q̇_max (rad/s).
    pub fn velocity_limit(self) -> [f64; 6] {
        for_robot!(self, m => m::VELOCITY_LIMIT)
    }

    /// Joint position limits [lo, hi] (rad), `None` for a continuous joint.
    pub fn position_limit(self) -> [Option<[f64; 2]>; 6] {
        for_robot!(self, m => m::POSITION_LIMIT)
    }

    /// Gravity in the base frame (m/s²).
    pub fn gravity_vector(self) -> [f64; 3] {
        for_robot!(self, m => m::GRAVITY)
    }

    /// Coulomb smoothing velocity v_s (rad/s) of `friction` and the regressor.
    pub fn coulomb_velocity_scale(self) -> f64 {
        for_robot!(self, m => m::COULOMB_VELOCITY_SCALE)
    }

    /// Number of standard parameters P (10 per link plus the file's drive terms).
    pub fn standard_parameter_count(self) -> usize {
        for_robot!(self, m => m::STANDARD_PARAMETERS)
    }

    /// Names of the standard parameters (`m1`, `mx1`, …, `Ia1`, …).
    pub fn standard_parameter_names(self) -> &'static [&'static str] {
        for_robot!(self, m => &m::STANDARD_PARAMETER_NAMES)
    }

    /// Number of base parameters B.
    pub fn base_parameter_count(self) -> usize {
        for_robot!(self, m => m::BASE_PARAMETERS)
    }

    /// Name of the standard parameter each base parameter β_b starts from (`Ixx3`, `m2`, …).
    pub fn base_parameter_names(self) -> &'static [&'static str] {
        for_robot!(self, m => &m::BASE_PARAMETER_NAMES)
    }

    /// The grouping β_b = π_i + Σ k·π_d as text, one base parameter per line.
    pub fn base_parameter_grouping(self) -> &'static str {
        for_robot!(self, m => m::BASE_PARAMETER_GROUPING)
    }

    /// β of the robot file's own parameters, as a slice.
    pub fn nominal_base_parameters(self) -> &'static [f64] {
        for_robot!(self, m => &m::NOMINAL_BASE_PARAMETERS)
    }

    /// β of the robot file's own parameters (the sparse family fits them by construction).
    pub fn nominal_base_parameter_set(self) -> BaseParameterSet {
        // the support is the nominal β's non-zero entries as the fixed code folds them (rounding
        // residues of exact zeros taken as zero), so the sparse family fits by construction
        beta_of!(self, m, beta => m::NOMINAL_BASE_PARAMETERS; true)
    }

    /// β(π) of standard parameters `pi` (this robot's layout, `standard_parameter_count` long),
    /// with the sparse family's coefficients if every β_b that the robot file has zero is zero
    /// here up to the rounding of its sum (`FOLDED_ZERO_ULPS`), as scaling masses and inertias
    /// keeps it; else the general family's.
    ///
    /// # Errors
    /// [`BaseParameterLengthError`] if `pi` has another length.
    pub fn base_parameters(self, pi: &[f64]) -> Result<BaseParameterSet, BaseParameterLengthError> {
        let error = BaseParameterLengthError {
            robot: self,
            expected: self.standard_parameter_count(),
            found: pi.len(),
        };
        Ok(
            beta_of!(self, m, beta => m::base_parameters::<f64>(pi.try_into().map_err(|_| error)?);
            fits_sparse(&beta, &m::SPARSE_BASE_PARAMETERS, Some((
                &m::base_parameter_scales(pi.try_into().expect("the length was checked")),
                m::FOLDED_ZERO_ULPS,
            )))),
        )
    }

    /// β given directly (`base_parameter_count` long), e.g. an identified estimate: the sparse
    /// family's coefficients if β is exactly zero wherever the robot file's β is, else the
    /// general family's.
    ///
    /// # Errors
    /// [`BaseParameterLengthError`] if `beta` has another length.
    pub fn base_parameter_set(
        self,
        beta: &[f64],
    ) -> Result<BaseParameterSet, BaseParameterLengthError> {
        let error = BaseParameterLengthError {
            robot: self,
            expected: self.base_parameter_count(),
            found: beta.len(),
        };
        Ok(
            beta_of!(self, m, values => beta.try_into().map_err(|_| error)?;
            fits_sparse(&values, &m::SPARSE_BASE_PARAMETERS, None)),
        )
    }

    /// The base regressor Y_b(q, q̇, q̈) (N·m per unit parameter, 6 × B) written row-major into
    /// `out[..6·B]`, so that τ + τ_friction = Y_b·β.
    ///
    /// # Errors
    /// [`BaseParameterLengthError`] (with `expected` = 6·B) if `out` is shorter.
    pub fn base_regressor_into(
        self,
        q: &[f64; 6],
        qd: &[f64; 6],
        qdd: &[f64; 6],
        out: &mut [f64],
    ) -> Result<(), BaseParameterLengthError> {
        fn copy<const B: usize>(rows: [[f64; B]; 6], out: &mut [f64]) {
            for (i, row) in rows.iter().enumerate() {
                out[i * B..(i + 1) * B].copy_from_slice(row);
            }
        }
        let needed = 6 * self.base_parameter_count();
        if out.len() < needed {
            return Err(BaseParameterLengthError {
                robot: self,
                expected: needed,
                found: out.len(),
            });
        }
        for_robot!(self, m => copy(m::base_regressor::<f64>(q, qd, qdd), out));
        Ok(())
    }

    /// M(q) (kg·m²).
    #[inline]
    pub fn mass_matrix(self, q: &[f64; 6]) -> [[f64; 6]; 6] {
        for_robot!(self, m => m::mass_matrix::<f64>(q))
    }

    /// g(q) (N·m).
    #[inline]
    pub fn gravity(self, q: &[f64; 6]) -> [f64; 6] {
        for_robot!(self, m => m::gravity::<f64>(q))
    }

    /// C(q, q̇)q̇ (N·m).
    #[inline]
    pub fn coriolis(self, q: &[f64; 6], qd: &[f64; 6]) -> [f64; 6] {
        for_robot!(self, m => m::coriolis::<f64>(q, qd))
    }

    /// h = C(q, q̇)q̇ + g(q) (N·m).
    #[inline]
    pub fn bias(self, q: &[f64; 6], qd: &[f64; 6]) -> [f64; 6] {
        for_robot!(self, m => m::bias::<f64>(q, qd))
    }

    /// C(q, q̇) in Christoffel form (Ṁ − 2C skew), N·m·s/rad.
    #[inline]
    pub fn coriolis_matrix(self, q: &[f64; 6], qd: &[f64; 6]) -> [[f64; 6]; 6] {
        for_robot!(self, m => m::coriolis_matrix::<f64>(q, qd))
    }

    /// τ = M q̈ + C q̇ + g (N·m).
    #[inline]
    pub fn inverse_dynamics(self, q: &[f64; 6], qd: &[f64; 6], qdd: &[f64; 6]) -> [f64; 6] {
        for_robot!(self, m => m::inverse_dynamics::<f64>(q, qd, qdd))
    }

    /// (M, h) from one fused evaluation (kg·m², N·m).
    #[inline]
    pub fn mass_matrix_and_bias(self, q: &[f64; 6], qd: &[f64; 6]) -> ([[f64; 6]; 6], [f64; 6]) {
        for_robot!(self, m => m::mass_matrix_and_bias::<f64>(q, qd))
    }

    /// q̈ = M⁻¹(τ − h) (rad/s²).
    #[inline]
    pub fn forward_dynamics(self, q: &[f64; 6], qd: &[f64; 6], tau: &[f64; 6]) -> [f64; 6] {
        for_robot!(self, m => m::forward_dynamics::<f64>(q, qd, tau))
    }

    /// x = M⁻¹b for M this robot's [`GeneratedRobot::mass_matrix_and_bias`] at any q (the
    /// lower triangle is read), e.g. q̈ = M⁻¹(τ − h) in rad/s²: the entries the robot's
    /// structure fixes are folded in, bit for bit the same solve without them. Not for any
    /// other matrix.
    #[inline]
    pub fn solve_mass_matrix(self, m: &[[f64; 6]; 6], b: &[f64; 6]) -> [f64; 6] {
        for_robot!(self, r => r::solve_mass_matrix::<f64>(m, b))
    }

    /// Flange orientation and position (m) in the base frame.
    #[inline]
    pub fn forward_kinematics(self, q: &[f64; 6]) -> Pose {
        for_robot!(self, m => m::forward_kinematics::<f64>(q))
    }

    /// The file's joint friction F_v q̇ + F_c tanh(q̇/v_s) (N·m).
    #[inline]
    pub fn friction(self, qd: &[f64; 6]) -> [f64; 6] {
        for_robot!(self, m => m::friction::<f64>(qd))
    }
}

/// Whether β fits the sparse parametric functions: every β_b outside `support` is zero, or with
/// `scales` (the size of each β_b's sum and the ulps allowed) within rounding of zero.
fn fits_sparse<const B: usize>(
    beta: &[f64; B],
    support: &[bool; B],
    scales: Option<(&[f64; B], f64)>,
) -> bool {
    (0..B).all(|b| {
        support[b]
            || match scales {
                Some((size, ulps)) => beta[b].abs() <= ulps * f64::EPSILON * size[b],
                None => beta[b] == 0.0,
            }
    })
}

/// β of one robot and the coefficients k of the family of parametric functions that fits it,
/// computed once: the sparse family (`…_ps`) when β is zero wherever the robot file's is, else
/// the general one (`…_p`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParametricValues<const B: usize> {
    beta: [f64; B],
    sparse: bool,
    /// The general family's k in the first K entries; the rest zero.
    general: [f64; crate::MAX_PARAMETRIC_COEFFICIENTS],
    /// The sparse family's k in the first K entries if `sparse`; the rest (or all) zero.
    sparse_coefficients: [f64; crate::MAX_PARAMETRIC_COEFFICIENTS],
}

impl<const B: usize> ParametricValues<B> {
    /// β with the coefficients of the general family, and of the sparse one if `sparse` (which
    /// the caller has checked: crate-internal, so a set cannot claim a family β does not fit).
    pub(crate) fn new<const KS: usize, const KG: usize>(
        beta: [f64; B],
        sparse: bool,
        sparse_coefficients: fn(&[f64; B]) -> [f64; KS],
        general_coefficients: fn(&[f64; B]) -> [f64; KG],
    ) -> Self {
        let mut general = [0.0; crate::MAX_PARAMETRIC_COEFFICIENTS];
        general[..KG].copy_from_slice(&general_coefficients(&beta));
        let mut sparse_k = [0.0; crate::MAX_PARAMETRIC_COEFFICIENTS];
        if sparse {
            sparse_k[..KS].copy_from_slice(&sparse_coefficients(&beta));
        }
        Self {
            beta,
            sparse,
            general,
            sparse_coefficients: sparse_k,
        }
    }

    /// The first K coefficients of the family `sparse` says (K ≤ the maximum by construction
    /// of the constant).
    #[inline(always)]
    fn coefficients<const K: usize>(&self) -> &[f64; K] {
        let all = if self.sparse {
            &self.sparse_coefficients
        } else {
            &self.general
        };
        all.first_chunk::<K>()
            .expect("every family's K is at most MAX_PARAMETRIC_COEFFICIENTS")
    }
}

/// `parametric!(p, m, k => sparse, general)`: `sparse` with `k` the sparse family's
/// coefficients of `p` if it holds them, else `general` with the general family's.
macro_rules! parametric {
    ($p:expr, $m:ident, $k:ident => $sparse:expr, $general:expr) => {
        if $p.sparse {
            let $k = $p.coefficients::<{ $m::SPARSE_PARAMETRIC_COEFFICIENTS }>();
            $sparse
        } else {
            let $k = $p.coefficients::<{ $m::PARAMETRIC_COEFFICIENTS }>();
            $general
        }
    };
}

impl BaseParameterSet {
    /// The values β (B of them).
    pub fn values(&self) -> &[f64] {
        for_beta!(self, _m, p => &p.beta[..])
    }

    /// Whether the sparse parametric functions (`…_ps`, β zero wherever the robot file's is)
    /// evaluate these β; else the general ones (`…_p`).
    pub fn is_sparse(&self) -> bool {
        for_beta!(self, _m, p => p.sparse)
    }

    /// τ = M q̈ + C q̇ + g at these β (N·m).
    #[inline]
    pub fn inverse_dynamics(&self, q: &[f64; 6], qd: &[f64; 6], qdd: &[f64; 6]) -> [f64; 6] {
        for_beta!(self, m, p => parametric!(p, m, k =>
            m::inverse_dynamics_ps::<f64>(k, q, qd, qdd),
            m::inverse_dynamics_p::<f64>(k, q, qd, qdd)))
    }

    /// M(q) at these β (kg·m²).
    #[inline]
    pub fn mass_matrix(&self, q: &[f64; 6]) -> [[f64; 6]; 6] {
        for_beta!(self, m, p => parametric!(p, m, k =>
            m::mass_matrix_ps::<f64>(k, q),
            m::mass_matrix_p::<f64>(k, q)))
    }

    /// h(q, q̇) at these β (N·m).
    #[inline]
    pub fn bias(&self, q: &[f64; 6], qd: &[f64; 6]) -> [f64; 6] {
        for_beta!(self, m, p => parametric!(p, m, k =>
            m::bias_ps::<f64>(k, q, qd),
            m::bias_p::<f64>(k, q, qd)))
    }

    /// g(q) = h(q, 0) at these β (N·m).
    #[inline]
    pub fn gravity(&self, q: &[f64; 6]) -> [f64; 6] {
        self.bias(q, &[0.0; 6])
    }

    /// C(q, q̇)q̇ = h(q, q̇) − g(q) at these β (N·m).
    #[inline]
    pub fn coriolis(&self, q: &[f64; 6], qd: &[f64; 6]) -> [f64; 6] {
        let h = self.bias(q, qd);
        let g = self.gravity(q);
        core::array::from_fn(|i| h[i] - g[i])
    }

    /// (M, h) from one fused evaluation at these β (kg·m², N·m).
    #[inline]
    pub fn mass_matrix_and_bias(&self, q: &[f64; 6], qd: &[f64; 6]) -> ([[f64; 6]; 6], [f64; 6]) {
        for_beta!(self, m, p => parametric!(p, m, k =>
            m::mass_matrix_and_bias_ps::<f64>(k, q, qd),
            m::mass_matrix_and_bias_p::<f64>(k, q, qd)))
    }

    /// q̈ = M⁻¹(τ − h) at these β (rad/s²).
    #[inline]
    pub fn forward_dynamics(&self, q: &[f64; 6], qd: &[f64; 6], tau: &[f64; 6]) -> [f64; 6] {
        for_beta!(self, m, p => parametric!(p, m, k =>
            m::forward_dynamics_ps::<f64>(k, q, qd, tau),
            m::forward_dynamics_p::<f64>(k, q, qd, tau)))
    }

    /// Flange pose (kinematics only: β does not enter).
    #[inline]
    pub fn forward_kinematics(&self, q: &[f64; 6]) -> Pose {
        self.robot().forward_kinematics(q)
    }
}

/// The generic generated functions of a compiled-in robot over any [`Real`] type, e.g. a SIMD
/// type holding 4 or 8 states: lane k of the result is, bit for bit, the `f64` function of
/// lane k's state.
impl GeneratedRobot {
    /// (M, h) of every lane's state (kg·m², N·m).
    #[inline]
    pub fn mass_matrix_and_bias_lanes<T: Real>(
        self,
        q: &[T; 6],
        qd: &[T; 6],
    ) -> ([[T; 6]; 6], [T; 6]) {
        for_robot!(self, m => m::mass_matrix_and_bias::<T>(q, qd))
    }

    /// q̈ = M⁻¹(τ − h) of every lane's state (rad/s²).
    #[inline]
    pub fn forward_dynamics_lanes<T: Real>(self, q: &[T; 6], qd: &[T; 6], tau: &[T; 6]) -> [T; 6] {
        for_robot!(self, m => m::forward_dynamics::<T>(q, qd, tau))
    }

    /// τ = M q̈ + C q̇ + g of every lane's state (N·m).
    #[inline]
    pub fn inverse_dynamics_lanes<T: Real>(self, q: &[T; 6], qd: &[T; 6], qdd: &[T; 6]) -> [T; 6] {
        for_robot!(self, m => m::inverse_dynamics::<T>(q, qd, qdd))
    }

    /// [`GeneratedRobot::solve_mass_matrix`] of every lane (M from
    /// [`GeneratedRobot::mass_matrix_and_bias_lanes`]).
    #[inline]
    pub fn solve_mass_matrix_lanes<T: Real>(self, m: &[[T; 6]; 6], b: &[T; 6]) -> [T; 6] {
        for_robot!(self, r => r::solve_mass_matrix::<T>(m, b))
    }
}

/// Base parameters of several models of one compiled-in robot, one model per lane of `T`
/// (e.g. a batch of perturbed plants, each lane its own β), as the coefficients of the
/// parametric generated code, computed once: the sparse family's when every lane's β fits it,
/// else the general family's.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BaseParameterLanes<T> {
    robot: GeneratedRobot,
    sparse: bool,
    /// k in the first K entries (K of the family); the rest unused.
    coefficients: [T; crate::MAX_PARAMETRIC_COEFFICIENTS],
}

impl<T: Real> BaseParameterLanes<T> {
    /// β of `robot` with entry j's lanes `beta[j]`, for the general family (any β).
    ///
    /// # Errors
    /// [`BaseParameterLengthError`] unless `beta.len()` is the robot's B.
    pub fn new(robot: GeneratedRobot, beta: &[T]) -> Result<Self, BaseParameterLengthError> {
        let expected = robot.base_parameter_count();
        if beta.len() != expected {
            return Err(BaseParameterLengthError {
                robot,
                expected,
                found: beta.len(),
            });
        }
        let mut coefficients = [T::lit(0.0); crate::MAX_PARAMETRIC_COEFFICIENTS];
        for_robot!(robot, m => {
            let beta: &[T; m::BASE_PARAMETERS] = beta.try_into().expect("length checked");
            coefficients[..m::PARAMETRIC_COEFFICIENTS]
                .copy_from_slice(&m::parametric_coefficients::<T>(beta));
        });
        Ok(Self {
            robot,
            sparse: false,
            coefficients,
        })
    }

    /// The models of `sets`, lane k of `T` that of `sets[k]` (all of one robot, at least one
    /// set): `pack(f)` makes the lane value whose lane k is `f(k)` for each lane of `T`; lanes
    /// beyond the last set repeat it, and sets beyond the lanes `pack` asks for are not used.
    /// The sparse family's coefficients if every set holds them, else the general family's
    /// (every set holds those).
    ///
    /// # Errors
    /// [`BaseParameterLengthError`] (with `found` = 0) if `sets` is empty or its robots differ.
    pub fn from_sets(
        sets: &[&BaseParameterSet],
        pack: impl Fn(&mut dyn FnMut(usize) -> f64) -> T,
    ) -> Result<Self, BaseParameterLengthError> {
        let robot = sets.first().map_or(GeneratedRobot::ALL[0], |s| s.robot());
        if sets.is_empty() || sets.iter().any(|s| s.robot() != robot) {
            return Err(BaseParameterLengthError {
                robot,
                expected: robot.base_parameter_count(),
                found: 0,
            });
        }
        let sparse = sets.iter().all(|s| s.is_sparse());
        let mut coefficients = [T::lit(0.0); crate::MAX_PARAMETRIC_COEFFICIENTS];
        for_robot!(robot, m => {
            let count = if sparse {
                m::SPARSE_PARAMETRIC_COEFFICIENTS
            } else {
                m::PARAMETRIC_COEFFICIENTS
            };
            let last = sets.len() - 1;
            for (i, c) in coefficients[..count].iter_mut().enumerate() {
                *c = pack(&mut |lane| sets[lane.min(last)].stored_coefficients(sparse)[i]);
            }
        });
        Ok(Self {
            robot,
            sparse,
            coefficients,
        })
    }

    /// The robot.
    pub fn robot(&self) -> GeneratedRobot {
        self.robot
    }

    /// Whether the lanes evaluate the sparse family (`…_ps`).
    pub fn is_sparse(&self) -> bool {
        self.sparse
    }

    /// (M, h) of every lane's state at that lane's β (kg·m², N·m).
    #[inline]
    pub fn mass_matrix_and_bias(&self, q: &[T; 6], qd: &[T; 6]) -> ([[T; 6]; 6], [T; 6]) {
        for_robot!(self.robot, m => parametric!(self, m, k =>
            m::mass_matrix_and_bias_ps::<T>(k, q, qd),
            m::mass_matrix_and_bias_p::<T>(k, q, qd)))
    }

    /// q̈ = M⁻¹(τ − h) of every lane's state at that lane's β (rad/s²).
    #[inline]
    pub fn forward_dynamics(&self, q: &[T; 6], qd: &[T; 6], tau: &[T; 6]) -> [T; 6] {
        for_robot!(self.robot, m => parametric!(self, m, k =>
            m::forward_dynamics_ps::<T>(k, q, qd, tau),
            m::forward_dynamics_p::<T>(k, q, qd, tau)))
    }

    /// τ = M q̈ + C q̇ + g of every lane's state at that lane's β (N·m).
    #[inline]
    pub fn inverse_dynamics(&self, q: &[T; 6], qd: &[T; 6], qdd: &[T; 6]) -> [T; 6] {
        for_robot!(self.robot, m => parametric!(self, m, k =>
            m::inverse_dynamics_ps::<T>(k, q, qd, qdd),
            m::inverse_dynamics_p::<T>(k, q, qd, qdd)))
    }

    /// The first `K` coefficients (K ≤ the maximum by construction of the constant).
    #[inline(always)]
    fn coefficients<const K: usize>(&self) -> &[T; K] {
        self.coefficients
            .first_chunk::<K>()
            .expect("every family's K is at most MAX_PARAMETRIC_COEFFICIENTS")
    }
}

impl BaseParameterSet {
    /// The stored coefficients of the sparse family (only if [`BaseParameterSet::is_sparse`])
    /// or of the general one.
    fn stored_coefficients(&self, sparse: bool) -> &[f64] {
        for_beta!(self, _m, p => if sparse { &p.sparse_coefficients[..] } else { &p.general[..] })
    }
}

impl GeneratedRobot {
    /// Flange orientation and position (m) of every lane's state, base frame.
    #[inline]
    pub fn forward_kinematics_lanes<T: Real>(self, q: &[T; 6]) -> ([[T; 3]; 3], [T; 3]) {
        for_robot!(self, m => m::forward_kinematics::<T>(q))
    }
}
