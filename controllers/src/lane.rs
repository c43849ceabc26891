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
    /// Lane-wise `if self < other { self } else { other }` (`other` on a tie of ±0 and when
    /// either is NaN; as x86 `minpd`).
    fn min(self, other: Self) -> Self;
    /// Lane-wise `if self > other { self } else { other }` (x86 `maxpd`).
    fn max(self, other: Self) -> Self;
    /// Largest integer ≤ x.
    fn floor(self) -> Self;
    /// √x, correctly rounded (IEEE `sqrt`).
    fn sqrt(self) -> Self;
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
    /// The mask as bits: bit `k` is set when lane `k` of `mask` is true.
    fn mask_bits(mask: Self::Mask) -> u32;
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
        // the second operand on ties and NaN, as the SIMD lanes do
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
    fn sqrt(self) -> Self {
        f64::sqrt(self)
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
    #[inline(always)]
    fn mask_bits(mask: bool) -> u32 {
        u32::from(mask)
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
            // by compare and select, so the tie and NaN rule is the f64 one on every target
            // (x86 `minpd`/`maxpd` agree with it; NEON's `vmin`/`vmax` do not)
            #[inline(always)]
            fn min(self, other: Self) -> Self {
                self.simd_lt(other).select(self, other)
            }
            #[inline(always)]
            fn max(self, other: Self) -> Self {
                self.simd_gt(other).select(self, other)
            }
            #[inline(always)]
            fn floor(self) -> Self {
                <$lanes>::floor(self)
            }
            #[inline(always)]
            fn sqrt(self) -> Self {
                <$lanes>::sqrt(self)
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
            #[inline(always)]
            fn mask_bits(mask: Self) -> u32 {
                mask.to_bitmask()
            }
        }
    };
}

wide_lane!(wide::f64x4, wide::u64x4, 4);
wide_lane!(wide::f64x8, wide::u64x8, 8);

/// The six joints of one state in the lanes of one SIMD value: the scalar laws evaluate their
/// per-joint functions once over this type instead of six times over `f64`, with the same
/// per-lane operations (and bits) as a batch of states evaluating joint i over `f64x4`/`f64x8`.
///
/// Eight f64 lanes held as two AVX2-wide halves ([`JointLanes`]), not one AVX-512 register: on
/// this Xeon the 512-bit instructions lower the core's clock for the whole scalar loop around
/// them (measured: the single-run closed loop was 8 % slower with the joints in one `f64x8`).
pub type Joints = JointLanes;

/// Eight f64 lanes as two `wide::f64x4` halves (lanes 0–3, 4–7); every operation is the
/// `f64x4` operation on each half. See [`Joints`].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct JointLanes([wide::f64x4; 2]);

/// A lane mask of [`JointLanes`].
#[derive(Clone, Copy, Debug)]
pub struct JointMask([wide::f64x4; 2]);

impl BitAnd for JointMask {
    type Output = Self;
    #[inline(always)]
    fn bitand(self, o: Self) -> Self {
        JointMask([self.0[0] & o.0[0], self.0[1] & o.0[1]])
    }
}

impl BitOr for JointMask {
    type Output = Self;
    #[inline(always)]
    fn bitor(self, o: Self) -> Self {
        JointMask([self.0[0] | o.0[0], self.0[1] | o.0[1]])
    }
}

/// `impl $op for JointLanes` half by half.
macro_rules! joint_lanes_op {
    ($trait:ident, $method:ident) => {
        impl core::ops::$trait for JointLanes {
            type Output = Self;
            #[inline(always)]
            fn $method(self, o: Self) -> Self {
                JointLanes([self.0[0].$method(o.0[0]), self.0[1].$method(o.0[1])])
            }
        }
    };
}
joint_lanes_op!(Add, add);
joint_lanes_op!(Sub, sub);
joint_lanes_op!(Mul, mul);
joint_lanes_op!(Div, div);

impl core::ops::Neg for JointLanes {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        JointLanes([-self.0[0], -self.0[1]])
    }
}

impl JointLanes {
    #[inline(always)]
    fn map(self, f: impl Fn(wide::f64x4) -> wide::f64x4) -> Self {
        JointLanes([f(self.0[0]), f(self.0[1])])
    }
    #[inline(always)]
    fn zip(self, o: Self, f: impl Fn(wide::f64x4, wide::f64x4) -> wide::f64x4) -> Self {
        JointLanes([f(self.0[0], o.0[0]), f(self.0[1], o.0[1])])
    }
    #[inline(always)]
    fn mask(self, o: Self, f: impl Fn(wide::f64x4, wide::f64x4) -> wide::f64x4) -> JointMask {
        JointMask([f(self.0[0], o.0[0]), f(self.0[1], o.0[1])])
    }
}

impl Real for JointLanes {
    #[inline(always)]
    fn lit(x: f64) -> Self {
        JointLanes([wide::f64x4::splat(x); 2])
    }
    #[inline(always)]
    fn sin_cos(self) -> (Self, Self) {
        let (s0, c0) = Real::sin_cos(self.0[0]);
        let (s1, c1) = Real::sin_cos(self.0[1]);
        (JointLanes([s0, s1]), JointLanes([c0, c1]))
    }
    #[inline(always)]
    fn sin_cos6(x: &[Self; 6]) -> ([Self; 6], [Self; 6]) {
        let (s0, c0) = <wide::f64x4 as Real>::sin_cos6(&x.map(|v| v.0[0]));
        let (s1, c1) = <wide::f64x4 as Real>::sin_cos6(&x.map(|v| v.0[1]));
        (
            std::array::from_fn(|i| JointLanes([s0[i], s1[i]])),
            std::array::from_fn(|i| JointLanes([c0[i], c1[i]])),
        )
    }
    #[inline(always)]
    fn tanh(self) -> Self {
        self.map(Real::tanh)
    }
}

impl Lane for JointLanes {
    type Mask = JointMask;
    const LANES: usize = 8;

    #[inline(always)]
    fn abs(self) -> Self {
        self.map(Lane::abs)
    }
    #[inline(always)]
    fn min(self, other: Self) -> Self {
        self.zip(other, Lane::min)
    }
    #[inline(always)]
    fn max(self, other: Self) -> Self {
        self.zip(other, Lane::max)
    }
    #[inline(always)]
    fn floor(self) -> Self {
        self.map(Lane::floor)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        self.map(Lane::sqrt)
    }
    #[inline(always)]
    fn copysign(self, sign: Self) -> Self {
        self.zip(sign, Lane::copysign)
    }
    #[inline(always)]
    fn lt(self, other: Self) -> JointMask {
        self.mask(other, Lane::lt)
    }
    #[inline(always)]
    fn gt(self, other: Self) -> JointMask {
        self.mask(other, Lane::gt)
    }
    #[inline(always)]
    fn eq(self, other: Self) -> JointMask {
        self.mask(other, Lane::eq)
    }
    #[inline(always)]
    fn select(mask: JointMask, then: Self, otherwise: Self) -> Self {
        JointLanes([
            Lane::select(mask.0[0], then.0[0], otherwise.0[0]),
            Lane::select(mask.0[1], then.0[1], otherwise.0[1]),
        ])
    }
    #[inline(always)]
    fn pow2_of_integer(k: Self) -> Self {
        k.map(Lane::pow2_of_integer)
    }
    #[inline(always)]
    fn exponent_and_mantissa(self) -> (Self, Self) {
        let (e0, m0) = self.0[0].exponent_and_mantissa();
        let (e1, m1) = self.0[1].exponent_and_mantissa();
        (JointLanes([e0, e1]), JointLanes([m0, m1]))
    }
    #[inline(always)]
    fn lane(self, k: usize) -> f64 {
        self.0[k / 4].lane(k % 4)
    }
    #[inline(always)]
    fn from_lanes(mut f: impl FnMut(usize) -> f64) -> Self {
        let lanes: [f64; 8] = std::array::from_fn(&mut f);
        JointLanes([
            wide::f64x4::new([lanes[0], lanes[1], lanes[2], lanes[3]]),
            wide::f64x4::new([lanes[4], lanes[5], lanes[6], lanes[7]]),
        ])
    }
    #[inline(always)]
    fn mask_bits(mask: JointMask) -> u32 {
        mask.0[0].to_bitmask() | (mask.0[1].to_bitmask() << 4)
    }
}

/// `x` in lanes 0–5 of a [`Joints`]; lanes 6 and 7 repeat joint 1 (a valid value of every
/// parameter and input, so the unused lanes never compute on garbage).
#[inline(always)]
pub fn joints(x: &[f64; crate::DOF]) -> Joints {
    JointLanes([
        wide::f64x4::new([x[0], x[1], x[2], x[3]]),
        wide::f64x4::new([x[4], x[5], x[0], x[0]]),
    ])
}

/// Lanes 0–5 of a [`Joints`].
#[inline(always)]
pub fn joint_array(v: Joints) -> [f64; crate::DOF] {
    let (a, b) = (v.0[0].as_array(), v.0[1].as_array());
    [a[0], a[1], a[2], a[3], b[0], b[1]]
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

#[cfg(test)]
mod tests {
    use super::*;

    /// Lane k of `0, 1, 2, …` against `threshold`: the mask of `k < threshold`.
    fn below<T: Lane>(threshold: f64) -> u32 {
        T::mask_bits(T::from_lanes(|k| k as f64).lt(T::lit(threshold)))
    }

    #[test]
    fn mask_bits_set_bit_k_for_a_true_lane_k() {
        for threshold in 0..=9 {
            let t = f64::from(threshold);
            // lanes 0 … threshold − 1 are below it
            let expected = |lanes: u32| (1u32 << threshold.min(lanes)) - 1;
            assert_eq!(below::<f64>(t), expected(1), "f64, {t}");
            assert_eq!(below::<wide::f64x4>(t), expected(4), "f64x4, {t}");
            assert_eq!(below::<wide::f64x8>(t), expected(8), "f64x8, {t}");
            assert_eq!(below::<JointLanes>(t), expected(8), "JointLanes, {t}");
        }
        // NaN compares false in every lane
        let nan = wide::f64x8::splat(f64::NAN);
        assert_eq!(<wide::f64x8 as Lane>::mask_bits(nan.eq(nan)), 0);
    }
}
