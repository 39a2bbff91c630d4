//! Scene loading for lucerna: the TOML scene format, Wavefront OBJ/MTL (via
//! tobj), glTF 2.0 (via gltf) and built-in shapes, turned into a render-ready
//! [`lucerna_shading::Scene`] plus its [`RenderOptions`].
//!
//! This crate is the only part of lucerna that reads files. It validates at
//! the edge (every error is a [`SceneError`] naming the file, and the line
//! and column where known; nothing panics on bad input), computes the
//! normals a file lacks (through `lucerna_mesh`), and places everything in
//! world space. It is **not** a renderer (that is `lucerna-shading`), it
//! does not write images (that is the `lucerna` CLI), and it does not load
//! textures (a textured material uses its colour factor, and a note says
//! so).
//!
//! Entry points: [`load`] (a `.toml` scene or a model alone), [`load_with`]
//! (the same, e.g. through a glTF camera: [`LoadOptions`]), [`load_toml_str`],
//! [`demo`] (the built-in demo scene) and [`inspect`] (what `lucerna info`
//! prints).
//!
//! # The scene format
//!
//! Every field but `model` is optional; the defaults are given below.
//! Unknown keys and wrong types are errors naming the key, line and file.
//!
//! ```toml
//! [image]
//! width = 800              # 1..=16384 (MAX_IMAGE_SIZE)
//! height = 600             # 1..=16384
//! background = [0, 0, 0]   # linear RGB
//! color = "srgb"           # "srgb" | "linear" (8-bit output encoding)
//! ssaa = 1                 # 1..=4 samples per pixel side
//!
//! [camera]                 # absent: fitted to the scene's bounds (45°, from +z)
//! eye = [0, 0, 3]          # absent: on +z of the target, far enough to see the scene
//! target = [0, 0, 0]       # absent: the centre of the scene's bounds
//! up = [0, 1, 0]
//! fov_y = 45               # degrees, vertical
//! near = 0.1               # absent: half the distance from the eye to the bounding sphere
//! far = 100                # absent: 1.5 × the distance to the far side of the bounding sphere
//! # or, instead of all of the above, one of a glTF model's own cameras:
//! # gltf = "Main"          # its name, or gltf = 0: its index in the file's cameras list
//!
//! [shading]
//! method = "phong"         # "flat" | "gouraud" | "phong"
//! specular = "reflect"     # "reflect" (the seed's r·v) | "halfway" (Blinn's n·h)
//! two_sided = false        # light back faces with the flipped normal
//! cull = "none"            # "none" | "back" | "front"
//! flat_normal = "vertex_mean"  # "vertex_mean" (the seed's rule) | "geometric"
//!
//! [normals]
//! source = "auto"          # "auto" (file normals if present, else computed) | "file" | "computed"
//! weighting = "area"       # "uniform" | "area" | "angle" | "max"; absent: lucerna_mesh's default
//! crease = 180             # degrees, 0..=180: edges sharper than this stay hard
//! weld = true              # weld vertices by position before computing (false: the file's own connectivity)
//!
//! [[object]]
//! model = "models/bunny.obj"   # required: .obj, .gltf, .glb (relative to this file) or "builtin:<shape>"
//! name = "bunny"           # absent: from the file
//! fit = false              # true: bounds centred at the origin, largest extent 2
//! translate = [0, 0, 0]
//! rotate = [0, 0, 0]       # degrees about x, then y, then z
//! scale = 1                # a number or [x, y, z]; applied first
//! # built-in shapes take parameters here, e.g. radius = 1, slices = 48 (see below)
//!
//! [object.material]        # each field overrides the file's value for every part of the model
//! ka = [0.1, 0.1, 0.1]
//! kd = [0.7, 0.5, 0.3]
//! ks = [0.5, 0.5, 0.5]
//! shininess = 32
//! emission = [0, 0, 0]
//!
//! [[light]]                # no [[light]]: the model files' lights, else the default rig
//! type = "point"           # "point" | "directional" | "spot"
//! position = [2, 2, 3]     # point, spot; absent: the camera's eye
//! direction = [0, 0, -1]   # directional, spot: where the light travels; absent: the view direction
//! ambient = [0, 0, 0]      # La
//! diffuse = [1, 1, 1]      # Ld
//! specular = [1, 1, 1]     # Ls; absent: = diffuse
//! attenuation = [1, 0, 0]  # point, spot: 1 / (a + b·d + c·d²), a > 0
//! range = 10               # point, spot; absent: no cut-off. × clamp(1 − (d/range)⁴, 0, 1)
//! inner_angle = 15         # spot: fully lit half-angle, degrees
//! outer_angle = 25         # spot: cut-off half-angle, degrees, at most 90
//! ```
//!
//! Transforms compose as `translate · rotate · scale · fit · (file's node
//! transforms)`. Built-in shapes and their parameters: see the table in the
//! README (`uv_sphere`, `icosphere`, `torus`, `ellipsoid`, `cube`, `plane`).
//!
//! # A model alone
//!
//! [`load`] of an `.obj`, `.gltf` or `.glb` file (or `builtin:<shape>`) is
//! the scene `[[object]] model = "<file>"  fit = true` with every other
//! default: a fitted camera and, unless the file brings lights, the
//! default rig ([`default_lights`]).
//!
//! # OBJ and glTF rules
//!
//! OBJ: fan triangulation, one vertex per distinct (v, vt, vn) triple, `vn`
//! normalised, Ka/Kd/Ks/Ns/Ke with [`Material::default`]'s values where
//! absent, one object per tobj model (group/object and material). A missing
//! MTL library is a warning (a note; default material), a malformed one an
//! error. glTF: see the rules for materials, lights and cameras documented
//! in the README ("glTF mapping").

#![forbid(unsafe_code)]

mod builtin;
mod camera;
mod deps;
mod error;
mod format;
mod gltf_loader;
mod info;
mod model;
mod obj;

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use glam::{Mat4, Vec3};
use lucerna_mesh::{Aabb, Mesh, NormalOptions};
use lucerna_reflection::{Light, LightKind, Material};
use lucerna_shading::{Camera, DEFAULT_FOV_Y_DEGREES, Object, RenderOptions, Scene};

pub use camera::GltfCamera;
pub use deps::referenced_files;
pub use error::SceneError;
pub use info::{CameraInfo, LightInfo, MaterialInfo, ModelInfo, ObjectInfo};

use format::{
    CameraChoice, CameraSpec, LightSpec, LightType, MaterialOverride, ModelSource, NormalSource,
    SceneSpec,
};
use model::{LoadedModel, bounds_of, fit_matrix, make_material, transform_light};

/// Largest image width or height a scene may ask for, in pixels.
pub const MAX_IMAGE_SIZE: u32 = 16384;

/// A loaded scene, ready for `lucerna_shading::render`.
#[derive(Clone, Debug)]
pub struct LoadedScene {
    /// Objects in world space (each mesh with vertex normals), lights and
    /// the camera (always `Some`: from the scene file or fitted).
    pub scene: Scene,
    /// Image size, method and the other per-frame settings from the scene
    /// file (defaults for a model alone).
    pub options: RenderOptions,
    /// User-facing warnings, e.g. "textures ignored: …".
    pub notes: Vec<String>,
    /// Sizes and timings of the load.
    pub stats: LoadStats,
}

/// What a load produced and how long it took.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LoadStats {
    /// Objects in the scene.
    pub objects: usize,
    /// Triangles over all objects.
    pub triangles: usize,
    /// Vertices over all objects (after normals were computed).
    pub vertices: usize,
    /// Lights in the scene.
    pub lights: usize,
    /// Objects whose normals were computed (rather than taken from the file
    /// or a built-in shape).
    pub computed_normals: usize,
    /// Wall time of the whole load, normals included, in milliseconds.
    pub load_ms: f64,
    /// Of that, the time spent computing normals, in milliseconds.
    pub normals_ms: f64,
}

/// Choices made when loading, on top of what the file says (the command
/// line's `--camera`).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct LoadOptions {
    /// Look through this camera of the (first) glTF model, in place of the
    /// scene's `[camera]` or the fitted camera.
    pub camera: Option<GltfCamera>,
}

/// Loads a `.toml` scene, or a model alone (`.obj`, `.gltf`, `.glb`, or
/// `builtin:<shape>`) with a fitted camera, the default lights and
/// `fit = true`.
///
/// # Errors
/// A [`SceneError`] naming the file (and line and column where known): a
/// missing or unreadable file, an unknown extension, malformed TOML, OBJ,
/// MTL or glTF, indices out of range, non-finite data, an image over
/// [`MAX_IMAGE_SIZE`], a `[camera] gltf` camera the file does not have.
pub fn load(path: &Path) -> Result<LoadedScene, SceneError> {
    load_with(path, &LoadOptions::default())
}

/// [`load`] with [`LoadOptions`]: e.g. a glTF model alone seen through one
/// of its own cameras.
///
/// # Errors
/// As [`load`]; and when `options.camera` names a camera the glTF model
/// does not have (the message lists those it has), or the scene has no
/// glTF model.
pub fn load_with(path: &Path, options: &LoadOptions) -> Result<LoadedScene, SceneError> {
    let start = Instant::now();
    let mut spec = if let Some(source) = builtin_source(path)? {
        SceneSpec::for_model(source)
    } else {
        match extension(path).as_str() {
            "toml" => {
                let text = read_text(path)?;
                format::parse_scene(&text, path)?
            }
            "obj" | "gltf" | "glb" => SceneSpec::for_model(ModelSource::File(path.to_path_buf())),
            other => return Err(unsupported(path, other)),
        }
    };
    if let Some(selector) = &options.camera {
        spec.camera = None;
        spec.gltf_camera = Some(CameraChoice {
            selector: selector.clone(),
            position: None,
        });
    }
    build(spec, path, start)
}

/// Loads a TOML scene from `source`. `origin` is the path used in messages
/// and the base for relative model paths (it need not exist).
///
/// # Errors
/// As [`load`].
pub fn load_toml_str(source: &str, origin: &Path) -> Result<LoadedScene, SceneError> {
    let start = Instant::now();
    let spec = format::parse_scene(source, origin)?;
    build(spec, origin, start)
}

/// The scene file behind [`demo`], embedded in the binary.
pub const DEMO_TOML: &str = include_str!("demo.toml");

/// The built-in demo scene: built-in shapes under coloured lights (the
/// TOML is [`DEMO_TOML`]).
#[must_use]
pub fn demo() -> LoadedScene {
    // The demo uses built-in shapes only, so it cannot meet a missing or
    // malformed file; `demo_loads` in the tests keeps it valid.
    load_toml_str(DEMO_TOML, Path::new("builtin:demo.toml"))
        .unwrap_or_else(|e| unreachable!("the built-in demo scene is invalid: {e}"))
}

/// What `lucerna info` reports about a model file (or `builtin:<shape>`,
/// or a `.toml` scene: then about the scene's objects in world space).
///
/// For a model, sizes and bounds are in the file's own space (node
/// transforms applied, no fit), and normals are reported as the file has
/// them.
///
/// # Errors
/// As [`load`].
pub fn inspect(path: &Path) -> Result<ModelInfo, SceneError> {
    if let Some(source) = builtin_source(path)? {
        return Ok(info::from_model(path, &load_source(&source, path, None)?));
    }
    match extension(path).as_str() {
        "toml" => Ok(info::from_scene(path, &load(path)?)),
        "obj" | "gltf" | "glb" => Ok(info::from_model(
            path,
            &load_source(&ModelSource::File(path.to_path_buf()), path, None)?,
        )),
        other => Err(unsupported(path, other)),
    }
}

/// The default three-light rig for a scene without lights, placed relative
/// to `camera` (so it works whatever the view): a warm key light from the
/// upper right front (`Ld = Ls = (0.85, 0.82, 0.77)`, `La = 0.08`), a cool
/// fill light from the left (`Ld = (0.22, 0.26, 0.32)`, no specular) and a
/// rim light from behind and above (`Ld = Ls = 0.45`). All three are
/// directional, so the rig does not depend on the scene's scale.
#[must_use]
pub fn default_lights(camera: &Camera) -> Vec<Light> {
    let forward = (camera.target - camera.eye).normalize_or(Vec3::NEG_Z);
    let right = forward.cross(camera.up).normalize_or(Vec3::X);
    let up = right.cross(forward);
    let back = -forward; // towards the camera
    let rig = [
        (
            0.6 * right + 0.7 * up + 0.9 * back,
            Vec3::splat(0.08),
            Vec3::new(0.85, 0.82, 0.77),
            true,
        ),
        (
            -0.9 * right + 0.1 * up + 0.5 * back,
            Vec3::ZERO,
            Vec3::new(0.22, 0.26, 0.32),
            false,
        ),
        (
            0.2 * right + 0.6 * up - 1.0 * back,
            Vec3::ZERO,
            Vec3::splat(0.45),
            true,
        ),
    ];
    rig.into_iter()
        .filter_map(|(to_light, ambient, color, specular)| {
            let specular = if specular { color } else { Vec3::ZERO };
            Light::new(
                LightKind::Directional {
                    direction: -to_light,
                },
                ambient,
                color,
                specular,
            )
            .ok()
        })
        .collect()
}

fn extension(path: &Path) -> String {
    path.extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default()
}

fn unsupported(path: &Path, extension: &str) -> SceneError {
    let what = if extension.is_empty() {
        "no file extension".to_owned()
    } else {
        format!("unsupported file type '.{extension}'")
    };
    SceneError::new(
        path,
        format!("{what} (expected .toml, .obj, .gltf, .glb or builtin:<shape>)"),
    )
}

/// `builtin:<shape>` given as a path.
fn builtin_source(path: &Path) -> Result<Option<ModelSource>, SceneError> {
    let Some(name) = path.to_str().and_then(|p| p.strip_prefix("builtin:")) else {
        return Ok(None);
    };
    match builtin::Shape::from_name(name) {
        Some(shape) => Ok(Some(ModelSource::Builtin(
            shape,
            builtin::ShapeParameters::default(),
        ))),
        None => Err(SceneError::new(
            path,
            format!(
                "unknown built-in shape '{name}' (known: {})",
                builtin::Shape::list()
            ),
        )),
    }
}

fn read_bytes(path: &Path) -> Result<Vec<u8>, SceneError> {
    std::fs::read(path).map_err(|e| match e.kind() {
        std::io::ErrorKind::NotFound => SceneError::new(path, "file not found"),
        _ => SceneError::new(path, format!("cannot read: {e}")),
    })
}

fn read_text(path: &Path) -> Result<String, SceneError> {
    String::from_utf8(read_bytes(path)?).map_err(|e| {
        SceneError::new(
            path,
            format!("not UTF-8 text (byte {})", e.utf8_error().valid_up_to()),
        )
    })
}

/// Loads one model. `scene` is the scene file that names it (for the
/// message when the model file does not exist).
fn load_source(
    source: &ModelSource,
    origin: &Path,
    scene_position: Option<(usize, usize)>,
) -> Result<LoadedModel, SceneError> {
    match source {
        ModelSource::Builtin(shape, parameters) => {
            let mesh = builtin::build(*shape, parameters)
                .map_err(|(_, problem)| SceneError::new(origin, problem))?;
            Ok(LoadedModel {
                objects: vec![model::ModelObject {
                    name: shape.name().to_owned(),
                    mesh,
                    material: Material::default(),
                    material_name: None,
                    model_from_object: Mat4::IDENTITY,
                }],
                ..LoadedModel::default()
            })
        }
        ModelSource::File(path) => {
            if let Some((line, column)) = scene_position
                && !path.exists()
            {
                return Err(SceneError::at(
                    origin,
                    line,
                    column,
                    format!("model file '{}' not found", path.display()),
                ));
            }
            match extension(path).as_str() {
                "obj" => obj::load_obj_source(path, &read_text(path)?),
                "gltf" | "glb" => gltf_loader::load_gltf(path, &read_bytes(path)?),
                other => Err(unsupported(path, other)),
            }
        }
    }
}

fn apply_override(
    file: &Path,
    name: &str,
    base: Material,
    o: &MaterialOverride,
) -> Result<Material, SceneError> {
    if o.ka.is_none()
        && o.kd.is_none()
        && o.ks.is_none()
        && o.shininess.is_none()
        && o.emission.is_none()
    {
        return Ok(base);
    }
    make_material(
        file,
        &format!("object '{name}' material"),
        o.ka.unwrap_or(base.ka()),
        o.kd.unwrap_or(base.kd()),
        o.ks.unwrap_or(base.ks()),
        o.shininess.unwrap_or(base.shininess()),
        o.emission.unwrap_or(base.emission()),
    )
}

/// The normals pipeline: file normals, or computed (welded first, crease
/// aware). Returns the mesh and whether its normals were computed.
fn finish_normals(
    mesh: Mesh,
    source: NormalSource,
    options: &NormalOptions,
    file: &Path,
    name: &str,
) -> Result<(Mesh, bool), SceneError> {
    match source {
        NormalSource::Auto if mesh.normals().is_some() => Ok((mesh, false)),
        NormalSource::File if mesh.normals().is_some() => Ok((mesh, false)),
        NormalSource::File => Err(SceneError::new(
            file,
            format!("object '{name}' has no normals, but [normals] source = \"file\""),
        )),
        NormalSource::Auto | NormalSource::Computed => {
            Ok((mesh.without_normals().with_computed_normals(options), true))
        }
    }
}

fn resolve_camera(spec: Option<&CameraSpec>, bounds: Option<Aabb>, aspect: f32) -> Camera {
    let bounds = bounds.unwrap_or(Aabb {
        min: Vec3::splat(-1.0),
        max: Vec3::splat(1.0),
    });
    let Some(c) = spec else {
        return Camera::fit(bounds, aspect);
    };
    let center = bounds.center();
    let mut radius = 0.5 * bounds.size().length();
    if !(radius.is_finite() && radius > 1.0e-20) {
        radius = 1.0;
    }
    let fov = c.fov_y.unwrap_or(DEFAULT_FOV_Y_DEGREES);
    let target = c.target.unwrap_or(center);
    let eye = c.eye.unwrap_or_else(|| {
        let half_y = 0.5 * fov.to_radians();
        let half_x = (aspect.max(1.0e-3) * half_y.tan()).atan();
        target + Vec3::new(0.0, 0.0, radius / half_y.min(half_x).sin())
    });
    let distance = (eye - center).length();
    let near = c.near.unwrap_or(if distance > radius {
        0.5 * (distance - radius)
    } else {
        1.0e-3 * radius
    });
    let far = c.far.unwrap_or(1.5 * (distance + radius)).max(near * 2.0);
    Camera {
        eye,
        target,
        up: c.up.unwrap_or(Vec3::Y),
        fov_y_degrees: fov,
        near,
        far,
    }
}

fn scene_light(spec: &LightSpec, camera: &Camera, origin: &Path) -> Result<Light, SceneError> {
    let position = spec.position.unwrap_or(camera.eye);
    let direction = spec
        .direction
        .unwrap_or_else(|| (camera.target - camera.eye).normalize_or(Vec3::NEG_Z));
    let kind = match spec.kind {
        LightType::Point => LightKind::Point {
            position,
            attenuation: spec.attenuation,
        },
        LightType::Directional => LightKind::Directional { direction },
        LightType::Spot => LightKind::Spot {
            position,
            direction,
            attenuation: spec.attenuation,
            inner_angle: spec.inner_angle,
            outer_angle: spec.outer_angle,
        },
    };
    Light::new(kind, spec.ambient, spec.diffuse, spec.specular)
        .map_err(|e| SceneError::new(origin, format!("light: {e}")))
}

fn build(spec: SceneSpec, origin: &Path, start: Instant) -> Result<LoadedScene, SceneError> {
    let mut objects = Vec::new();
    let mut model_lights = Vec::new();
    let mut notes = Vec::new();
    let mut normals_time = Duration::ZERO;
    let mut computed = 0;
    let mut gltf_camera = None;
    for object_spec in &spec.objects {
        let model = load_source(&object_spec.source, origin, object_spec.position)?;
        let model_file: PathBuf = match &object_spec.source {
            ModelSource::File(p) => p.clone(),
            ModelSource::Builtin(..) => origin.to_path_buf(),
        };
        let fit = if object_spec.fit {
            model.bounds().map_or(Mat4::IDENTITY, fit_matrix)
        } else {
            Mat4::IDENTITY
        };
        let world_from_model = object_spec.transform * fit;
        if let Some(choice) = &spec.gltf_camera
            && gltf_camera.is_none()
            && matches!(&object_spec.source, ModelSource::File(p) if matches!(extension(p).as_str(), "gltf" | "glb"))
        {
            gltf_camera = Some(camera::select(
                &model_file,
                &model.cameras,
                &choice.selector,
                world_from_model,
            )?);
        }
        let single = model.objects.len() == 1;
        for part in model.objects {
            let name = match (&object_spec.name, single) {
                (Some(n), true) => n.clone(),
                (Some(n), false) => format!("{n}/{}", part.name),
                (None, _) => part.name.clone(),
            };
            let material = apply_override(origin, &name, part.material, &object_spec.material)?;
            let t = Instant::now();
            let (mesh, was_computed) = finish_normals(
                part.mesh,
                spec.normal_source,
                &spec.normal_options,
                &model_file,
                &name,
            )?;
            normals_time += t.elapsed();
            computed += usize::from(was_computed);
            objects.push(Object {
                name,
                mesh,
                material,
                world_from_object: world_from_model * part.model_from_object,
            });
        }
        for named in &model.lights {
            match transform_light(&named.light, world_from_model) {
                Some(light) => model_lights.push(light),
                None => notes.push(format!(
                    "{}: light '{}' dropped: the object transform collapses its direction",
                    model_file.display(),
                    named.name
                )),
            }
        }
        notes.extend(model.notes);
    }

    let bounds = bounds_of(objects.iter().map(|o| (&o.mesh, o.world_from_object)));
    let aspect = spec.options.width as f32 / spec.options.height as f32;
    let camera = match (&spec.gltf_camera, gltf_camera) {
        (None, _) => resolve_camera(spec.camera.as_ref(), bounds, aspect),
        (Some(_), Some(camera)) => camera,
        (Some(choice), None) => {
            let problem = format!(
                "camera {} selected, but the scene has no glTF model (cameras come from .gltf and .glb files)",
                choice.selector
            );
            return Err(match choice.position {
                Some((line, column)) => SceneError::at(origin, line, column, problem),
                None => SceneError::new(origin, problem),
            });
        }
    };

    let lights = if !spec.lights.is_empty() {
        if !model_lights.is_empty() {
            notes.push(format!(
                "{} light(s) from model files ignored: the scene defines its own [[light]]",
                model_lights.len()
            ));
        }
        spec.lights
            .iter()
            .map(|l| scene_light(l, &camera, origin))
            .collect::<Result<Vec<_>, _>>()?
    } else if !model_lights.is_empty() {
        model_lights
    } else {
        default_lights(&camera)
    };

    let scene = Scene {
        objects,
        lights,
        camera: Some(camera),
    };
    let stats = LoadStats {
        objects: scene.objects.len(),
        triangles: scene.triangle_count(),
        vertices: scene.objects.iter().map(|o| o.mesh.vertex_count()).sum(),
        lights: scene.lights.len(),
        computed_normals: computed,
        load_ms: start.elapsed().as_secs_f64() * 1.0e3,
        normals_ms: normals_time.as_secs_f64() * 1.0e3,
    };
    Ok(LoadedScene {
        scene,
        options: spec.options,
        notes,
        stats,
    })
}
