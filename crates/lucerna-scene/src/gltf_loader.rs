//! glTF 2.0 (`.gltf` with external or embedded base64 buffers, `.glb`)
//! through the gltf crate.
//!
//! Before the gltf crate sees a file, [`validate_raw`] checks the parts it
//! would otherwise unwrap (KHR_lights_punctual lights and the node
//! references to them) and the node graph (indices in range, no cycles); and
//! before an accessor is read, [`check_accessor`] checks its type and that
//! every byte it names lies inside its buffer. So a bad file is an error,
//! never a panic.
//!
//! What is drawn: every mesh primitive of the default scene (or the first
//! scene; or, without scenes, every root node), with node transforms
//! (matrix or TRS) composed down the hierarchy, once per node that uses the
//! mesh (instancing). Skinned and morphed meshes are drawn in their bind
//! pose (base attributes, node transforms). Triangle strips and fans are
//! turned into triangle lists; points and lines are skipped with a note.
//!
//! ## Materials (the rule)
//! With base colour `b` (RGB of `baseColorFactor`), metallic `m` and
//! roughness `r` (clamped to [0, 1], `r` at least 0.05):
//! - `kd = b`, `ka = b` (ambient light is reflected like diffuse light);
//! - shininess `α = clamp(2 / r⁴ − 2, 1, 1024)` (the Blinn–Phong exponent
//!   whose lobe matches a GGX lobe of roughness `r`);
//! - `ks = F0 · (α + 8) / 8` with `F0 = mix(0.04, b, m)`: the Fresnel
//!   reflectance at normal incidence times the Blinn–Phong normalisation, so
//!   that, with the light mapping below, a highlight carries the same energy
//!   whatever its size;
//! - `emission = emissiveFactor`;
//! - `KHR_materials_unlit`: `ka = kd = ks = 0`, `emission = b` (the surface
//!   shows its base colour whatever the lights).
//!
//! Primitives without a material get lucerna's default material. Textures
//! are ignored (a note says so); their factors are used.
//!
//! ## Lights (KHR_lights_punctual)
//! `Ld = Ls = color · intensity / π`, `La = 0`. Dividing by π turns the
//! extension's photometric intensity (lux for directional lights, candela
//! for point and spot lights) into the radiance scale of the Phong model,
//! whose diffuse term `kd · Ld · cos θ` lacks the 1/π of a Lambertian BRDF.
//! Point and spot lights fall off with the inverse square of distance, as
//! the extension defines: attenuation `(a, b, c) = (1e-4, 0, 1)` in the
//! file's units (the small `a` keeps the factor finite at distance 0).
//! `range` becomes [`lucerna_reflection::Attenuation::with_range`]: the
//! extension's window `clamp(1 − (d/range)⁴, 0, 1)` times the falloff, so
//! nothing is lit at or beyond the range. Spot `innerConeAngle` and `outerConeAngle` are the
//! cone half-angles of [`lucerna_reflection::LightKind::Spot`] as they are.
//! Lights shine along the node's −z axis.
//!
//! ## Cameras
//! Perspective cameras: eye at the node origin, looking along its −z axis,
//! its +y up; `yfov` → field of view, `znear`, `zfar` (infinite: 10⁴ ×
//! `znear`), the distances scaled with the node. The file's `aspectRatio`
//! is not used: the aspect comes from the image. Orthographic cameras are
//! skipped with a note (and selecting one is an error). A scene selects a
//! camera with `[camera] gltf = "NAME"` or `gltf = INDEX` (the index in the
//! file's `cameras` list).

use std::collections::HashMap;
use std::f32::consts::{FRAC_PI_2, PI};
use std::path::{Path, PathBuf};

use glam::{Mat4, Vec3};
use gltf::accessor::{DataType, Dimensions};
use gltf::mesh::Mode;
use lucerna_mesh::Mesh;
use lucerna_reflection::{Attenuation, Light, LightKind, Material};
use lucerna_shading::Camera;
use serde_json::Value;

use crate::SceneError;
use crate::model::{
    LoadedModel, ModelObject, NamedCamera, NamedLight, NamedMaterial, make_material, mesh_error,
};

/// Deepest node hierarchy accepted.
const MAX_DEPTH: usize = 256;
/// Most node visits (instances included) accepted.
const MAX_NODE_VISITS: usize = 1 << 20;
/// Most triangles over all instances accepted.
const MAX_TRIANGLES: usize = 1 << 27;
/// Most elements one accessor may declare.
const MAX_ACCESSOR_COUNT: usize = 1 << 28;

/// Loads a `.gltf` or `.glb` file from its bytes; external buffers are read
/// relative to `file`'s folder.
///
/// A file named `.glb` must start with the GLB magic `glTF`; a `.gltf` file
/// is read as GLB when it starts with the magic, else as JSON.
pub(crate) fn load_gltf(file: &Path, bytes: &[u8]) -> Result<LoadedModel, SceneError> {
    let is_glb = bytes.starts_with(b"glTF");
    let named_glb = file
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("glb"));
    if named_glb && !is_glb {
        return Err(SceneError::new(file, not_glb(bytes)));
    }
    if is_glb {
        check_glb_header(file, bytes)?;
    }
    let json_bytes: Vec<u8> = if is_glb {
        let glb = gltf::binary::Glb::from_slice(bytes)
            .map_err(|e| SceneError::new(file, format!("malformed GLB: {e}")))?;
        glb.json.into_owned()
    } else {
        bytes.to_vec()
    };
    let raw: Value = serde_json::from_slice(&json_bytes).map_err(|e| {
        let message = e.to_string();
        let suffix = format!(" at line {} column {}", e.line(), e.column());
        let message = message.strip_suffix(&suffix).unwrap_or(&message);
        if is_glb || e.line() == 0 {
            SceneError::new(file, format!("malformed glTF JSON: {message}"))
        } else {
            SceneError::at(
                file,
                e.line(),
                e.column().max(1),
                format!("malformed glTF JSON: {message}"),
            )
        }
    })?;
    drop(json_bytes);
    validate_raw(file, &raw)?;
    drop(raw);

    let gltf = gltf::Gltf::from_slice(bytes)
        .map_err(|e| SceneError::new(file, format!("malformed glTF: {e}")))?;
    let gltf::Gltf { document, blob } = gltf;
    let folder = file.parent().unwrap_or(Path::new("."));
    let buffers = import_buffers(file, folder, &document, blob)?;

    let mut loader = Loader {
        file,
        buffers: &buffers,
        model: LoadedModel::default(),
        primitives: HashMap::new(),
        materials: HashMap::new(),
        visits: 0,
        triangles: 0,
        noted: Vec::new(),
    };
    for (index, material) in document.materials().enumerate() {
        let mapped = loader.material(&material)?;
        loader.materials.insert(index, mapped);
        loader.model.materials.push(NamedMaterial {
            name: material
                .name()
                .map_or_else(|| format!("material {index}"), str::to_owned),
            material: mapped,
        });
    }

    let roots: Vec<gltf::Node<'_>> = match document
        .default_scene()
        .or_else(|| document.scenes().next())
    {
        Some(scene) => scene.nodes().collect(),
        None => {
            let mut is_child = vec![false; document.nodes().len()];
            for node in document.nodes() {
                for child in node.children() {
                    is_child[child.index()] = true;
                }
            }
            document.nodes().filter(|n| !is_child[n.index()]).collect()
        }
    };
    for node in roots {
        loader.node(&node, Mat4::IDENTITY, 0)?;
    }
    let mut model = loader.model;
    if model.objects.is_empty() {
        return Err(SceneError::new(
            file,
            "the glTF scene has no triangles to draw",
        ));
    }
    model.notes.extend(loader.noted);
    Ok(model)
}

/// The problem with a `.glb` file that does not start with the magic `glTF`.
fn not_glb(bytes: &[u8]) -> String {
    if bytes.is_empty() {
        return "not a GLB file (the file is empty)".to_owned();
    }
    let magic = &bytes[..bytes.len().min(4)];
    format!(
        "not a GLB file (bad magic \"{}\", expected \"glTF\")",
        magic.escape_ascii()
    )
}

/// Reads every buffer's data (the GLB's BIN chunk, a data: URI, or a file
/// relative to `folder`), one at a time so that a failure names the buffer
/// and its URI.
fn import_buffers(
    file: &Path,
    folder: &Path,
    document: &gltf::Document,
    mut blob: Option<Vec<u8>>,
) -> Result<Vec<gltf::buffer::Data>, SceneError> {
    let mut buffers = Vec::with_capacity(document.buffers().len());
    for buffer in document.buffers() {
        let index = buffer.index();
        let source = buffer.source();
        if let gltf::buffer::Source::Uri(uri) = source
            && !uri.contains(':')
            && !percent_decodes_to_utf8(uri)
        {
            // The gltf crate would unwrap the decoding.
            return Err(SceneError::new(
                file,
                format!("buffer {index}: the URI '{uri}' does not percent-decode to UTF-8"),
            ));
        }
        let data = gltf::buffer::Data::from_source_and_blob(
            buffer.source(),
            Some(folder),
            &mut blob,
        )
        .map_err(|e| {
            let problem = match (e, source) {
                (gltf::Error::Base64(e), _) => {
                    format!("buffer {index}: the data: URI is not valid base64 ({e})")
                }
                (gltf::Error::Io(e), gltf::buffer::Source::Uri(uri)) => {
                    format!("buffer {index}: cannot read '{uri}': {e}")
                }
                (gltf::Error::MissingBlob, _) => format!(
                    "buffer {index}: refers to the GLB's binary chunk, but the file has none"
                ),
                (gltf::Error::UnsupportedScheme, gltf::buffer::Source::Uri(uri)) => {
                    format!("buffer {index}: unsupported URI scheme in '{uri}'")
                }
                (e, _) => format!("buffer {index}: {e}"),
            };
            SceneError::new(file, problem)
        })?;
        if data.len() < buffer.length() {
            return Err(SceneError::new(
                file,
                format!(
                    "buffer {index}: byteLength is {}, but its data has {} bytes",
                    buffer.length(),
                    data.len()
                ),
            ));
        }
        buffers.push(data);
    }
    Ok(buffers)
}

/// Whether `uri`, with its `%XX` escapes decoded, is UTF-8 (as the gltf
/// crate's decoding of a relative URI requires).
fn percent_decodes_to_utf8(uri: &str) -> bool {
    std::str::from_utf8(&percent_decode(uri)).is_ok()
}

/// `uri` with its `%XX` escapes decoded, the way the gltf crate (through
/// `urlencoding::decode_binary`) decodes a relative URI: a `%` not followed
/// by two hex digits is kept as it is, `+` stays `+`.
fn percent_decode(uri: &str) -> Vec<u8> {
    let bytes = uri.as_bytes();
    let mut decoded = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        let hex = |k: usize| bytes.get(k).and_then(|&b| char::from(b).to_digit(16));
        match (bytes[i], hex(i + 1), hex(i + 2)) {
            (b'%', Some(high), Some(low)) => {
                decoded.push(u8::try_from(high * 16 + low).unwrap_or(u8::MAX));
                i += 3;
            }
            (b, _, _) => {
                decoded.push(b);
                i += 1;
            }
        }
    }
    decoded
}

/// The file the gltf crate reads for a buffer or image `uri` of a glTF in
/// `folder`, resolved exactly as it resolves it: a relative URI
/// percent-decoded and joined to `folder` (so `my%20file.bin` is
/// `folder/my file.bin` and `%2Fdev%2Fzero` is `/dev/zero`), a `file:` or
/// `file://` URI taken as a path as written. `None` for a `data:` URI, any
/// other scheme, and a relative URI that does not decode to UTF-8 (the
/// loader reports those).
pub(crate) fn uri_file(folder: &Path, uri: &str) -> Option<PathBuf> {
    if uri.contains(':') {
        let path = uri
            .strip_prefix("file://")
            .or_else(|| uri.strip_prefix("file:"))?;
        return Some(PathBuf::from(path));
    }
    let decoded = String::from_utf8(percent_decode(uri)).ok()?;
    Some(folder.join(decoded))
}

/// A primitive's mesh and the index of its material.
type BuiltPrimitive = (Mesh, Option<usize>);

struct Loader<'a> {
    file: &'a Path,
    buffers: &'a [gltf::buffer::Data],
    model: LoadedModel,
    /// Built meshes by (mesh, primitive), shared by every instance.
    primitives: HashMap<(usize, usize), Option<BuiltPrimitive>>,
    materials: HashMap<usize, Material>,
    visits: usize,
    triangles: usize,
    noted: Vec<String>,
}

impl Loader<'_> {
    fn note(&mut self, note: String) {
        if !self.noted.contains(&note) {
            self.noted.push(note);
        }
    }

    fn node(
        &mut self,
        node: &gltf::Node<'_>,
        parent: Mat4,
        depth: usize,
    ) -> Result<(), SceneError> {
        let file = self.file;
        if depth > MAX_DEPTH {
            return Err(SceneError::new(
                file,
                format!("the node hierarchy is deeper than {MAX_DEPTH} levels"),
            ));
        }
        self.visits += 1;
        if self.visits > MAX_NODE_VISITS {
            return Err(SceneError::new(
                file,
                format!("the scene instantiates more than {MAX_NODE_VISITS} nodes"),
            ));
        }
        let local = Mat4::from_cols_array_2d(&node.transform().matrix());
        if !local.is_finite() {
            return Err(SceneError::new(
                file,
                format!("node {} has a non-finite transform", node.index()),
            ));
        }
        let world = parent * local;
        let node_name = node
            .name()
            .map_or_else(|| format!("node {}", node.index()), str::to_owned);

        if let Some(mesh) = node.mesh() {
            if node.skin().is_some() {
                self.note(format!(
                    "{}: skinned meshes are drawn in their bind pose",
                    file.display()
                ));
            }
            let primitive_count = mesh.primitives().len();
            for primitive in mesh.primitives() {
                if primitive.morph_targets().len() > 0 {
                    self.note(format!(
                        "{}: morph targets are ignored (base shape drawn)",
                        file.display()
                    ));
                }
                let key = (mesh.index(), primitive.index());
                if !self.primitives.contains_key(&key) {
                    let built = self.primitive(&mesh, &primitive)?;
                    self.primitives.insert(key, built);
                }
                let Some(Some((built, material))) = self.primitives.get(&key) else {
                    continue;
                };
                self.triangles += built.triangle_count();
                if self.triangles > MAX_TRIANGLES {
                    return Err(SceneError::new(
                        file,
                        format!("the scene draws more than {MAX_TRIANGLES} triangles"),
                    ));
                }
                let name = if primitive_count > 1 {
                    format!("{node_name} #{}", primitive.index())
                } else {
                    node_name.clone()
                };
                let (material, material_name) = match material {
                    Some(index) => (
                        self.materials.get(index).copied().unwrap_or_default(),
                        self.model.materials.get(*index).map(|m| m.name.clone()),
                    ),
                    None => (Material::default(), None),
                };
                self.model.objects.push(ModelObject {
                    name,
                    mesh: built.clone(),
                    material,
                    material_name,
                    model_from_object: world,
                });
            }
        }
        if let Some(camera) = node.camera() {
            let name = camera
                .name()
                .map_or_else(|| format!("camera {}", camera.index()), str::to_owned);
            let placed = match camera.projection() {
                gltf::camera::Projection::Perspective(p) => {
                    perspective_camera(world, p.yfov(), p.znear(), p.zfar())
                }
                gltf::camera::Projection::Orthographic(_) => {
                    self.note(format!(
                        "{}: orthographic camera '{name}' skipped (only perspective cameras are supported)",
                        file.display(),
                    ));
                    Err("orthographic; only perspective cameras are supported".to_owned())
                }
            };
            self.model.cameras.push(NamedCamera {
                index: camera.index(),
                name,
                camera: placed,
            });
        }
        if let Some(light) = node.light() {
            self.light(&light, world)?;
        }
        for child in node.children() {
            self.node(&child, world, depth + 1)?;
        }
        Ok(())
    }

    fn light(
        &mut self,
        light: &gltf::khr_lights_punctual::Light<'_>,
        world: Mat4,
    ) -> Result<(), SceneError> {
        use gltf::khr_lights_punctual::Kind;
        let file = self.file;
        let name = light
            .name()
            .map_or_else(|| format!("light {}", light.index()), str::to_owned);
        let color = Vec3::from_array(light.color()) * light.intensity() / PI;
        let position = world.transform_point3(Vec3::ZERO);
        let direction = world.transform_vector3(Vec3::NEG_Z);
        let inverse_square = Attenuation::new(1.0e-4, 0.0, 1.0)
            .and_then(|a| match light.range() {
                Some(range) => a.with_range(range),
                None => Ok(a),
            })
            .map_err(|e| SceneError::new(file, format!("light '{name}': {e}")))?;
        let kind = match light.kind() {
            Kind::Directional => LightKind::Directional { direction },
            Kind::Point => LightKind::Point {
                position,
                attenuation: inverse_square,
            },
            Kind::Spot {
                inner_cone_angle,
                outer_cone_angle,
            } => LightKind::Spot {
                position,
                direction,
                attenuation: inverse_square,
                inner_angle: inner_cone_angle,
                outer_angle: outer_cone_angle,
            },
        };
        let light = Light::new(kind, Vec3::ZERO, color, color)
            .map_err(|e| SceneError::new(file, format!("light '{name}': {e}")))?;
        self.model.lights.push(NamedLight { name, light });
        Ok(())
    }

    fn material(&mut self, material: &gltf::Material<'_>) -> Result<Material, SceneError> {
        let name = material.name().unwrap_or("unnamed").to_owned();
        let pbr = material.pbr_metallic_roughness();
        if pbr.base_color_texture().is_some() {
            self.note(format!(
                "textures ignored: {} material '{name}' uses a base-colour texture; its baseColorFactor is used",
                self.file.display()
            ));
        }
        let [r, g, b, _] = pbr.base_color_factor();
        let base = Vec3::new(r, g, b).clamp(Vec3::ZERO, Vec3::ONE);
        let emission = Vec3::from_array(material.emissive_factor()).max(Vec3::ZERO);
        let (ka, kd, ks, shininess, emission) = if material.unlit() {
            (Vec3::ZERO, Vec3::ZERO, Vec3::ZERO, 1.0, base)
        } else {
            let metallic = pbr.metallic_factor().clamp(0.0, 1.0);
            let roughness = pbr.roughness_factor().clamp(0.05, 1.0);
            let (ks, shininess) = specular_from_roughness(base, metallic, roughness);
            (base, base, ks, shininess, emission)
        };
        make_material(
            self.file,
            &format!("material '{name}'"),
            ka,
            kd,
            ks,
            shininess,
            emission,
        )
    }

    /// Builds one primitive's mesh (object space), or `None` for a
    /// primitive that draws no triangles.
    fn primitive(
        &mut self,
        mesh: &gltf::Mesh<'_>,
        primitive: &gltf::Primitive<'_>,
    ) -> Result<Option<BuiltPrimitive>, SceneError> {
        let file = self.file;
        let what = format!(
            "mesh '{}' primitive {}",
            mesh.name()
                .map_or_else(|| mesh.index().to_string(), str::to_owned),
            primitive.index()
        );
        let mode = primitive.mode();
        if !matches!(
            mode,
            Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan
        ) {
            self.note(format!(
                "{}: {what} draws {mode:?}, not triangles; skipped",
                file.display()
            ));
            return Ok(None);
        }
        let Some(position_accessor) = primitive.get(&gltf::Semantic::Positions) else {
            return Err(SceneError::new(
                file,
                format!("{what} has no POSITION attribute"),
            ));
        };
        check_accessor(
            file,
            &what,
            "POSITION",
            &position_accessor,
            self.buffers,
            Expect::Vec3F32,
        )?;
        let normal_accessor = primitive.get(&gltf::Semantic::Normals);
        if let Some(a) = &normal_accessor {
            check_accessor(file, &what, "NORMAL", a, self.buffers, Expect::Vec3F32)?;
        }
        if let Some(a) = primitive.indices() {
            check_accessor(file, &what, "indices", &a, self.buffers, Expect::Index)?;
        }
        let buffers = self.buffers;
        let reader = primitive.reader(|buffer| buffers.get(buffer.index()).map(|d| &d.0[..]));
        let positions: Vec<Vec3> = match reader.read_positions() {
            Some(iter) => iter.map(Vec3::from_array).collect(),
            None => vec![Vec3::ZERO; position_accessor.count()],
        };
        if let Some(bad) = positions.iter().position(|p| !p.is_finite()) {
            return Err(SceneError::new(
                file,
                format!("{what}: POSITION {bad} is not finite"),
            ));
        }
        let list: Vec<u32> = match reader.read_indices() {
            Some(indices) => indices.into_u32().collect(),
            None => (0..u32::try_from(positions.len()).unwrap_or(u32::MAX)).collect(),
        };
        let triangles = triangle_list(&list, mode);
        if triangles.is_empty() {
            return Ok(None);
        }
        let mut built = Mesh::new(positions, triangles).map_err(|e| mesh_error(file, &what, e))?;
        if normal_accessor.is_some()
            && let Some(normals) = reader.read_normals()
        {
            let normals: Vec<Vec3> = normals.map(Vec3::from_array).collect();
            if normals.len() == built.vertex_count() {
                built = built
                    .with_normals(normals)
                    .map_err(|e| mesh_error(file, &what, e))?;
            } else {
                return Err(SceneError::new(
                    file,
                    format!(
                        "{what}: NORMAL has {} elements but POSITION has {}",
                        normals.len(),
                        built.vertex_count()
                    ),
                ));
            }
        }
        Ok(Some((built, primitive.material().index())))
    }
}

/// `ks` and shininess from the metallic/roughness model (see the module
/// documentation for the rule).
pub(crate) fn specular_from_roughness(base: Vec3, metallic: f32, roughness: f32) -> (Vec3, f32) {
    let shininess = (2.0 / roughness.powi(4) - 2.0).clamp(1.0, 1024.0);
    let f0 = Vec3::splat(0.04).lerp(base, metallic);
    (f0 * (shininess + 8.0) / 8.0, shininess)
}

/// Triangle list from an index list drawn in `mode` (incomplete trailing
/// triangles are dropped, as the glTF specification says).
fn triangle_list(list: &[u32], mode: Mode) -> Vec<[u32; 3]> {
    match mode {
        Mode::TriangleStrip => (0..list.len().saturating_sub(2))
            .map(|i| {
                if i % 2 == 0 {
                    [list[i], list[i + 1], list[i + 2]]
                } else {
                    [list[i + 1], list[i], list[i + 2]]
                }
            })
            .collect(),
        Mode::TriangleFan => (1..list.len().saturating_sub(1))
            .map(|i| [list[0], list[i], list[i + 1]])
            .collect(),
        _ => list.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect(),
    }
}

/// A perspective camera on a node with model-space transform `world`: eye
/// at the node origin, looking along its −z axis, its +y up; `znear` and
/// `zfar` scaled with the node (infinite `zfar`: 10⁴ × `znear`).
fn perspective_camera(
    world: Mat4,
    yfov: f32,
    znear: f32,
    zfar: Option<f32>,
) -> Result<Camera, String> {
    let eye = world.transform_point3(Vec3::ZERO);
    let forward = world.transform_vector3(Vec3::NEG_Z);
    let scale = forward.length();
    let up = world.transform_vector3(Vec3::Y).normalize_or(Vec3::Y);
    let near = znear * scale;
    let far = zfar.map_or(near * 1.0e4, |f| f * scale);
    let fov_y_degrees = yfov.to_degrees();
    if !(eye.is_finite() && scale.is_finite() && scale > 0.0) {
        return Err("degenerate node transform".to_owned());
    }
    if !(fov_y_degrees.is_finite() && fov_y_degrees > 0.0 && fov_y_degrees < 180.0) {
        return Err(format!(
            "yfov {yfov} must lie strictly between 0 and pi radians"
        ));
    }
    if !(near.is_finite() && near > 0.0 && far.is_finite() && far > near) {
        return Err(format!(
            "znear {znear} and zfar {} must satisfy 0 < znear < zfar",
            zfar.map_or("(infinite)".to_owned(), |f| f.to_string())
        ));
    }
    Ok(Camera {
        eye,
        target: eye + forward / scale,
        up,
        fov_y_degrees,
        near,
        far,
    })
}

#[derive(Clone, Copy)]
enum Expect {
    Vec3F32,
    Index,
}

/// Checks an accessor's type and that every byte it reads (base view and
/// sparse parts) lies inside its buffer view and the view inside its buffer.
fn check_accessor(
    file: &Path,
    what: &str,
    semantic: &str,
    accessor: &gltf::Accessor<'_>,
    buffers: &[gltf::buffer::Data],
    expect: Expect,
) -> Result<(), SceneError> {
    let fail = |problem: String| {
        Err(SceneError::new(
            file,
            format!(
                "{what}: {semantic} accessor {}: {problem}",
                accessor.index()
            ),
        ))
    };
    let data_type = accessor.data_type();
    let dimensions = accessor.dimensions();
    match expect {
        Expect::Vec3F32 => {
            if data_type != DataType::F32 || dimensions != Dimensions::Vec3 {
                return fail(format!(
                    "must be FLOAT VEC3, found {data_type:?} {dimensions:?} (quantized attributes are not supported)"
                ));
            }
        }
        Expect::Index => {
            if !matches!(data_type, DataType::U8 | DataType::U16 | DataType::U32)
                || dimensions != Dimensions::Scalar
            {
                return fail(format!(
                    "indices must be UNSIGNED_BYTE, UNSIGNED_SHORT or UNSIGNED_INT SCALAR, found {data_type:?} {dimensions:?}"
                ));
            }
        }
    }
    let count = accessor.count();
    if count == 0 {
        return fail("count is 0".to_owned());
    }
    if count > MAX_ACCESSOR_COUNT {
        return fail(format!(
            "count {count} is over the limit of {MAX_ACCESSOR_COUNT}"
        ));
    }
    let element = accessor.size();
    if let Some(view) = accessor.view() {
        check_range(buffers, &view, accessor.offset(), count, element).or_else(&fail)?;
    }
    if let Some(sparse) = accessor.sparse() {
        let sparse_count = sparse.count();
        if sparse_count == 0 || sparse_count > count {
            return fail(format!(
                "sparse count {sparse_count} must lie in 1..={count}"
            ));
        }
        let indices = sparse.indices();
        check_range(
            buffers,
            &indices.view(),
            indices.offset(),
            sparse_count,
            indices.index_type().size(),
        )
        .or_else(|p| fail(format!("sparse indices: {p}")))?;
        let values = sparse.values();
        check_range(
            buffers,
            &values.view(),
            values.offset(),
            sparse_count,
            element,
        )
        .or_else(|p| fail(format!("sparse values: {p}")))?;
    }
    Ok(())
}

/// `count` elements of `element` bytes from `offset` in `view` (with its
/// stride) lie inside the view, and the view inside its buffer's data.
fn check_range(
    buffers: &[gltf::buffer::Data],
    view: &gltf::buffer::View<'_>,
    offset: usize,
    count: usize,
    element: usize,
) -> Result<(), String> {
    let stride = view.stride().unwrap_or(element);
    if stride < element {
        return Err(format!(
            "byteStride {stride} is smaller than the element size {element}"
        ));
    }
    let end = stride
        .checked_mul(count - 1)
        .and_then(|x| x.checked_add(element))
        .and_then(|x| x.checked_add(offset));
    match end {
        Some(end) if end <= view.length() => {}
        _ => {
            return Err(format!(
                "{count} elements from byte {offset} overrun buffer view {} ({} bytes)",
                view.index(),
                view.length()
            ));
        }
    }
    let buffer_len = buffers.get(view.buffer().index()).map_or(0, |d| d.0.len());
    match view.offset().checked_add(view.length()) {
        Some(end) if end <= buffer_len => Ok(()),
        _ => Err(format!(
            "buffer view {} (bytes {}..{}) overruns buffer {} ({buffer_len} bytes)",
            view.index(),
            view.offset(),
            view.offset().saturating_add(view.length()),
            view.buffer().index()
        )),
    }
}

/// The 12-byte GLB header: the gltf crate subtracts 12 from the declared
/// length without checking it.
fn check_glb_header(file: &Path, bytes: &[u8]) -> Result<(), SceneError> {
    let word = |i: usize| {
        bytes
            .get(i..i + 4)
            .map(|w| u32::from_le_bytes([w[0], w[1], w[2], w[3]]))
    };
    match (word(4), word(8)) {
        (Some(2), Some(length))
            if (20..=u32::try_from(bytes.len()).unwrap_or(u32::MAX)).contains(&length) =>
        {
            Ok(())
        }
        (Some(2), Some(length)) => Err(SceneError::new(
            file,
            format!(
                "malformed GLB: the header declares {length} bytes, but the file has {} (and a GLB needs at least 20)",
                bytes.len()
            ),
        )),
        (Some(version), Some(_)) => Err(SceneError::new(
            file,
            format!("malformed GLB: version {version} (only glTF 2.0 is supported)"),
        )),
        _ => Err(SceneError::new(
            file,
            "malformed GLB: the file ends inside its 12-byte header",
        )),
    }
}

/// Validates what the gltf crate would unwrap: the KHR_lights_punctual
/// lights and the node references to them; and the node graph (child
/// indices in range, no cycles).
pub(crate) fn validate_raw(file: &Path, root: &Value) -> Result<(), SceneError> {
    let fail = |problem: String| Err(SceneError::new(file, problem));
    let Some(root) = root.as_object() else {
        return fail("malformed glTF: the top level is not a JSON object".to_owned());
    };
    let lights = root
        .get("extensions")
        .and_then(|e| e.get("KHR_lights_punctual"))
        .map(|k| k.get("lights"));
    let light_count = match lights {
        None => 0,
        Some(None) => return fail("KHR_lights_punctual has no 'lights' array".to_owned()),
        Some(Some(lights)) => {
            let Some(lights) = lights.as_array() else {
                return fail("KHR_lights_punctual 'lights' is not an array".to_owned());
            };
            for (i, light) in lights.iter().enumerate() {
                validate_light(light)
                    .or_else(|p| fail(format!("KHR_lights_punctual light {i}: {p}")))?;
            }
            lights.len()
        }
    };
    // External buffers must be regular files (not devices, pipes or
    // folders), found where the gltf crate will look: after percent-decoding.
    if let Some(Value::Array(buffers)) = root.get("buffers") {
        let folder = file.parent().unwrap_or(Path::new("."));
        for (i, buffer) in buffers.iter().enumerate() {
            if let Some(uri) = buffer.get("uri").and_then(Value::as_str)
                && let Some(path) = uri_file(folder, uri)
                && let Ok(meta) = std::fs::metadata(path)
                && !meta.is_file()
            {
                return fail(format!("buffer {i}: '{uri}' is not a regular file"));
            }
        }
    }
    // Accessor references of mesh primitives (the gltf crate's own
    // validation indexes the POSITION accessor before checking it).
    let count = |key: &str| root.get(key).and_then(Value::as_array).map_or(0, Vec::len);
    let accessors = count("accessors");
    if let Some(Value::Array(meshes)) = root.get("meshes") {
        for (m, mesh) in meshes.iter().enumerate() {
            let Some(Value::Array(primitives)) = mesh.get("primitives") else {
                continue;
            };
            for (p, primitive) in primitives.iter().enumerate() {
                let mut references: Vec<(String, &Value)> = Vec::new();
                if let Some(Value::Object(attributes)) = primitive.get("attributes") {
                    references.extend(
                        attributes
                            .iter()
                            .map(|(k, v)| (format!("attribute {k}"), v)),
                    );
                }
                if let Some(v) = primitive.get("indices") {
                    references.push(("indices".to_owned(), v));
                }
                if let Some(Value::Array(targets)) = primitive.get("targets") {
                    for (t, target) in targets.iter().enumerate() {
                        if let Value::Object(target) = target {
                            references.extend(
                                target
                                    .iter()
                                    .map(|(k, v)| (format!("morph target {t} {k}"), v)),
                            );
                        }
                    }
                }
                for (what, value) in references {
                    if value.as_u64().is_none_or(|i| i >= accessors as u64) {
                        return fail(format!(
                            "mesh {m} primitive {p}: {what} refers to accessor {value}, but {accessors} accessor{} defined",
                            if accessors == 1 { " is" } else { "s are" }
                        ));
                    }
                }
            }
        }
    }
    let nodes = match root.get("nodes") {
        None => return Ok(()),
        Some(Value::Array(nodes)) => nodes,
        Some(_) => return fail("malformed glTF: 'nodes' is not an array".to_owned()),
    };
    let mut children: Vec<Vec<usize>> = Vec::with_capacity(nodes.len());
    for (i, node) in nodes.iter().enumerate() {
        let Some(node) = node.as_object() else {
            return fail(format!("malformed glTF: node {i} is not an object"));
        };
        if let Some(ext) = node
            .get("extensions")
            .and_then(|e| e.get("KHR_lights_punctual"))
        {
            let index = ext.get("light").and_then(Value::as_u64);
            match index {
                Some(l) if (l as usize) < light_count && l <= u32::MAX as u64 => {}
                _ => {
                    return fail(format!(
                        "node {i}: KHR_lights_punctual light {} does not exist ({light_count} light{} defined)",
                        ext.get("light")
                            .map_or("(missing)".to_owned(), Value::to_string),
                        if light_count == 1 { "" } else { "s" }
                    ));
                }
            }
        }
        let mut list = Vec::new();
        if let Some(c) = node.get("children") {
            let Some(c) = c.as_array() else {
                return fail(format!(
                    "malformed glTF: node {i} 'children' is not an array"
                ));
            };
            for child in c {
                match child.as_u64() {
                    Some(k) if (k as usize) < nodes.len() && k <= u32::MAX as u64 => {
                        list.push(k as usize);
                    }
                    _ => {
                        return fail(format!(
                            "node {i}: child {child} does not exist ({} nodes defined)",
                            nodes.len()
                        ));
                    }
                }
            }
        }
        children.push(list);
    }
    // Cycle check: iterative depth-first search with colours.
    let mut state = vec![0u8; nodes.len()]; // 0 new, 1 on the path, 2 done
    for start in 0..nodes.len() {
        if state[start] != 0 {
            continue;
        }
        let mut stack = vec![(start, 0usize)];
        state[start] = 1;
        while let Some(&mut (node, ref mut next)) = stack.last_mut() {
            if let Some(&child) = children[node].get(*next) {
                *next += 1;
                match state[child] {
                    0 => {
                        state[child] = 1;
                        stack.push((child, 0));
                    }
                    1 => {
                        return fail(format!(
                            "the node graph has a cycle: node {child} is its own ancestor (through node {node})"
                        ));
                    }
                    _ => {}
                }
            } else {
                state[node] = 2;
                stack.pop();
            }
        }
    }
    Ok(())
}

fn number(value: &Value, field: &str) -> Result<Option<f64>, String> {
    match value.get(field) {
        None => Ok(None),
        Some(v) => match v.as_f64() {
            Some(x) if x.is_finite() => Ok(Some(x)),
            _ => Err(format!("'{field}' is not a finite number")),
        },
    }
}

fn validate_light(light: &Value) -> Result<(), String> {
    if !light.is_object() {
        return Err("not a JSON object".to_owned());
    }
    let kind = match light.get("type") {
        Some(Value::String(t)) if matches!(t.as_str(), "directional" | "point" | "spot") => {
            t.as_str()
        }
        Some(other) => {
            return Err(format!(
                "type {other} is not \"directional\", \"point\" or \"spot\""
            ));
        }
        None => return Err("no 'type'".to_owned()),
    };
    if let Some(intensity) = number(light, "intensity")?
        && intensity < 0.0
    {
        return Err(format!("intensity {intensity} is negative"));
    }
    if let Some(range) = number(light, "range")?
        && !(range > 0.0 && range <= f64::from(f32::MAX))
    {
        return Err(format!(
            "range {range} must be positive and at most {:e}",
            f32::MAX
        ));
    }
    if let Some(color) = light.get("color") {
        let ok = color.as_array().is_some_and(|c| {
            c.len() == 3
                && c.iter()
                    .all(|x| x.as_f64().is_some_and(|x| x.is_finite() && x >= 0.0))
        });
        if !ok {
            return Err(format!("color {color} is not three non-negative numbers"));
        }
    }
    if kind == "spot" {
        let Some(spot) = light.get("spot").filter(|s| s.is_object()) else {
            return Err("a spot light without a 'spot' object".to_owned());
        };
        let inner = number(spot, "innerConeAngle")?.unwrap_or(0.0);
        let outer = number(spot, "outerConeAngle")?.unwrap_or(std::f64::consts::FRAC_PI_4);
        if !(inner >= 0.0 && inner < outer && outer <= f64::from(FRAC_PI_2)) {
            return Err(format!(
                "cone angles inner {inner}, outer {outer} must satisfy 0 <= inner < outer <= pi/2"
            ));
        }
    }
    Ok(())
}
