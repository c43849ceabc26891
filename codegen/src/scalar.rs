//! The scalar abstraction shared by the numeric reference (`f64`) and the symbolic tracer.
//!
//! Every dynamics algorithm in this crate is written once, generic over [`Scalar`]. Run with
//! `f64` it is the numeric reference; run with [`crate::expr::Sym`] it records an expression
//! DAG that the emitter turns into flat Rust.

use std::ops::{Add, Mul, Neg, Sub};

/// A field-like scalar: the four arithmetic operations plus constants from a context.
pub trait Scalar:
    Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Neg<Output = Self>
{
    /// What is needed to create a constant (nothing for `f64`, the graph for symbols).
    type Context: Copy;
    /// The constant `value` in `ctx`.
    fn constant(ctx: Self::Context, value: f64) -> Self;
    /// Reciprocal 1/x.
    fn recip(self) -> Self;
}

impl Scalar for f64 {
    type Context = ();
    #[inline(always)]
    fn constant(_: (), value: f64) -> f64 {
        value
    }
    #[inline(always)]
    fn recip(self) -> f64 {
        1.0 / self
    }
}

/// A 3-vector of scalars.
pub type Vec3<T> = [T; 3];
/// A 3×3 matrix of scalars, row-major.
pub type Mat3<T> = [[T; 3]; 3];

/// a + b.
#[inline(always)]
pub fn add3<T: Scalar>(a: Vec3<T>, b: Vec3<T>) -> Vec3<T> {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

/// a − b.
#[inline(always)]
pub fn sub3<T: Scalar>(a: Vec3<T>, b: Vec3<T>) -> Vec3<T> {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// k·a.
#[inline(always)]
pub fn scale3<T: Scalar>(k: T, a: Vec3<T>) -> Vec3<T> {
    [k * a[0], k * a[1], k * a[2]]
}

/// a × b.
#[inline(always)]
pub fn cross<T: Scalar>(a: Vec3<T>, b: Vec3<T>) -> Vec3<T> {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// a · b.
#[inline(always)]
pub fn dot<T: Scalar>(a: Vec3<T>, b: Vec3<T>) -> T {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// R·v.
#[inline(always)]
pub fn mat_vec<T: Scalar>(r: &Mat3<T>, v: Vec3<T>) -> Vec3<T> {
    [dot(r[0], v), dot(r[1], v), dot(r[2], v)]
}

/// Rᵀ·v.
#[inline(always)]
pub fn mat_t_vec<T: Scalar>(r: &Mat3<T>, v: Vec3<T>) -> Vec3<T> {
    [
        r[0][0] * v[0] + r[1][0] * v[1] + r[2][0] * v[2],
        r[0][1] * v[0] + r[1][1] * v[1] + r[2][1] * v[2],
        r[0][2] * v[0] + r[1][2] * v[1] + r[2][2] * v[2],
    ]
}

/// A·B.
#[inline(always)]
pub fn mat_mul<T: Scalar>(a: &Mat3<T>, b: &Mat3<T>) -> Mat3<T> {
    std::array::from_fn(|i| {
        std::array::from_fn(|j| a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j])
    })
}

/// The constant vector `v` lifted into `T`.
#[inline(always)]
pub fn lift3<T: Scalar>(ctx: T::Context, v: [f64; 3]) -> Vec3<T> {
    [
        T::constant(ctx, v[0]),
        T::constant(ctx, v[1]),
        T::constant(ctx, v[2]),
    ]
}

/// The constant matrix `m` lifted into `T`.
#[inline(always)]
pub fn lift33<T: Scalar>(ctx: T::Context, m: &[[f64; 3]; 3]) -> Mat3<T> {
    std::array::from_fn(|i| lift3(ctx, m[i]))
}
