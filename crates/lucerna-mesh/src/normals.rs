//! Smooth vertex normals: [`Weighting`] and [`Mesh::vertex_normals`].

use glam::Vec3;

use crate::mesh::{Mesh, face_cross, robust_normalize, triangle};

/// How the normals of the faces around a vertex are weighted in its smooth
/// normal. Each weighting sums, over the triangles around the vertex,
/// `weight × face normal` and normalises the sum.
///
/// The default is [`Weighting::Max`]: on this crate's measurement
/// (`cargo xtask normals`, see the crate docs) it is exact on spheres,
/// regular or jittered, the most accurate off the sphere, bounded on the
/// slivers of jittered meshes, needs no trigonometry, and is tied for the
/// second-fastest.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Weighting {
    /// Every face counts the same (Gouraud 1971, the plain mean of the seed).
    /// Depends on how a surface is triangulated.
    Uniform,
    /// Weight = triangle area (the unnormalised cross products summed).
    /// Robust on slivers, biased by tessellation.
    Area,
    /// Weight = the triangle's angle at the vertex (Thürmer & Wüthrich 1998):
    /// independent of how a planar polygon is triangulated. Gives slivers'
    /// near-180° apex corners the largest weight.
    Angle,
    /// Weight = `sin α / (|e₁| |e₂|)` for the corner angle α between edges
    /// e₁ and e₂, i.e. the sum of `(e₁ × e₂) / (|e₁|² |e₂|²)` (Max 1999).
    /// Exact whenever the vertex and its one-ring lie on a common sphere.
    ///
    /// With a fold guard: the weights grow as edges shrink, so on a folded
    /// fan (a triangle whose normal points against the others, common in
    /// jittered or badly triangulated meshes) a folded sliver can turn the
    /// normal around (173° on a jittered ellipsoid, see the crate docs).
    /// Where the Max normal is more than 10° from the area-weighted normal
    /// *and* some triangle of the fan faces against the area-weighted
    /// normal, those folded triangles are left out of the Max sum. Fans
    /// without folded triangles (the cube corner, every sphere mesh
    /// measured) are untouched, so exactness on spheres is kept.
    #[default]
    Max,
}

impl Weighting {
    /// Every weighting, in declaration order.
    pub const ALL: [Weighting; 4] = [
        Weighting::Uniform,
        Weighting::Area,
        Weighting::Angle,
        Weighting::Max,
    ];

    /// A short lower-case name: `uniform`, `area`, `angle`, `max`.
    pub fn name(self) -> &'static str {
        match self {
            Weighting::Uniform => "uniform",
            Weighting::Area => "area",
            Weighting::Angle => "angle",
            Weighting::Max => "max",
        }
    }
}

/// The weighted normal contributions of one triangle to its three corners,
/// from its corner positions. All zero for a degenerate triangle.
#[inline(always)]
pub(crate) fn corner_contributions(weighting: Weighting, a: Vec3, b: Vec3, c: Vec3) -> [Vec3; 3] {
    let cross = face_cross(a, b, c);
    match weighting {
        Weighting::Area => [cross; 3],
        Weighting::Uniform => {
            let n = robust_normalize(cross);
            [n; 3]
        }
        Weighting::Angle => {
            let ab = b - a;
            let bc = c - b;
            let ca = a - c;
            let length = cross.length();
            if length > 0.0 && length.is_finite() {
                let n = cross / length;
                // atan2(|e1 × e2|, e1 · e2) is accurate at every angle,
                // where acos of a rounded cosine is not near 0° and 180°.
                let at_a = length.atan2(-ab.dot(ca));
                let at_b = length.atan2(-bc.dot(ab));
                let at_c = length.atan2(-ca.dot(bc));
                [n * at_a, n * at_b, n * at_c]
            } else {
                [Vec3::ZERO; 3]
            }
        }
        Weighting::Max => {
            // Corner a has edges ab and ca: weight 1 / (|ab|² |ca|²). Divide
            // one edge at a time so that small meshes do not underflow.
            let inv_ab = (b - a).length_squared().recip();
            let inv_bc = (c - b).length_squared().recip();
            let inv_ca = (a - c).length_squared().recip();
            if cross != Vec3::ZERO && (inv_ab + inv_bc + inv_ca).is_finite() {
                [
                    cross * inv_ab * inv_ca,
                    cross * inv_bc * inv_ab,
                    cross * inv_ca * inv_bc,
                ]
            } else {
                [Vec3::ZERO; 3]
            }
        }
    }
}

/// Whether a Max sum needs the fold guard's second look, given the
/// normalised Max normal and the (unnormalised) area-weighted sum.
#[inline]
pub(crate) fn max_disagrees_with_area(max_normal: Vec3, area_sum: Vec3) -> bool {
    // max_normal · area < cos 10° · |area|, without a square root.
    let dot = max_normal.dot(area_sum);
    let length_squared = area_sum.length_squared();
    length_squared > 0.0
        && (dot <= 0.0 || dot * dot < FOLD_GUARD_COS * FOLD_GUARD_COS * length_squared)
}

/// The fold guard of [`Weighting::Max`] looks again at a fan when the Max
/// normal is more than 10° from the area-weighted normal: cos 10°.
pub(crate) const FOLD_GUARD_COS: f32 = 0.984_807_8;

impl Mesh {
    /// One smooth normal per vertex, with the mesh's own topology (no
    /// welding, no crease splitting: see
    /// [`Mesh::with_computed_normals`] for that).
    ///
    /// Every result is unit length or zero. Fallback: a vertex whose weighted
    /// sum is zero or not finite (all its triangles degenerate, or Max
    /// weights that overflow f32 on extreme scales) gets the normalised
    /// area-weighted sum instead; if that is zero too (an unused vertex, or
    /// one whose triangles all have zero area) its normal is zero.
    pub fn vertex_normals(&self, weighting: Weighting) -> Vec<Vec3> {
        if weighting == Weighting::Max {
            return self.max_vertex_normals();
        }
        let mut sums = vec![Vec3::ZERO; self.positions.len()];
        accumulate(&self.positions, &self.indices, weighting, &mut sums);
        let mut needs_fallback = false;
        for s in &mut sums {
            let n = robust_normalize(*s);
            needs_fallback |= n == Vec3::ZERO;
            *s = n;
        }
        if needs_fallback && weighting != Weighting::Area {
            let mut area = vec![Vec3::ZERO; self.positions.len()];
            accumulate(&self.positions, &self.indices, Weighting::Area, &mut area);
            for (s, a) in sums.iter_mut().zip(area) {
                if *s == Vec3::ZERO {
                    *s = robust_normalize(a);
                }
            }
        }
        sums
    }

    /// Max weighting with its fold guard (see [`Weighting::Max`]).
    ///
    /// Pass 1 sums, per vertex, the Max weights (straight into the output)
    /// and their magnitudes (one f32 beside it). Where the weights cancel
    /// (|Σ w| < 0.5 Σ |w|, a fan whose faces disagree strongly: folds) the
    /// vertex is a suspect; only then pass 2 sums the suspects' area weights,
    /// and where the Max normal is more than 10° from the area-weighted
    /// normal, pass 3 sums their Max weights again without the triangles
    /// folded against the area normal.
    ///
    /// Suspects are rare (387 of 502 681 vertices on the rough 1M-triangle
    /// height field of the bench), so passes 2 and 3 keep their state in
    /// short lists indexed by suspect rank, found through a bit set: the
    /// memory touched is the output plus 4 bytes per vertex, which is what
    /// bounds the speed on large meshes (fresh pages cost more than the
    /// arithmetic).
    fn max_vertex_normals(&self) -> Vec<Vec3> {
        let vertex_count = self.positions.len();
        let mut normals = vec![Vec3::ZERO; vertex_count];
        let mut magnitude = vec![0.0f32; vertex_count];
        for &t in &self.indices {
            let (a, b, c) = triangle(&self.positions, t);
            // corner_contributions(Max), with the weight's magnitude beside
            // it (same operations in the same order, so the same bits).
            let cross = face_cross(a, b, c);
            let inv_ab = (b - a).length_squared().recip();
            let inv_bc = (c - b).length_squared().recip();
            let inv_ca = (a - c).length_squared().recip();
            if cross != Vec3::ZERO && (inv_ab + inv_bc + inv_ca).is_finite() {
                let length = cross.length();
                let [i, j, k] = t.map(|v| v as usize);
                normals[i] += cross * inv_ab * inv_ca;
                magnitude[i] += length * inv_ab * inv_ca;
                normals[j] += cross * inv_bc * inv_ab;
                magnitude[j] += length * inv_bc * inv_ab;
                normals[k] += cross * inv_ca * inv_bc;
                magnitude[k] += length * inv_ca * inv_bc;
            }
        }
        let mut suspects: Vec<u32> = Vec::new();
        for (v, (normal, &w)) in normals.iter_mut().zip(&magnitude).enumerate() {
            let sum = *normal;
            // Also catches a zero sum (the area fallback below needs the area).
            let agrees = sum.length_squared() >= CANCELLATION_SQUARED * w * w;
            if !agrees {
                suspects.push(v as u32);
            }
            *normal = robust_normalize(sum);
        }
        drop(magnitude);
        if suspects.is_empty() {
            return normals;
        }
        // Pass 2: area-weighted sums of the suspects (by rank in `suspects`,
        // which is sorted).
        let mut is_suspect = vec![0u64; vertex_count.div_ceil(64)];
        for &v in &suspects {
            is_suspect[v as usize / 64] |= 1 << (v % 64);
        }
        let suspect_bit = |v: u32| is_suspect[v as usize / 64] & (1 << (v % 64)) != 0;
        let rank = |v: u32| suspects.binary_search(&v).ok();
        let mut area = vec![Vec3::ZERO; suspects.len()];
        let mut suspect_triangles = Vec::new();
        for &t in &self.indices {
            if !(suspect_bit(t[0]) || suspect_bit(t[1]) || suspect_bit(t[2])) {
                continue;
            }
            suspect_triangles.push(t);
            let (a, b, c) = triangle(&self.positions, t);
            let cross = face_cross(a, b, c);
            for &v in &t {
                if let Some(r) = rank(v) {
                    area[r] += cross;
                }
            }
        }
        let mut refold = vec![false; suspects.len()];
        let mut any_refold = false;
        for (r, &v) in suspects.iter().enumerate() {
            let v = v as usize;
            if normals[v] == Vec3::ZERO {
                normals[v] = robust_normalize(area[r]);
            } else {
                refold[r] = max_disagrees_with_area(normals[v], area[r]);
                any_refold |= refold[r];
            }
        }
        if !any_refold {
            return normals;
        }
        // Pass 3: Max sums without the triangles folded against the area normal.
        let mut unfolded = vec![Vec3::ZERO; suspects.len()];
        let mut any_folded = vec![false; suspects.len()];
        for &t in &suspect_triangles {
            let (a, b, c) = triangle(&self.positions, t);
            let cross = face_cross(a, b, c);
            let weights = corner_contributions(Weighting::Max, a, b, c);
            for (k, &v) in t.iter().enumerate() {
                if let Some(r) = rank(v).filter(|&r| refold[r]) {
                    if cross.dot(area[r]) >= 0.0 {
                        unfolded[r] += weights[k];
                    } else {
                        any_folded[r] = true;
                    }
                }
            }
        }
        for (r, &v) in suspects.iter().enumerate() {
            if refold[r] && any_folded[r] {
                let n = robust_normalize(unfolded[r]);
                if n != Vec3::ZERO {
                    normals[v as usize] = n;
                }
            }
        }
        normals
    }
}

/// A vertex is a fold-guard suspect when |Σ w| < 0.5 Σ |w| (squared here):
/// its weights cancel, as where a folded sliver fights the rest of the fan.
/// (The 173° fold of the crate docs has 0.14; a cube corner 0.58.)
const CANCELLATION_SQUARED: f32 = 0.25;

fn accumulate(positions: &[Vec3], indices: &[[u32; 3]], weighting: Weighting, sums: &mut [Vec3]) {
    // One monomorphic loop per weighting keeps the match out of the loop.
    fn run<const W: u8>(positions: &[Vec3], indices: &[[u32; 3]], sums: &mut [Vec3]) {
        let weighting = match W {
            0 => Weighting::Uniform,
            1 => Weighting::Area,
            2 => Weighting::Angle,
            _ => Weighting::Max,
        };
        for &t in indices {
            let (a, b, c) = triangle(positions, t);
            let [wa, wb, wc] = corner_contributions(weighting, a, b, c);
            sums[t[0] as usize] += wa;
            sums[t[1] as usize] += wb;
            sums[t[2] as usize] += wc;
        }
    }
    match weighting {
        Weighting::Uniform => run::<0>(positions, indices, sums),
        Weighting::Area => run::<1>(positions, indices, sums),
        Weighting::Angle => run::<2>(positions, indices, sums),
        Weighting::Max => run::<3>(positions, indices, sums),
    }
}
