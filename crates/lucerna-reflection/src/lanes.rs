//! Lanes: the model is written once, generic over [`Lanes`], and evaluated
//! either on one `f32` (the scalar [`shade()`](crate::shade())), on four at
//! once in a [`glam::Vec4`] (the 4-lane [`shade_x4`](crate::shade_x4), SSE2 on
//! x86-64) or on eight in two of them ([`Lanes8`], for
//! [`shade_x8`](crate::shade_x8)).
//!
//! Every operation here is defined so that lane `i` of the 4-lane result is
//! bit for bit the `f32` result for lane `i`'s inputs: `+ − × ÷ √` are
//! correctly rounded IEEE operations in both, `min`/`max` are the same
//! `a < b ? a : b` selection (what SSE2's `minps`/`maxps` do), and a branch of
//! the scalar code becomes a lane mask ([`Mask`]) that selects between both
//! outcomes, with the branch itself kept wherever no lane needs the other
//! side.

use core::ops::{Add, BitAnd, BitOr, Div, Mul, Neg, Not, Sub};

use glam::{BVec4A, Vec3, Vec4};

use crate::pow::{F64x4, pow_in_lobe_wide};

/// Four 3-vectors in structure-of-arrays form: lane `i` is
/// `(x[i], y[i], z[i])`.
///
/// The input and output type of [`shade_x4`](crate::shade_x4): four surface
/// points, four normals, four colours.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Vec3x4 {
    /// The four x components.
    pub x: Vec4,
    /// The four y components.
    pub y: Vec4,
    /// The four z components.
    pub z: Vec4,
}

impl Vec3x4 {
    /// The same vector in all four lanes.
    #[must_use]
    #[inline]
    pub fn splat(v: Vec3) -> Self {
        Self {
            x: Vec4::splat(v.x),
            y: Vec4::splat(v.y),
            z: Vec4::splat(v.z),
        }
    }

    /// Lane `i` is `v[i]`.
    #[must_use]
    #[inline]
    pub fn from_array(v: [Vec3; 4]) -> Self {
        Self {
            x: Vec4::new(v[0].x, v[1].x, v[2].x, v[3].x),
            y: Vec4::new(v[0].y, v[1].y, v[2].y, v[3].y),
            z: Vec4::new(v[0].z, v[1].z, v[2].z, v[3].z),
        }
    }

    /// The four lanes as vectors: the inverse of [`Vec3x4::from_array`].
    #[must_use]
    #[inline]
    pub fn to_array(self) -> [Vec3; 4] {
        [0, 1, 2, 3].map(|i| self.lane(i))
    }

    /// Lane `i` as a vector.
    ///
    /// # Panics
    /// Only when `i >= 4`.
    #[must_use]
    #[inline]
    pub fn lane(self, i: usize) -> Vec3 {
        Vec3::new(self.x[i], self.y[i], self.z[i])
    }
}

/// A per-lane truth value: `bool` for one lane, [`BVec4A`] for four.
pub(crate) trait Mask:
    Copy + BitAnd<Output = Self> + BitOr<Output = Self> + Not<Output = Self>
{
    /// `v` in every lane.
    fn splat(v: bool) -> Self;
    /// Whether any lane is set.
    fn any(self) -> bool;
}

impl Mask for bool {
    #[inline]
    fn splat(v: bool) -> Self {
        v
    }
    #[inline]
    fn any(self) -> bool {
        self
    }
}

impl Mask for BVec4A {
    #[inline]
    fn splat(v: bool) -> Self {
        BVec4A::splat(v)
    }
    #[inline]
    fn any(self) -> bool {
        BVec4A::any(self)
    }
}

/// One or four `f32` lanes with the handful of operations the model needs.
pub(crate) trait Lanes:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
{
    /// The matching per-lane truth value.
    type Mask: Mask;

    /// `v` in every lane.
    fn splat(v: f32) -> Self;
    /// Correctly rounded square root per lane.
    fn sqrt(self) -> Self;
    /// `|self|` per lane.
    fn abs(self) -> Self;
    /// `if self < other { self } else { other }` per lane (so a NaN in
    /// `self` gives `other`).
    fn min(self, other: Self) -> Self;
    /// `if self > other { self } else { other }` per lane (so a NaN in
    /// `self` gives `other`).
    fn max(self, other: Self) -> Self;
    /// `self < other` per lane (false for NaN).
    fn lt(self, other: Self) -> Self::Mask;
    /// `self <= other` per lane (false for NaN).
    fn le(self, other: Self) -> Self::Mask;
    /// `self > other` per lane (false for NaN).
    fn gt(self, other: Self) -> Self::Mask;
    /// `self >= other` per lane (false for NaN).
    fn ge(self, other: Self) -> Self::Mask;
    /// `if mask { if_true } else { if_false }` per lane.
    fn select(mask: Self::Mask, if_true: Self, if_false: Self) -> Self;
    /// The specular power per lane: `pow(self, alpha)` bit for bit
    /// where `self ∈ (zero_below(alpha), 1]` and `alpha > 0` (the lanes
    /// the model keeps; see [`pow_in_lobe_wide`]), unspecified elsewhere.
    fn lobe_pow(self, alpha: f32) -> Self;
}

impl Lanes for f32 {
    type Mask = bool;

    #[inline]
    fn splat(v: f32) -> Self {
        v
    }
    #[inline]
    fn sqrt(self) -> Self {
        f32::sqrt(self)
    }
    #[inline]
    fn abs(self) -> Self {
        f32::abs(self)
    }
    #[inline]
    fn min(self, other: Self) -> Self {
        if self < other { self } else { other }
    }
    #[inline]
    fn max(self, other: Self) -> Self {
        if self > other { self } else { other }
    }
    #[inline]
    fn lt(self, other: Self) -> bool {
        self < other
    }
    #[inline]
    fn le(self, other: Self) -> bool {
        self <= other
    }
    #[inline]
    fn gt(self, other: Self) -> bool {
        self > other
    }
    #[inline]
    fn ge(self, other: Self) -> bool {
        self >= other
    }
    #[inline]
    fn select(mask: bool, if_true: Self, if_false: Self) -> Self {
        if mask { if_true } else { if_false }
    }
    #[inline]
    fn lobe_pow(self, alpha: f32) -> Self {
        pow_in_lobe_wide(f64::from(self), f64::from(alpha)) as f32
    }
}

impl Lanes for Vec4 {
    type Mask = BVec4A;

    #[inline]
    fn splat(v: f32) -> Self {
        Vec4::splat(v)
    }
    #[inline]
    fn sqrt(self) -> Self {
        Vec4::sqrt(self)
    }
    #[inline]
    fn abs(self) -> Self {
        Vec4::abs(self)
    }
    #[inline]
    fn min(self, other: Self) -> Self {
        // Not `Vec4::min`: its NaN behaviour depends on the backend.
        Vec4::select(self.cmplt(other), self, other)
    }
    #[inline]
    fn max(self, other: Self) -> Self {
        Vec4::select(self.cmpgt(other), self, other)
    }
    #[inline]
    fn lt(self, other: Self) -> BVec4A {
        self.cmplt(other)
    }
    #[inline]
    fn le(self, other: Self) -> BVec4A {
        self.cmple(other)
    }
    #[inline]
    fn gt(self, other: Self) -> BVec4A {
        self.cmpgt(other)
    }
    #[inline]
    fn ge(self, other: Self) -> BVec4A {
        self.cmpge(other)
    }
    #[inline]
    fn select(mask: BVec4A, if_true: Self, if_false: Self) -> Self {
        Vec4::select(mask, if_true, if_false)
    }
    #[inline(always)]
    fn lobe_pow(self, alpha: f32) -> Self {
        pow_in_lobe_wide(F64x4::from_vec4(self), f64::from(alpha)).to_vec4()
    }
}

/// Eight `f32` lanes as two [`Vec4`]s (lanes `4h .. 4h + 4` in `.0[h]`):
/// every operation is the [`Vec4`] one on each half, so lane `i` is bit for
/// bit the `f32` result, and the two halves are independent chains the
/// processor can overlap.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Lanes8(pub(crate) [Vec4; 2]);

/// The truth values of [`Lanes8`], one [`BVec4A`] per half.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Mask8(pub(crate) [BVec4A; 2]);

impl BitAnd for Mask8 {
    type Output = Self;
    #[inline]
    fn bitand(self, other: Self) -> Self {
        Self([self.0[0] & other.0[0], self.0[1] & other.0[1]])
    }
}

impl BitOr for Mask8 {
    type Output = Self;
    #[inline]
    fn bitor(self, other: Self) -> Self {
        Self([self.0[0] | other.0[0], self.0[1] | other.0[1]])
    }
}

impl Not for Mask8 {
    type Output = Self;
    #[inline]
    fn not(self) -> Self {
        Self([!self.0[0], !self.0[1]])
    }
}

impl Mask for Mask8 {
    #[inline]
    fn splat(v: bool) -> Self {
        Self([BVec4A::splat(v); 2])
    }
    #[inline]
    fn any(self) -> bool {
        (self.0[0] | self.0[1]).any()
    }
}

/// A binary operator on both halves.
macro_rules! lanes8_op {
    ($trait:ident, $method:ident, $op:tt) => {
        impl $trait for Lanes8 {
            type Output = Self;
            #[inline]
            fn $method(self, other: Self) -> Self {
                Self([self.0[0] $op other.0[0], self.0[1] $op other.0[1]])
            }
        }
    };
}
lanes8_op!(Add, add, +);
lanes8_op!(Sub, sub, -);
lanes8_op!(Mul, mul, *);
lanes8_op!(Div, div, /);

impl Neg for Lanes8 {
    type Output = Self;
    #[inline]
    fn neg(self) -> Self {
        Self([-self.0[0], -self.0[1]])
    }
}

impl Lanes8 {
    /// `f` of each half.
    #[inline(always)]
    fn map(self, f: impl Fn(Vec4) -> Vec4) -> Self {
        Self([f(self.0[0]), f(self.0[1])])
    }

    /// `f` of each half's pair.
    #[inline(always)]
    fn zip(self, other: Self, f: impl Fn(Vec4, Vec4) -> Vec4) -> Self {
        Self([f(self.0[0], other.0[0]), f(self.0[1], other.0[1])])
    }

    /// `f` of each half's pair, a mask.
    #[inline(always)]
    fn compare(self, other: Self, f: impl Fn(Vec4, Vec4) -> BVec4A) -> Mask8 {
        Mask8([f(self.0[0], other.0[0]), f(self.0[1], other.0[1])])
    }
}

impl Lanes for Lanes8 {
    type Mask = Mask8;

    #[inline]
    fn splat(v: f32) -> Self {
        Self([Vec4::splat(v); 2])
    }
    #[inline]
    fn sqrt(self) -> Self {
        self.map(<Vec4 as Lanes>::sqrt)
    }
    #[inline]
    fn abs(self) -> Self {
        self.map(<Vec4 as Lanes>::abs)
    }
    #[inline]
    fn min(self, other: Self) -> Self {
        self.zip(other, <Vec4 as Lanes>::min)
    }
    #[inline]
    fn max(self, other: Self) -> Self {
        self.zip(other, <Vec4 as Lanes>::max)
    }
    #[inline]
    fn lt(self, other: Self) -> Mask8 {
        self.compare(other, <Vec4 as Lanes>::lt)
    }
    #[inline]
    fn le(self, other: Self) -> Mask8 {
        self.compare(other, <Vec4 as Lanes>::le)
    }
    #[inline]
    fn gt(self, other: Self) -> Mask8 {
        self.compare(other, <Vec4 as Lanes>::gt)
    }
    #[inline]
    fn ge(self, other: Self) -> Mask8 {
        self.compare(other, <Vec4 as Lanes>::ge)
    }
    #[inline]
    fn select(mask: Mask8, if_true: Self, if_false: Self) -> Self {
        Self([
            Vec4::select(mask.0[0], if_true.0[0], if_false.0[0]),
            Vec4::select(mask.0[1], if_true.0[1], if_false.0[1]),
        ])
    }
    #[inline(always)]
    fn lobe_pow(self, alpha: f32) -> Self {
        let [a, b] = self.0;
        Self([a.lobe_pow(alpha), b.lobe_pow(alpha)])
    }
}

/// A 3-vector of lanes: the generic counterpart of [`Vec3`] (one lane) and
/// [`Vec3x4`] (four), with the same operation order as glam's `Vec3` so the
/// one-lane case computes exactly what `Vec3` code would.
#[derive(Clone, Copy, Debug)]
pub(crate) struct V3<L> {
    pub(crate) x: L,
    pub(crate) y: L,
    pub(crate) z: L,
}

impl<L: Lanes> V3<L> {
    /// The zero vector.
    #[inline]
    pub(crate) fn zero() -> Self {
        Self::splat(Vec3::ZERO)
    }

    /// `v` in every lane.
    #[inline]
    pub(crate) fn splat(v: Vec3) -> Self {
        Self {
            x: L::splat(v.x),
            y: L::splat(v.y),
            z: L::splat(v.z),
        }
    }

    /// `x·x' + y·y' + z·z'`, summed left to right as glam does.
    #[inline]
    pub(crate) fn dot(self, other: Self) -> L {
        self.x * other.x + self.y * other.y + self.z * other.z
    }

    /// Each component times `s`.
    #[inline]
    pub(crate) fn scale(self, s: L) -> Self {
        Self {
            x: self.x * s,
            y: self.y * s,
            z: self.z * s,
        }
    }

    /// Each component divided by `s`.
    #[inline]
    pub(crate) fn div(self, s: L) -> Self {
        Self {
            x: self.x / s,
            y: self.y / s,
            z: self.z / s,
        }
    }

    /// `if mask { if_true } else { if_false }` per lane.
    #[inline]
    pub(crate) fn select(mask: L::Mask, if_true: Self, if_false: Self) -> Self {
        Self {
            x: L::select(mask, if_true.x, if_false.x),
            y: L::select(mask, if_true.y, if_false.y),
            z: L::select(mask, if_true.z, if_false.z),
        }
    }

    /// `self / |self|`, or zero where that is not finite and positive (glam's
    /// `normalize_or_zero`).
    #[inline]
    pub(crate) fn normalize_or_zero(self) -> Self {
        let rcp = L::splat(1.0) / self.dot(self).sqrt();
        let ok = rcp.lt(L::splat(f32::INFINITY)) & rcp.gt(L::splat(0.0));
        Self::select(ok, self.scale(rcp), Self::zero())
    }
}

impl<L: Lanes> Add for V3<L> {
    type Output = Self;
    #[inline]
    fn add(self, other: Self) -> Self {
        Self {
            x: self.x + other.x,
            y: self.y + other.y,
            z: self.z + other.z,
        }
    }
}

impl<L: Lanes> Sub for V3<L> {
    type Output = Self;
    #[inline]
    fn sub(self, other: Self) -> Self {
        Self {
            x: self.x - other.x,
            y: self.y - other.y,
            z: self.z - other.z,
        }
    }
}

impl From<Vec3> for V3<f32> {
    #[inline]
    fn from(v: Vec3) -> Self {
        Self {
            x: v.x,
            y: v.y,
            z: v.z,
        }
    }
}

impl From<V3<f32>> for Vec3 {
    #[inline]
    fn from(v: V3<f32>) -> Self {
        Vec3::new(v.x, v.y, v.z)
    }
}

impl From<Vec3x4> for V3<Vec4> {
    #[inline]
    fn from(v: Vec3x4) -> Self {
        Self {
            x: v.x,
            y: v.y,
            z: v.z,
        }
    }
}

impl From<V3<Vec4>> for Vec3x4 {
    #[inline]
    fn from(v: V3<Vec4>) -> Self {
        Self {
            x: v.x,
            y: v.y,
            z: v.z,
        }
    }
}

impl From<[Vec3x4; 2]> for V3<Lanes8> {
    #[inline]
    fn from(v: [Vec3x4; 2]) -> Self {
        Self {
            x: Lanes8([v[0].x, v[1].x]),
            y: Lanes8([v[0].y, v[1].y]),
            z: Lanes8([v[0].z, v[1].z]),
        }
    }
}

impl From<V3<Lanes8>> for [Vec3x4; 2] {
    #[inline]
    fn from(v: V3<Lanes8>) -> Self {
        let half = |h: usize| Vec3x4 {
            x: v.x.0[h],
            y: v.y.0[h],
            z: v.z.0[h],
        };
        [half(0), half(1)]
    }
}

/// A unit direction and a distance, per lane, from [`unit_and_length`].
#[derive(Clone, Copy, Debug)]
pub(crate) struct Direction<L: Lanes> {
    /// The unit direction, or zero where it is undefined.
    pub(crate) unit: V3<L>,
    /// The length of the offset (0 where it was too short to normalise).
    pub(crate) length: L,
    /// Where `unit` is not the zero vector (it is never zero where set).
    pub(crate) defined: L::Mask,
}

/// `(offset / |offset|, |offset|)`, robust at both ends of the f32 range:
/// `(0, 0)` where the offset is too short to normalise, and a rescaled
/// computation where `|offset|²` overflows.
#[inline]
pub(crate) fn unit_and_length<L: Lanes>(offset: V3<L>) -> Direction<L> {
    let zero = L::splat(0.0);
    let length_squared = offset.dot(offset);
    let in_range =
        length_squared.ge(L::splat(f32::MIN_POSITIVE)) & length_squared.le(L::splat(f32::MAX));
    let length = length_squared.sqrt();
    let recip = L::splat(1.0) / length;
    let mut direction = Direction {
        unit: V3::select(in_range, offset.scale(recip), V3::zero()),
        length: L::select(in_range, length, zero),
        defined: in_range,
    };
    // Neither in range nor below it: the squares overflowed (or are NaN).
    let overflowed = !(in_range | length_squared.lt(L::splat(f32::MIN_POSITIVE)));
    if overflowed.any() {
        // Scale by the largest component first.
        let scale = offset.x.abs().max(offset.y.abs()).max(offset.z.abs());
        let usable = overflowed & scale.lt(L::splat(f32::INFINITY)) & scale.gt(zero);
        let scaled = offset.div(scale);
        let scaled_length = scaled.dot(scaled).sqrt();
        direction.unit = V3::select(usable, scaled.div(scaled_length), direction.unit);
        direction.length = L::select(
            overflowed,
            L::select(usable, scale * scaled_length, L::splat(f32::INFINITY)),
            direction.length,
        );
        direction.defined = direction.defined | usable;
    }
    direction
}
