//! The [`Varying`] trait: what a rasterizer interpolates across a triangle.

use glam::{Vec2, Vec3, Vec4};

/// A per-vertex attribute the rasterizer can interpolate: anything with a
/// weighted sum of three values.
///
/// The weights always sum to one (up to rounding) and are non-negative inside
/// a triangle. Implementations must be pure (the same inputs give the same
/// bits), so that output is identical for any thread count.
pub trait Varying: Copy + Send + Sync {
    /// `values[0] * weights[0] + values[1] * weights[1] + values[2] * weights[2]`.
    fn weighted_sum(values: [Self; 3], weights: [f32; 3]) -> Self;
}

impl Varying for () {
    #[inline(always)]
    fn weighted_sum(_values: [Self; 3], _weights: [f32; 3]) -> Self {}
}

impl Varying for f32 {
    #[inline(always)]
    fn weighted_sum(values: [Self; 3], weights: [f32; 3]) -> Self {
        values[0] * weights[0] + values[1] * weights[1] + values[2] * weights[2]
    }
}

macro_rules! impl_vec {
    ($($t:ty),*) => {$(
        impl Varying for $t {
            #[inline(always)]
            fn weighted_sum(values: [Self; 3], weights: [f32; 3]) -> Self {
                values[0] * weights[0] + values[1] * weights[1] + values[2] * weights[2]
            }
        }
    )*};
}
impl_vec!(Vec2, Vec3, Vec4);

impl<const N: usize> Varying for [f32; N] {
    #[inline(always)]
    fn weighted_sum(values: [Self; 3], weights: [f32; 3]) -> Self {
        let mut out = [0.0; N];
        for i in 0..N {
            out[i] =
                values[0][i] * weights[0] + values[1][i] * weights[1] + values[2][i] * weights[2];
        }
        out
    }
}

macro_rules! impl_tuple {
    ($(($($name:ident . $idx:tt),+)),*) => {$(
        impl<$($name: Varying),+> Varying for ($($name,)+) {
            #[inline(always)]
            fn weighted_sum(values: [Self; 3], weights: [f32; 3]) -> Self {
                ($($name::weighted_sum([values[0].$idx, values[1].$idx, values[2].$idx], weights),)+)
            }
        }
    )*};
}
impl_tuple!((A.0), (A.0, B.1), (A.0, B.1, C.2), (A.0, B.1, C.2, D.3));

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn weighted_sums_match_by_hand() {
        let w = [0.25, 0.25, 0.5];
        assert_eq!(f32::weighted_sum([4.0, 8.0, 2.0], w), 4.0);
        assert_eq!(
            Vec3::weighted_sum([Vec3::X, Vec3::Y, Vec3::Z], w),
            Vec3::new(0.25, 0.25, 0.5)
        );
        assert_eq!(
            <[f32; 2]>::weighted_sum([[1.0, 0.0], [0.0, 1.0], [2.0, 2.0]], w),
            [1.25, 1.25]
        );
        let t =
            <(f32, Vec2)>::weighted_sum([(1.0, Vec2::ONE), (1.0, Vec2::ZERO), (1.0, Vec2::X)], w);
        assert_eq!(t, (1.0, Vec2::new(0.75, 0.25)));
    }
}
