//! [`ModelInfo`]: what `lucerna info` prints about a model or scene.

use std::path::{Path, PathBuf};

use lucerna_mesh::{Aabb, DEFAULT_WELD_TOLERANCE, Diagnostics};
use lucerna_reflection::{Light, Material};
use lucerna_shading::Camera;

use crate::LoadedScene;
use crate::model::{LoadedModel, bounds_of};

/// Facts about a model file (or a scene), for `lucerna info`.
#[derive(Clone, Debug)]
pub struct ModelInfo {
    /// The file inspected.
    pub file: PathBuf,
    /// Triangles over all objects (instances counted each time).
    pub triangles: usize,
    /// Vertices over all objects, as stored (OBJ: one per distinct
    /// (v, vt, vn) triple).
    pub vertices: usize,
    /// Bounds of every object after its node transforms, or `None` when
    /// there is no vertex.
    pub bounds: Option<Aabb>,
    /// Objects that carry vertex normals, out of [`ModelInfo::objects`].
    pub objects_with_normals: usize,
    /// Mesh diagnostics summed over the objects, as stored.
    pub diagnostics: Diagnostics,
    /// The same after welding each object's vertices by position
    /// (tolerance [`DEFAULT_WELD_TOLERANCE`] of the diagonal): the
    /// topology that smooth normals see (boundary and non-manifold edges).
    pub welded: Diagnostics,
    /// One entry per object.
    pub objects: Vec<ObjectInfo>,
    /// The file's materials as mapped to Phong (for a scene: one per
    /// object, named after it).
    pub materials: Vec<MaterialInfo>,
    /// The lights (model space for a model, world space for a scene).
    pub lights: Vec<LightInfo>,
    /// The cameras (model space for a model; a scene's own camera).
    pub cameras: Vec<CameraInfo>,
    /// Warnings, as in [`LoadedScene::notes`].
    pub notes: Vec<String>,
}

/// One object of a [`ModelInfo`].
#[derive(Clone, Debug, PartialEq)]
pub struct ObjectInfo {
    /// The object's name.
    pub name: String,
    /// Its triangles.
    pub triangles: usize,
    /// Its vertices.
    pub vertices: usize,
    /// Whether it carries vertex normals.
    pub has_normals: bool,
    /// The name of its material, if the file names one.
    pub material: Option<String>,
}

/// A named material of a [`ModelInfo`].
#[derive(Clone, Debug, PartialEq)]
pub struct MaterialInfo {
    /// The file's name for it.
    pub name: String,
    /// Its Phong values.
    pub material: Material,
}

/// A named light of a [`ModelInfo`].
#[derive(Clone, Debug, PartialEq)]
pub struct LightInfo {
    /// The file's name for it.
    pub name: String,
    /// The light.
    pub light: Light,
}

/// A named camera of a [`ModelInfo`].
#[derive(Clone, Debug, PartialEq)]
pub struct CameraInfo {
    /// Its index in the file's camera list (what `[camera] gltf = INDEX`
    /// and `--camera INDEX` select; 0 for a scene's own camera).
    pub index: usize,
    /// The file's name for it.
    pub name: String,
    /// The camera.
    pub camera: Camera,
}

fn add(a: Diagnostics, b: Diagnostics) -> Diagnostics {
    Diagnostics {
        triangles: a.triangles + b.triangles,
        vertices: a.vertices + b.vertices,
        degenerate_triangles: a.degenerate_triangles + b.degenerate_triangles,
        sliver_triangles: a.sliver_triangles + b.sliver_triangles,
        boundary_edges: a.boundary_edges + b.boundary_edges,
        non_manifold_edges: a.non_manifold_edges + b.non_manifold_edges,
        duplicate_vertices: a.duplicate_vertices + b.duplicate_vertices,
        unused_vertices: a.unused_vertices + b.unused_vertices,
    }
}

fn diagnose<'a>(
    meshes: impl Iterator<Item = &'a lucerna_mesh::Mesh>,
) -> (Diagnostics, Diagnostics) {
    meshes.fold(
        (Diagnostics::default(), Diagnostics::default()),
        |(raw, welded), mesh| {
            (
                add(raw, mesh.diagnostics()),
                add(welded, mesh.welded(DEFAULT_WELD_TOLERANCE).diagnostics()),
            )
        },
    )
}

/// Info about a model as loaded (model space, no fit, normals as in the file).
pub(crate) fn from_model(file: &Path, model: &LoadedModel) -> ModelInfo {
    let (diagnostics, welded) = diagnose(model.objects.iter().map(|o| &o.mesh));
    ModelInfo {
        file: file.to_path_buf(),
        triangles: model.objects.iter().map(|o| o.mesh.triangle_count()).sum(),
        vertices: model.objects.iter().map(|o| o.mesh.vertex_count()).sum(),
        bounds: model.bounds(),
        objects_with_normals: model
            .objects
            .iter()
            .filter(|o| o.mesh.normals().is_some())
            .count(),
        diagnostics,
        welded,
        objects: model
            .objects
            .iter()
            .map(|o| ObjectInfo {
                name: o.name.clone(),
                triangles: o.mesh.triangle_count(),
                vertices: o.mesh.vertex_count(),
                has_normals: o.mesh.normals().is_some(),
                material: o.material_name.clone(),
            })
            .collect(),
        materials: model
            .materials
            .iter()
            .map(|m| MaterialInfo {
                name: m.name.clone(),
                material: m.material,
            })
            .collect(),
        lights: model
            .lights
            .iter()
            .map(|l| LightInfo {
                name: l.name.clone(),
                light: l.light,
            })
            .collect(),
        cameras: model
            .cameras
            .iter()
            .filter_map(|c| {
                Some(CameraInfo {
                    index: c.index,
                    name: c.name.clone(),
                    camera: *c.camera.as_ref().ok()?,
                })
            })
            .collect(),
        notes: model.notes.clone(),
    }
}

/// Info about a loaded scene (world space, normals as rendered).
pub(crate) fn from_scene(file: &Path, loaded: &LoadedScene) -> ModelInfo {
    let scene = &loaded.scene;
    let (diagnostics, welded) = diagnose(scene.objects.iter().map(|o| &o.mesh));
    ModelInfo {
        file: file.to_path_buf(),
        triangles: scene.triangle_count(),
        vertices: scene.objects.iter().map(|o| o.mesh.vertex_count()).sum(),
        bounds: bounds_of(scene.objects.iter().map(|o| (&o.mesh, o.world_from_object))),
        objects_with_normals: scene
            .objects
            .iter()
            .filter(|o| o.mesh.normals().is_some())
            .count(),
        diagnostics,
        welded,
        objects: scene
            .objects
            .iter()
            .map(|o| ObjectInfo {
                name: o.name.clone(),
                triangles: o.mesh.triangle_count(),
                vertices: o.mesh.vertex_count(),
                has_normals: o.mesh.normals().is_some(),
                material: Some(o.name.clone()),
            })
            .collect(),
        materials: scene
            .objects
            .iter()
            .map(|o| MaterialInfo {
                name: o.name.clone(),
                material: o.material,
            })
            .collect(),
        lights: scene
            .lights
            .iter()
            .enumerate()
            .map(|(i, l)| LightInfo {
                name: format!("light {i}"),
                light: *l,
            })
            .collect(),
        cameras: scene
            .camera
            .iter()
            .map(|c| CameraInfo {
                index: 0,
                name: "camera".to_owned(),
                camera: *c,
            })
            .collect(),
        notes: loaded.notes.clone(),
    }
}
