//! Selecting a glTF file's camera: `[camera] gltf = "NAME"` or
//! `gltf = INDEX` in a scene, `--camera NAME|INDEX` on the command line.

use std::fmt;
use std::path::Path;
use std::str::FromStr;

use glam::{Mat3, Mat4, Vec3};
use lucerna_shading::Camera;

use crate::SceneError;
use crate::model::NamedCamera;

/// Which camera of a glTF model to look through.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub enum GltfCamera {
    /// The first camera (in node order) with this name.
    Name(String),
    /// The camera at this index of the file's `cameras` list.
    Index(usize),
}

impl FromStr for GltfCamera {
    type Err = String;

    /// Digits only: an index; anything else non-empty: a name.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        if s.is_empty() {
            Err("a camera name or index must not be empty".to_owned())
        } else if s.bytes().all(|b| b.is_ascii_digit()) {
            s.parse()
                .map(GltfCamera::Index)
                .map_err(|_| format!("camera index {s} is too large"))
        } else {
            Ok(GltfCamera::Name(s.to_owned()))
        }
    }
}

impl fmt::Display for GltfCamera {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            GltfCamera::Name(name) => write!(f, "'{name}'"),
            GltfCamera::Index(index) => write!(f, "{index}"),
        }
    }
}

/// The camera `selector` picks from `cameras` (those of `file`, in model
/// space), moved into world space by `world_from_model`.
pub(crate) fn select(
    file: &Path,
    cameras: &[NamedCamera],
    selector: &GltfCamera,
    world_from_model: Mat4,
) -> Result<Camera, SceneError> {
    let found = cameras.iter().find(|c| match selector {
        GltfCamera::Name(name) => c.name == *name,
        GltfCamera::Index(index) => c.index == *index,
    });
    let Some(found) = found else {
        return Err(SceneError::new(
            file,
            format!("no camera {selector} in this file ({})", listing(cameras)),
        ));
    };
    match &found.camera {
        Ok(camera) => Ok(transform_camera(camera, world_from_model)),
        Err(why) => Err(SceneError::new(
            file,
            format!(
                "camera {} '{}' cannot be used: {why}",
                found.index, found.name
            ),
        )),
    }
}

/// "its cameras: 0 'Front', 1 'Side', 2 'Top' (orthographic)" or "it has no
/// cameras"; each camera once, in index order.
fn listing(cameras: &[NamedCamera]) -> String {
    let mut unique: Vec<&NamedCamera> = Vec::new();
    for c in cameras {
        if !unique.iter().any(|u| u.index == c.index) {
            unique.push(c);
        }
    }
    if unique.is_empty() {
        return "it has no cameras placed in its scene".to_owned();
    }
    unique.sort_by_key(|c| c.index);
    let items: Vec<String> = unique
        .iter()
        .map(|c| match &c.camera {
            Ok(_) => format!("{} '{}'", c.index, c.name),
            Err(why) => format!("{} '{}' (unusable: {why})", c.index, c.name),
        })
        .collect();
    format!("its cameras: {}", items.join(", "))
}

/// `camera` moved by `matrix`: eye and target as points, up as a vector,
/// near and far scaled by the matrix's mean scale (the cube root of its
/// determinant). The field of view is kept.
pub(crate) fn transform_camera(camera: &Camera, matrix: Mat4) -> Camera {
    if matrix == Mat4::IDENTITY {
        return *camera;
    }
    let k = Mat3::from_mat4(matrix).determinant().abs().cbrt();
    let k = if k.is_finite() && k > 0.0 { k } else { 1.0 };
    let eye = matrix.transform_point3(camera.eye);
    let forward = matrix
        .transform_vector3(camera.target - camera.eye)
        .normalize_or(Vec3::NEG_Z);
    Camera {
        eye,
        target: eye + forward,
        up: matrix.transform_vector3(camera.up).normalize_or(Vec3::Y),
        fov_y_degrees: camera.fov_y_degrees,
        near: camera.near * k,
        far: camera.far * k,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_digits_as_an_index_and_the_rest_as_a_name() {
        assert_eq!("2".parse(), Ok(GltfCamera::Index(2)));
        assert_eq!("Front".parse(), Ok(GltfCamera::Name("Front".to_owned())));
        assert_eq!("2b".parse(), Ok(GltfCamera::Name("2b".to_owned())));
        assert!("".parse::<GltfCamera>().is_err());
        assert!("99999999999999999999999".parse::<GltfCamera>().is_err());
    }

    #[test]
    fn a_scaled_camera_keeps_its_view_and_scales_its_depth_range() {
        let camera = Camera {
            eye: Vec3::new(0.0, 0.0, 5.0),
            target: Vec3::new(0.0, 0.0, 4.0),
            up: Vec3::Y,
            fov_y_degrees: 30.0,
            near: 0.1,
            far: 100.0,
        };
        let moved = transform_camera(
            &camera,
            Mat4::from_translation(Vec3::X) * Mat4::from_scale(Vec3::splat(2.0)),
        );
        assert_eq!(moved.eye, Vec3::new(1.0, 0.0, 10.0));
        assert_eq!(moved.target, Vec3::new(1.0, 0.0, 9.0));
        assert_eq!(moved.up, Vec3::Y);
        assert_eq!(moved.fov_y_degrees, 30.0);
        assert!((moved.near - 0.2).abs() < 1e-6 && (moved.far - 200.0).abs() < 1e-4);
    }
}
