//! The scalar-or-lanes number type of the control laws: `f64`, or 4 or 8 states in SIMD lanes.
//!
//! A [`Lane`] is a [`Real`] (the generated dynamics' float type) with the comparisons, lane-wise
//! selects and bit moves the laws and [`crate::fast_math`] need. Every law is written once over
//! `T: Lane` with no branch on the values: a data-dependent choice is a comparison mask and
//! [`Lane::select`], so lane k of a `wide::f64x4` evaluation performs exactly the IEEE operations
//! of the `f64` evaluation of state k and returns the same bits.
//!
//! Implemented for `f64` (mask `bool`), `wide::f64x4` and `wide::f64x8` (masks are all-ones /
//! all-zeros lanes of the same type). `wide` is chosen over `core::simd`, which is not stable.

use core::ops::{BitAnd, BitOr};

use ur5_dyn_generated::Real;

/// A float type whose values are one state (`f64`) or several states in SIMD lanes.
pub trait Lane: Real + PartialEq {
    /// Result of a lane-wise comparison: `bool` for `f64`, a lane mask for SIMD types.
    type Mask: Copy + BitAnd<Output = Self::Mask> + BitOr<Output = Self::Mask>;
    /// Number of states this type carries.
    const LANES: usize;

    /// |x| (clears the sign bit).
    fn abs(self) -> Self;
    /// Lane-wise `if self < other { self } else { other }` (x86 `minpd`: `other` on a tie of
    /// ±0 and when either is NaN).
    fn min(self, other: Self) -> Self;
    /// Lane-wise `if self > other { self } else { other }` (x86 `maxpd`).
    fn max(self, other: Self) -> Self;
    /// Largest integer ≤ x.
    fn floor(self) -> Self;
    /// The magnitude of `self` with the sign bit of `sign`.
    fn copysign(self, sign: Self) -> Self;
    /// Lane-wise `self < other`.
    fn lt(self, other: Self) -> Self::Mask;
    /// Lane-wise `self > other`.
    fn gt(self, other: Self) -> Self::Mask;
    /// Lane-wise `self == other` (so `+0 == −0`).
    fn eq(self, other: Self) -> Self::Mask;
    /// Lane-wise `if mask { then } else { otherwise }`.
    fn select(mask: Self::Mask, then: Self, otherwise: Self) -> Self;
    /// `2^k` for integer-valued `k ∈ [−1022, 1023]`, by writing `k + 1023` into the exponent
    /// field (exact).
    fn pow2_of_integer(k: Self) -> Self;
    /// For a positive normal `x`: `(e, m)` with `x = m·2^e`, `m ∈ [1, 2)` and `e` an integer,
    /// read from the exponent and mantissa fields (exact).
    fn exponent_and_mantissa(self) -> (Self, Self);
    /// Lane `k` as `f64`.
    fn lane(self, k: usize) -> f64;
    /// A value whose lane `k` is `f(k)`.
    fn from_lanes(f: impl FnMut(usize) -> f64) -> Self;
}

/// `2^52 + 1023`: adding it to an integer-valued `k` leaves `k + 1023` in the low mantissa bits.
const EXPONENT_MAGIC: f64 = 4_503_599_627_371_519.0;
/// `2^52`, whose bit pattern with an integer `n < 2^52` or-ed into the mantissa is `2^52 + n`.
const TWO_52: f64 = 4_503_599_627_370_496.0;
const MANTISSA_BITS: u64 = 0x000f_ffff_ffff_ffff;
const ONE_BITS: u64 = 0x3ff0_0000_0000_0000;

impl Lane for f64 {
    type Mask = bool;
    const LANES: usize = 1;

    #[inline(always)]
    fn abs(self) -> Self {
        f64::abs(self)
    }
    #[inline(always)]
    fn min(self, other: Self) -> Self {
        // as x86 `minpd`: the second operand on ties and NaN, so f64 and SIMD lanes agree
        if self < other { self } else { other }
    }
    #[inline(always)]
    fn max(self, other: Self) -> Self {
        if self > other { self } else { other }
    }
    #[inline(always)]
    fn floor(self) -> Self {
        f64::floor(self)
    }
    #[inline(always)]
    fn copysign(self, sign: Self) -> Self {
        f64::copysign(self, sign)
    }
    #[inline(always)]
    fn lt(self, other: Self) -> bool {
        self < other
    }
    #[inline(always)]
    fn gt(self, other: Self) -> bool {
        self > other
    }
    #[inline(always)]
    fn eq(self, other: Self) -> bool {
        self == other
    }
    #[inline(always)]
    fn select(mask: bool, then: Self, otherwise: Self) -> Self {
        if mask { then } else { otherwise }
    }
    #[inline(always)]
    fn pow2_of_integer(k: Self) -> Self {
        f64::from_bits((k + EXPONENT_MAGIC).to_bits() << 52)
    }
    #[inline(always)]
    fn exponent_and_mantissa(self) -> (Self, Self) {
        let bits = self.to_bits();
        let biased = f64::from_bits((bits >> 52) | TWO_52.to_bits()) - TWO_52;
        let m = f64::from_bits((bits & MANTISSA_BITS) | ONE_BITS);
        (biased - 1023.0, m)
    }
    #[inline(always)]
    fn lane(self, _k: usize) -> f64 {
        self
    }
    #[inline(always)]
    fn from_lanes(mut f: impl FnMut(usize) -> f64) -> Self {
        f(0)
    }
}

/// `Lane` for a `wide` f64 vector type and its matching u64 vector type.
macro_rules! wide_lane {
    ($lanes:ty, $bits:ty, $n:literal) => {
        impl Lane for $lanes {
            type Mask = $lanes;
            const LANES: usize = $n;

            #[inline(always)]
            fn abs(self) -> Self {
                <$lanes>::abs(self)
            }
            #[inline(always)]
            fn min(self, other: Self) -> Self {
                <$lanes>::fast_min(self, other)
            }
            #[inline(always)]
            fn max(self, other: Self) -> Self {
                <$lanes>::fast_max(self, other)
            }
            #[inline(always)]
            fn floor(self) -> Self {
                <$lanes>::floor(self)
            }
            #[inline(always)]
            fn copysign(self, sign: Self) -> Self {
                <$lanes>::copysign(self, sign)
            }
            #[inline(always)]
            fn lt(self, other: Self) -> Self {
                self.simd_lt(other)
            }
            #[inline(always)]
            fn gt(self, other: Self) -> Self {
                self.simd_gt(other)
            }
            #[inline(always)]
            fn eq(self, other: Self) -> Self {
                self.simd_eq(other)
            }
            #[inline(always)]
            fn select(mask: Self, then: Self, otherwise: Self) -> Self {
                mask.select(then, otherwise)
            }
            #[inline(always)]
            fn pow2_of_integer(k: Self) -> Self {
                let bits: $bits = wide::bytemuck::cast(k + <$lanes>::splat(EXPONENT_MAGIC));
                wide::bytemuck::cast(bits << 52u32)
            }
            #[inline(always)]
            fn exponent_and_mantissa(self) -> (Self, Self) {
                let bits: $bits = wide::bytemuck::cast(self);
                let exponent_bits = (bits >> 52u32) | <$bits>::splat(TWO_52.to_bits());
                let biased: $lanes = wide::bytemuck::cast(exponent_bits);
                let mantissa_bits =
                    (bits & <$bits>::splat(MANTISSA_BITS)) | <$bits>::splat(ONE_BITS);
                let m: $lanes = wide::bytemuck::cast(mantissa_bits);
                (biased - <$lanes>::splat(TWO_52 + 1023.0), m)
            }
            #[inline(always)]
            fn lane(self, k: usize) -> f64 {
                self.as_array()[k]
            }
            #[inline(always)]
            fn from_lanes(f: impl FnMut(usize) -> f64) -> Self {
                <$lanes>::new(core::array::from_fn(f))
            }
        }
    };
}

wide_lane!(wide::f64x4, wide::u64x4, 4);
wide_lane!(wide::f64x8, wide::u64x8, 8);

/// The six joints of one state in the lanes of one SIMD value: the scalar laws evaluate their
/// per-joint functions once over this type instead of six times over `f64`, with the same
/// per-lane operations (and bits) as a batch of states evaluating joint i over `f64x4`/`f64x8`.
pub type Joints = wide::f64x8;

/// `x` in lanes 0–5 of a [`Joints`]; lanes 6 and 7 repeat joint 1 (a valid value of every
/// parameter and input, so the unused lanes never compute on garbage).
#[inline(always)]
pub fn joints(x: &[f64; crate::DOF]) -> Joints {
    Joints::new([x[0], x[1], x[2], x[3], x[4], x[5], x[0], x[0]])
}

/// Lanes 0–5 of a [`Joints`].
#[inline(always)]
pub fn joint_array(v: Joints) -> [f64; crate::DOF] {
    let a = v.as_array();
    [a[0], a[1], a[2], a[3], a[4], a[5]]
}

/// How per-joint constants `[f64; 6]` are laid out over the lanes of `T`.
pub trait Spread<T> {
    /// The constants `x` in `T`'s lanes.
    fn spread(&self, x: &[f64; crate::DOF]) -> T;
}

/// All six joints of one state in the lanes of a [`Joints`] (the scalar laws).
#[derive(Clone, Copy, Debug)]
pub struct AllJoints;

impl Spread<Joints> for AllJoints {
    #[inline(always)]
    fn spread(&self, x: &[f64; crate::DOF]) -> Joints {
        joints(x)
    }
}

/// Joint `.0`'s constant in every lane (a batch of states, one joint at a time).
#[derive(Clone, Copy, Debug)]
pub struct OneJoint(pub usize);

impl<T: Lane> Spread<T> for OneJoint {
    #[inline(always)]
    fn spread(&self, x: &[f64; crate::DOF]) -> T {
        T::lit(x[self.0])
    }
}
