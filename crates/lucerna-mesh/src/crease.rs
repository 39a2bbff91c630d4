//! Crease-aware normals: [`NormalOptions`] and [`Mesh::with_computed_normals`].

use glam::{Vec2, Vec3};
use rayon::prelude::*;

use crate::mesh::{Mesh, face_cross, robust_normalize, triangle};
use crate::normals::{Weighting, corner_contributions, max_disagrees_with_area};
use crate::weld::{DEFAULT_WELD_TOLERANCE, weld_ids};

/// How [`Mesh::with_computed_normals`] computes normals.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NormalOptions {
    /// How face normals are weighted around a vertex.
    pub weighting: Weighting,
    /// Faces that share an edge are smoothed together only when the angle
    /// between their normals is below this many degrees. `0` (or less, or
    /// NaN) gives flat faces, `180` (or more) smooths across every shared
    /// edge.
    pub crease_angle_deg: f32,
    /// Weld vertices within this fraction of the bounding-box diagonal
    /// before finding shared edges (`None`: use the mesh's own indices).
    pub weld_tolerance: Option<f32>,
}

impl Default for NormalOptions {
    /// The default weighting, fully smooth (180°), welding at
    /// [`DEFAULT_WELD_TOLERANCE`] (`1e-5` of the diagonal).
    fn default() -> Self {
        NormalOptions {
            weighting: Weighting::default(),
            crease_angle_deg: 180.0,
            weld_tolerance: Some(DEFAULT_WELD_TOLERANCE),
        }
    }
}

/// Whether two faces are smoothed together.
#[derive(Clone, Copy)]
enum Join {
    Never,
    Always,
    CosineAbove(f32),
}

impl Join {
    fn new(crease_angle_deg: f32) -> Join {
        if crease_angle_deg >= 180.0 {
            Join::Always
        } else if crease_angle_deg > 0.0 {
            Join::CosineAbove(crease_angle_deg.to_radians().cos())
        } else {
            Join::Never
        }
    }

    /// Whether faces with (unnormalised, non-zero) normals `a` and `b` join.
    #[inline]
    fn joins(self, a: Vec3, b: Vec3) -> bool {
        match self {
            Join::Never => false,
            Join::Always => true,
            // a·b > cos·|a||b|, in f64: the squared lengths of tiny or huge
            // cross products would under- or overflow f32.
            Join::CosineAbove(cos) => {
                let (a, b) = (a.as_dvec3(), b.as_dvec3());
                a.dot(b) > f64::from(cos) * (a.length_squared() * b.length_squared()).sqrt()
            }
        }
    }
}

/// Union–find over the corners of one fan (a handful of entries).
fn find(parent: &mut [u32], mut i: u32) -> u32 {
    while parent[i as usize] != i {
        let next = parent[parent[i as usize] as usize];
        parent[i as usize] = next;
        i = next;
    }
    i
}

impl Mesh {
    /// Replaces the normals by crease-aware smooth normals, splitting
    /// vertices exactly where creases (and texture seams) need it.
    ///
    /// 1. If `weld_tolerance` is set, vertices are welded by position (see
    ///    [`Mesh::welded`]'s tolerance rule) to find which triangles share
    ///    edges; this is for connectivity only.
    /// 2. Around every (welded) vertex, the triangles are grouped: two
    ///    triangles join when they share an edge at that vertex which is
    ///    manifold (exactly two non-degenerate triangles use it), consistently
    ///    oriented (the two triangles traverse it in opposite directions) and
    ///    whose dihedral angle (between the face normals) is under
    ///    `crease_angle_deg`. Groups are connected components across such
    ///    edges, so a crease is found by connectivity, not by position.
    /// 3. Each group gets one normal, the weighted sum of its corners'
    ///    contributions (see [`Weighting`]); fallback if that sum is zero: the
    ///    group's area-weighted sum, then the whole welded vertex's weighted
    ///    sum, then zero.
    /// 4. One output vertex per (welded vertex, group, texture coordinate):
    ///    vertices that differ in UV stay apart even inside a group. Output
    ///    vertices are ordered by welded vertex, unused vertices are dropped,
    ///    the triangles keep their order and winding.
    ///
    /// Degenerate triangles (zero area, or collapsed by welding) join no
    /// group and add nothing to their neighbours; their corners get the
    /// fallback normal.
    ///
    /// The per-triangle work and the fans run in parallel (rayon) over fixed
    /// chunks, and the chunks' output vertices are concatenated in vertex
    /// order: the result is the same, bit for bit, for any thread count.
    pub fn with_computed_normals(self, options: &NormalOptions) -> Mesh {
        let weld = match options.weld_tolerance {
            Some(tolerance) => weld_ids(&self.positions, tolerance),
            None => (0..self.positions.len() as u32).collect(),
        };
        let join = Join::new(options.crease_angle_deg);
        let triangle_count = self.indices.len();

        // Welded corners of a triangle (looked up, not stored: memory is the
        // cost here).
        let welded_of = |t: usize| self.indices[t].map(|v| weld[v as usize]);

        // Per triangle: the face cross product (zero if degenerate or
        // collapsed by welding), and the weighted contribution of each corner.
        let (face_area, contribution): (Vec<Vec3>, Vec<[Vec3; 3]>) = self
            .indices
            .par_iter()
            .with_min_len(TRIANGLES_PER_TASK)
            .enumerate()
            .map(|(index, &t)| {
                let w = welded_of(index);
                let (a, b, c) = triangle(&self.positions, t);
                let collapsed = w[0] == w[1] || w[1] == w[2] || w[2] == w[0];
                let cross = if collapsed {
                    Vec3::ZERO
                } else {
                    face_cross(a, b, c)
                };
                let corners = if cross == Vec3::ZERO {
                    [Vec3::ZERO; 3]
                } else {
                    corner_contributions(options.weighting, a, b, c)
                };
                (cross, corners)
            })
            .unzip();

        // Corners grouped by welded vertex (counting sort, corner order kept).
        let vertex_count = self.positions.len();
        let mut start = vec![0u32; vertex_count + 1];
        for t in 0..triangle_count {
            for v in welded_of(t) {
                start[v as usize + 1] += 1;
            }
        }
        for v in 0..vertex_count {
            start[v + 1] += start[v];
        }
        let mut fill = start.clone();
        let mut fan_corners = vec![0u32; triangle_count * 3];
        for t in 0..triangle_count {
            for (k, v) in welded_of(t).into_iter().enumerate() {
                fan_corners[fill[v as usize] as usize] = (3 * t + k) as u32;
                fill[v as usize] += 1;
            }
        }
        drop(fill);

        let fans = Fans {
            mesh: &self,
            weld: &weld,
            join,
            weighting: options.weighting,
            face_area: &face_area,
            contribution: &contribution,
            start: &start,
            fan_corners: &fan_corners,
        };
        let chunks: Vec<ChunkOutput> = (0..vertex_count.div_ceil(VERTICES_PER_CHUNK))
            .into_par_iter()
            .map(|chunk| {
                let first = chunk * VERTICES_PER_CHUNK;
                fans.chunk(first..(first + VERTICES_PER_CHUNK).min(vertex_count))
            })
            .collect();

        // Concatenate the chunks in vertex order; the chunk's local ids of
        // the corners are in fan_corners' order.
        let out_count: usize = chunks.iter().map(|c| c.positions.len()).sum();
        let mut positions = Vec::with_capacity(out_count);
        let mut normals = Vec::with_capacity(out_count);
        let mut uvs: Option<Vec<Vec2>> = self.uvs.as_ref().map(|_| Vec::with_capacity(out_count));
        let mut out_of_corner = vec![0u32; triangle_count * 3];
        let mut corner_position = 0;
        for chunk in chunks {
            let offset = positions.len() as u32;
            for &local in &chunk.local_ids {
                out_of_corner[fan_corners[corner_position] as usize] = offset + local;
                corner_position += 1;
            }
            positions.extend_from_slice(&chunk.positions);
            normals.extend_from_slice(&chunk.normals);
            if let Some(out) = uvs.as_mut() {
                out.extend_from_slice(&chunk.uvs);
            }
        }
        let indices = out_of_corner
            .chunks_exact(3)
            .map(|c| [c[0], c[1], c[2]])
            .collect();
        Mesh {
            positions,
            indices,
            normals: Some(normals),
            uvs,
        }
    }
}

/// Triangles per rayon task in the per-triangle pass.
const TRIANGLES_PER_TASK: usize = 1 << 14;
/// Welded vertices per chunk of fans: fixed, so the chunking (and the
/// result) does not depend on the thread count.
const VERTICES_PER_CHUNK: usize = 1 << 13;

/// In a packed neighbour entry: the bit saying the other vertex is the
/// corner's `next`, and the mask of the corner's index in its fan (a fan of
/// 2³¹ corners would need 24 GiB of indices at one vertex).
const NEXT_BIT: u64 = 1 << 31;
const LOCAL_MASK: u64 = NEXT_BIT - 1;

/// What the fans of [`Mesh::with_computed_normals`] read.
struct Fans<'a> {
    mesh: &'a Mesh,
    weld: &'a [u32],
    join: Join,
    weighting: Weighting,
    face_area: &'a [Vec3],
    contribution: &'a [[Vec3; 3]],
    start: &'a [u32],
    fan_corners: &'a [u32],
}

/// The output vertices of one chunk of welded vertices, numbered from 0,
/// and the local output id of every corner of its fans, in `fan_corners`
/// order.
struct ChunkOutput {
    positions: Vec<Vec3>,
    normals: Vec<Vec3>,
    uvs: Vec<Vec2>,
    local_ids: Vec<u32>,
}

impl Fans<'_> {
    fn welded_of(&self, t: usize) -> [u32; 3] {
        self.mesh.indices[t].map(|v| self.weld[v as usize])
    }

    fn contribution_of(&self, corner: u32) -> Vec3 {
        self.contribution[corner as usize / 3][corner as usize % 3]
    }

    /// Groups, normals and output vertices of the fans of `vertices`.
    fn chunk(&self, vertices: core::ops::Range<usize>) -> ChunkOutput {
        let corners = self.start[vertices.end] - self.start[vertices.start];
        let mut out = ChunkOutput {
            positions: Vec::new(),
            normals: Vec::new(),
            uvs: Vec::new(),
            local_ids: vec![0; corners as usize],
        };
        let base = self.start[vertices.start] as usize;
        // Scratch buffers reused across fans.
        let mut parent: Vec<u32> = Vec::new();
        let mut root_of: Vec<usize> = Vec::new();
        let mut neighbours: Vec<u64> = Vec::new();
        let mut group_sum: Vec<Vec3> = Vec::new();
        let mut group_area: Vec<Vec3> = Vec::new();
        let mut out_for_root: Vec<(u32, u64)> = Vec::new();
        let mut seams: Vec<(usize, u64, u32)> = Vec::new();
        let mesh = self.mesh;
        let face_area = self.face_area;
        for v in vertices {
            let range = self.start[v] as usize..self.start[v + 1] as usize;
            let fan = &self.fan_corners[range.clone()];
            if fan.is_empty() {
                continue;
            }
            parent.clear();
            parent.extend(0..fan.len() as u32);
            // (other vertex, is it the corner's `next`, local corner) for
            // every edge leaving v in a non-degenerate triangle, packed into
            // one u64 (other << 32 | next << 31 | local) so that sorting
            // compares plain integers, in the order of the tuple.
            neighbours.clear();
            for (local, &corner) in fan.iter().enumerate() {
                let t = corner as usize / 3;
                if face_area[t] == Vec3::ZERO {
                    continue;
                }
                let k = corner as usize % 3;
                let w = self.welded_of(t);
                let local = local as u64 & LOCAL_MASK;
                neighbours.push((u64::from(w[(k + 1) % 3]) << 32) | NEXT_BIT | local);
                neighbours.push((u64::from(w[(k + 2) % 3]) << 32) | local);
            }
            neighbours.sort_unstable();
            for run in neighbours.chunk_by(|a, b| a >> 32 == b >> 32) {
                // Manifold and consistently oriented: one triangle has the
                // edge as v→x, the other as x→v.
                if let [previous, next] = *run
                    && previous & NEXT_BIT == 0
                    && next & NEXT_BIT != 0
                {
                    let (i, j) = ((previous & LOCAL_MASK) as u32, (next & LOCAL_MASK) as u32);
                    let ti = fan[i as usize] as usize / 3;
                    let tj = fan[j as usize] as usize / 3;
                    if self.join.joins(face_area[ti], face_area[tj]) {
                        let (ri, rj) = (find(&mut parent, i), find(&mut parent, j));
                        parent[ri.max(rj) as usize] = ri.min(rj);
                    }
                }
            }
            // Every corner's group root, found once.
            root_of.clear();
            for local in 0..fan.len() as u32 {
                let root = find(&mut parent, local);
                root_of.push(root as usize);
            }
            // Sum each group (indexed by its root).
            group_sum.clear();
            group_sum.resize(fan.len(), Vec3::ZERO);
            group_area.clear();
            group_area.resize(fan.len(), Vec3::ZERO);
            let mut fan_sum = Vec3::ZERO;
            for (local, &corner) in fan.iter().enumerate() {
                let root = root_of[local];
                group_sum[root] += self.contribution_of(corner);
                group_area[root] += face_area[corner as usize / 3];
                fan_sum += self.contribution_of(corner);
            }
            let fan_normal = robust_normalize(fan_sum);
            // Normalise, with the documented fallbacks.
            for root in 0..fan.len() {
                if root_of[root] != root {
                    continue;
                }
                let mut n = robust_normalize(group_sum[root]);
                if self.weighting == Weighting::Max
                    && n != Vec3::ZERO
                    && max_disagrees_with_area(n, group_area[root])
                {
                    // The fold guard of Weighting::Max: leave out triangles
                    // folded against the group's area normal.
                    let mut unfolded = Vec3::ZERO;
                    let mut any_folded = false;
                    for (local, &corner) in fan.iter().enumerate() {
                        if root_of[local] == root {
                            if face_area[corner as usize / 3].dot(group_area[root]) >= 0.0 {
                                unfolded += self.contribution_of(corner);
                            } else {
                                any_folded = true;
                            }
                        }
                    }
                    let unfolded = robust_normalize(unfolded);
                    if any_folded && unfolded != Vec3::ZERO {
                        n = unfolded;
                    }
                }
                if n == Vec3::ZERO {
                    let mut area = Vec3::ZERO;
                    for (local, &corner) in fan.iter().enumerate() {
                        if root_of[local] == root {
                            let t = mesh.indices[corner as usize / 3];
                            let (a, b, c) = triangle(&mesh.positions, t);
                            area += face_cross(a, b, c);
                        }
                    }
                    n = robust_normalize(area);
                }
                if n == Vec3::ZERO {
                    n = fan_normal;
                }
                group_sum[root] = n;
            }
            // One output vertex per (group, uv): the first uv of a group is
            // kept per root, further ones (UV seams) in a short list.
            out_for_root.clear();
            out_for_root.resize(fan.len(), (u32::MAX, 0));
            seams.clear();
            for (local, &corner) in fan.iter().enumerate() {
                let root = root_of[local];
                let original = mesh.indices[corner as usize / 3][corner as usize % 3] as usize;
                let uv = mesh.uvs.as_ref().map(|uvs| uvs[original]);
                let bits = uv.map_or(0u64, |uv| {
                    let uv = uv + Vec2::ZERO;
                    (u64::from(uv.x.to_bits()) << 32) | u64::from(uv.y.to_bits())
                });
                let (first_id, first_bits) = out_for_root[root];
                let existing = if first_id == u32::MAX {
                    None
                } else if first_bits == bits {
                    Some(first_id)
                } else {
                    seams
                        .iter()
                        .find(|&&(r, b, _)| r == root && b == bits)
                        .map(|&(_, _, id)| id)
                };
                let id = existing.unwrap_or_else(|| {
                    let id = out.positions.len() as u32;
                    out.positions.push(mesh.positions[v]);
                    out.normals.push(group_sum[root]);
                    if let Some(uv) = uv {
                        out.uvs.push(uv);
                    }
                    if first_id == u32::MAX {
                        out_for_root[root] = (id, bits);
                    } else {
                        seams.push((root, bits, id));
                    }
                    id
                });
                out.local_ids[range.start - base + local] = id;
            }
        }
        out
    }
}
