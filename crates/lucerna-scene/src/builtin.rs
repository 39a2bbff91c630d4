//! Built-in shapes: `model = "builtin:<name>"` in a scene file, or
//! `builtin:<name>` in place of a file name.
//!
//! | name | parameters (default) | triangles |
//! |---|---|---|
//! | `uv_sphere` | `radius` (1), `slices` (48, 3..=4096), `stacks` (24, 2..=4096) | 2·slices·(stacks−1) |
//! | `icosphere` | `radius` (1), `level` (3, 0..=8) | 20·4^level |
//! | `torus` | `major_radius` (1), `minor_radius` (0.35), `major_segments` (64, 3..=4096), `minor_segments` (32, 3..=4096) | 2·major·minor |
//! | `ellipsoid` | `semi_axes` ([1, 0.75, 0.5]), `slices` (48), `stacks` (24) | as `uv_sphere` |
//! | `cube` | `size` (2, the edge length) | 12 |
//! | `plane` | `size` (4), `subdivisions` (1, 1..=4096) | 2·subdivisions² |
//! | `jittered_sphere` | `cells` (16, 3..=2048), `jitter` (0.35, 0..=0.49 cell), `seed` (0x6c756365726e6131) | 4·cells·(cells−1) |
//!
//! Every shape is centred on the origin (the plane lies in y = 0 facing +y)
//! and carries exact analytic normals, except `jittered_sphere`: the unit
//! lat-long sphere of the normals protocol (accuracy.md §1) with every vertex
//! moved by up to ±`jitter` cells and put back on the sphere, which makes
//! slivers; it comes **without** normals, so the scene's `[normals]`
//! weighting computes them (the failure-mode catalogue's item 6). Lengths must be finite and positive,
//! and a shape may have at most 2²⁴ (16,777,216) triangles.

use glam::Vec3;
use lucerna_mesh::{Mesh, shapes};

/// The built-in shapes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Shape {
    UvSphere,
    Icosphere,
    Torus,
    Ellipsoid,
    Cube,
    Plane,
    JitteredSphere,
}

/// Every shape, in documentation order.
pub(crate) const SHAPES: [Shape; 7] = [
    Shape::UvSphere,
    Shape::Icosphere,
    Shape::Torus,
    Shape::Ellipsoid,
    Shape::Cube,
    Shape::Plane,
    Shape::JitteredSphere,
];

impl Shape {
    /// The name after `builtin:`.
    pub(crate) fn name(self) -> &'static str {
        match self {
            Shape::UvSphere => "uv_sphere",
            Shape::Icosphere => "icosphere",
            Shape::Torus => "torus",
            Shape::Ellipsoid => "ellipsoid",
            Shape::Cube => "cube",
            Shape::Plane => "plane",
            Shape::JitteredSphere => "jittered_sphere",
        }
    }

    /// The shape called `name`.
    pub(crate) fn from_name(name: &str) -> Option<Shape> {
        SHAPES.into_iter().find(|s| s.name() == name)
    }

    /// The parameters this shape takes.
    pub(crate) fn parameters(self) -> &'static [&'static str] {
        match self {
            Shape::UvSphere => &["radius", "slices", "stacks"],
            Shape::Icosphere => &["radius", "level"],
            Shape::Torus => &[
                "major_radius",
                "minor_radius",
                "major_segments",
                "minor_segments",
            ],
            Shape::Ellipsoid => &["semi_axes", "slices", "stacks"],
            Shape::Cube => &["size"],
            Shape::Plane => &["size", "subdivisions"],
            Shape::JitteredSphere => &["cells", "jitter", "seed"],
        }
    }

    /// "uv_sphere, icosphere, ..." for messages.
    pub(crate) fn list() -> String {
        SHAPES.map(Shape::name).join(", ")
    }
}

/// Parameter values as given (absent = default).
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct ShapeParameters {
    pub radius: Option<f32>,
    pub slices: Option<u32>,
    pub stacks: Option<u32>,
    pub level: Option<u32>,
    pub major_radius: Option<f32>,
    pub minor_radius: Option<f32>,
    pub major_segments: Option<u32>,
    pub minor_segments: Option<u32>,
    pub semi_axes: Option<[f32; 3]>,
    pub size: Option<f32>,
    pub subdivisions: Option<u32>,
    pub cells: Option<u32>,
    pub jitter: Option<f32>,
    pub seed: Option<u64>,
}

/// A parameter out of range: its name and the problem.
pub(crate) type ParameterError = (&'static str, String);

fn length(name: &'static str, value: Option<f32>, default: f32) -> Result<f32, ParameterError> {
    let v = value.unwrap_or(default);
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err((name, format!("{name} must be finite and positive, got {v}")))
    }
}

fn count(
    name: &'static str,
    value: Option<u32>,
    default: u32,
    range: std::ops::RangeInclusive<u32>,
) -> Result<u32, ParameterError> {
    let v = value.unwrap_or(default);
    if range.contains(&v) {
        Ok(v)
    } else {
        Err((
            name,
            format!(
                "{name} must lie in {}..={}, got {v}",
                range.start(),
                range.end()
            ),
        ))
    }
}

/// A shape with every parameter checked and defaulted.
#[derive(Clone, Copy, Debug)]
enum Resolved {
    UvSphere(f32, u32, u32),
    Icosphere(f32, u32),
    Torus(f32, f32, u32, u32),
    Ellipsoid(Vec3, u32, u32),
    Cube(f32),
    Plane(f32, u32),
    JitteredSphere(u32, f32, u64),
}

fn resolve(shape: Shape, p: &ShapeParameters) -> Result<Resolved, ParameterError> {
    let resolved = resolve_parameters(shape, p)?;
    let (triangles, parameter) = resolved.triangles();
    if triangles > MAX_BUILTIN_TRIANGLES {
        return Err((
            parameter,
            format!(
                "builtin:{} would have {triangles} triangles, over the limit of {MAX_BUILTIN_TRIANGLES}",
                shape.name()
            ),
        ));
    }
    Ok(resolved)
}

fn resolve_parameters(shape: Shape, p: &ShapeParameters) -> Result<Resolved, ParameterError> {
    Ok(match shape {
        Shape::UvSphere => Resolved::UvSphere(
            length("radius", p.radius, 1.0)?,
            count("slices", p.slices, 48, 3..=4096)?,
            count("stacks", p.stacks, 24, 2..=4096)?,
        ),
        Shape::Icosphere => Resolved::Icosphere(
            length("radius", p.radius, 1.0)?,
            count("level", p.level, 3, 0..=8)?,
        ),
        Shape::Torus => Resolved::Torus(
            length("major_radius", p.major_radius, 1.0)?,
            length("minor_radius", p.minor_radius, 0.35)?,
            count("major_segments", p.major_segments, 64, 3..=4096)?,
            count("minor_segments", p.minor_segments, 32, 3..=4096)?,
        ),
        Shape::Ellipsoid => {
            let [x, y, z] = p.semi_axes.unwrap_or([1.0, 0.75, 0.5]);
            Resolved::Ellipsoid(
                Vec3::new(
                    length("semi_axes", Some(x), 1.0)?,
                    length("semi_axes", Some(y), 1.0)?,
                    length("semi_axes", Some(z), 1.0)?,
                ),
                count("slices", p.slices, 48, 3..=4096)?,
                count("stacks", p.stacks, 24, 2..=4096)?,
            )
        }
        Shape::Cube => Resolved::Cube(length("size", p.size, 2.0)?),
        Shape::Plane => Resolved::Plane(
            length("size", p.size, 4.0)?,
            count("subdivisions", p.subdivisions, 1, 1..=4096)?,
        ),
        Shape::JitteredSphere => {
            let jitter = p.jitter.unwrap_or(0.35);
            if !(0.0..=0.49).contains(&jitter) {
                return Err((
                    "jitter",
                    format!("jitter must lie in 0..=0.49 (cells), got {jitter}"),
                ));
            }
            Resolved::JitteredSphere(
                count("cells", p.cells, 16, 3..=2048)?,
                jitter,
                p.seed.unwrap_or(JITTER_SEED),
            )
        }
    })
}

/// The default seed of `jittered_sphere`: the one `cargo xtask normals` and
/// the failure-mode tests use ("lucerna1" in ASCII).
const JITTER_SEED: u64 = 0x6c75_6365_726e_6131;

/// Most triangles a built-in shape may have (2²⁴).
pub(crate) const MAX_BUILTIN_TRIANGLES: u64 = 1 << 24;

impl Resolved {
    /// The triangle count the shape will have, and the parameter that
    /// sets it (for the message when it is too many).
    fn triangles(self) -> (u64, &'static str) {
        let n = u64::from;
        match self {
            Resolved::UvSphere(_, slices, stacks) | Resolved::Ellipsoid(_, slices, stacks) => {
                (2 * n(slices) * (n(stacks) - 1), "slices")
            }
            Resolved::Icosphere(_, level) => (20 * 4u64.pow(level), "level"),
            Resolved::Torus(_, _, a, b) => (2 * n(a) * n(b), "major_segments"),
            Resolved::Cube(_) => (12, "size"),
            Resolved::Plane(_, s) => (2 * n(s) * n(s), "subdivisions"),
            Resolved::JitteredSphere(cells, _, _) => (4 * n(cells) * (n(cells) - 1), "cells"),
        }
    }
}

/// Checks `p` for `shape` without building anything.
pub(crate) fn build_check(shape: Shape, p: &ShapeParameters) -> Result<(), ParameterError> {
    resolve(shape, p).map(|_| ())
}

/// Builds `shape` with `p` (parameters the shape does not take are ignored
/// here; the scene parser rejects them).
pub(crate) fn build(shape: Shape, p: &ShapeParameters) -> Result<Mesh, ParameterError> {
    Ok(match resolve(shape, p)? {
        Resolved::UvSphere(r, slices, stacks) => shapes::uv_sphere(r, slices, stacks),
        Resolved::Icosphere(r, level) => shapes::icosphere(r, level),
        Resolved::Torus(major, minor, a, b) => shapes::torus(major, minor, a, b),
        Resolved::Ellipsoid(axes, slices, stacks) => shapes::ellipsoid(axes, slices, stacks),
        Resolved::Cube(size) => shapes::cube(size),
        Resolved::Plane(size, n) => shapes::plane(size, n),
        Resolved::JitteredSphere(cells, jitter, seed) => {
            shapes::grid(shapes::Surface::Sphere, cells, jitter, seed).mesh
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_defaults_build() {
        for shape in SHAPES {
            assert_eq!(Shape::from_name(shape.name()), Some(shape));
            let mesh = build(shape, &ShapeParameters::default()).unwrap();
            assert!(mesh.triangle_count() > 0, "{}", shape.name());
            // Every shape carries exact normals but the jittered sphere,
            // whose normals the scene's weighting computes.
            assert_eq!(
                mesh.normals().is_some(),
                shape != Shape::JitteredSphere,
                "{}",
                shape.name()
            );
        }
        assert_eq!(Shape::from_name("sphere"), None);
    }

    #[test]
    fn jittered_sphere_is_the_protocol_mesh_with_slivers() {
        let p = ShapeParameters::default();
        let mesh = build(Shape::JitteredSphere, &p).unwrap();
        // 4·N·(N − 1) at the default N = 16, the mesh of `xtask normals`.
        assert_eq!(mesh.triangle_count(), 960);
        let protocol = shapes::grid(shapes::Surface::Sphere, 16, 0.35, JITTER_SEED).mesh;
        assert_eq!(mesh, protocol);
        // Jitter makes slivers: some corner of 150° or more (none on the
        // regular grid, the control).
        let widest = |m: &Mesh| m.largest_corner_angles().into_iter().fold(0.0f32, f32::max);
        assert!(widest(&mesh) >= 150.0, "{}", widest(&mesh));
        let regular = ShapeParameters {
            jitter: Some(0.0),
            ..ShapeParameters::default()
        };
        let regular = build(Shape::JitteredSphere, &regular).unwrap();
        assert!(widest(&regular) < 150.0, "{}", widest(&regular));
        let bad = ShapeParameters {
            jitter: Some(0.5),
            ..ShapeParameters::default()
        };
        assert_eq!(build(Shape::JitteredSphere, &bad).unwrap_err().0, "jitter");
    }

    #[test]
    fn counts_follow_the_documented_formulas() {
        let p = ShapeParameters {
            slices: Some(24),
            stacks: Some(12),
            ..ShapeParameters::default()
        };
        assert_eq!(build(Shape::UvSphere, &p).unwrap().triangle_count(), 528);
        let p = ShapeParameters {
            level: Some(2),
            ..ShapeParameters::default()
        };
        assert_eq!(build(Shape::Icosphere, &p).unwrap().triangle_count(), 320);
        assert_eq!(build(Shape::Cube, &p).unwrap().triangle_count(), 12);
    }

    #[test]
    fn out_of_range_parameters_are_named() {
        let p = ShapeParameters {
            level: Some(9),
            ..ShapeParameters::default()
        };
        let (name, message) = build(Shape::Icosphere, &p).unwrap_err();
        assert_eq!(name, "level");
        assert_eq!(message, "level must lie in 0..=8, got 9");
        let p = ShapeParameters {
            radius: Some(-1.0),
            ..ShapeParameters::default()
        };
        assert_eq!(build(Shape::UvSphere, &p).unwrap_err().0, "radius");
        let p = ShapeParameters {
            semi_axes: Some([1.0, f32::NAN, 1.0]),
            ..ShapeParameters::default()
        };
        assert_eq!(build(Shape::Ellipsoid, &p).unwrap_err().0, "semi_axes");
        let p = ShapeParameters {
            slices: Some(4096),
            stacks: Some(4096),
            ..ShapeParameters::default()
        };
        let (name, message) = build(Shape::UvSphere, &p).unwrap_err();
        assert_eq!(name, "slices");
        assert_eq!(
            message,
            "builtin:uv_sphere would have 33546240 triangles, over the limit of 16777216"
        );
        // The anchors' 1M-triangle sphere is allowed.
        let p = ShapeParameters {
            slices: Some(1000),
            stacks: Some(501),
            ..ShapeParameters::default()
        };
        assert!(build_check(Shape::UvSphere, &p).is_ok());
    }
}
