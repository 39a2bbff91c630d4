//! The TOML scene format: serde types (every table `deny_unknown_fields`)
//! and their checked conversion into a [`SceneSpec`].
//!
//! The format itself is documented on the crate root and in the README.

use std::ops::Range;
use std::path::{Path, PathBuf};

use glam::{EulerRot, Mat4, Quat, Vec3};
use lucerna_mesh::{NormalOptions, Weighting};
use lucerna_raster::CullMode;
use lucerna_reflection::{Attenuation, Specular};
use lucerna_shading::{Encoding, FlatNormal, Method, RenderOptions};
use serde::Deserialize;
use toml::Spanned;

use crate::builtin::{Shape, ShapeParameters};
use crate::{GltfCamera, MAX_IMAGE_SIZE, SceneError};

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct SceneFile {
    #[serde(default)]
    image: ImageSection,
    camera: Option<CameraSection>,
    #[serde(default)]
    shading: ShadingSection,
    #[serde(default)]
    normals: NormalsSection,
    #[serde(default, rename = "object")]
    objects: Vec<ObjectSection>,
    #[serde(default, rename = "light")]
    lights: Vec<LightSection>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct ImageSection {
    width: Option<Spanned<u32>>,
    height: Option<Spanned<u32>>,
    background: Option<Spanned<[f32; 3]>>,
    color: Option<ColorName>,
    ssaa: Option<Spanned<u32>>,
}

#[derive(Deserialize, Clone, Copy)]
#[serde(rename_all = "lowercase")]
enum ColorName {
    Srgb,
    Linear,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct CameraSection {
    eye: Option<Spanned<[f32; 3]>>,
    target: Option<Spanned<[f32; 3]>>,
    up: Option<Spanned<[f32; 3]>>,
    fov_y: Option<Spanned<f32>>,
    near: Option<Spanned<f32>>,
    far: Option<Spanned<f32>>,
    gltf: Option<Spanned<toml::Value>>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct ShadingSection {
    method: Option<Spanned<MethodName>>,
    specular: Option<SpecularName>,
    two_sided: Option<bool>,
    cull: Option<CullName>,
    flat_normal: Option<FlatNormalName>,
}

#[derive(Deserialize, Clone, Copy)]
#[serde(rename_all = "lowercase")]
enum MethodName {
    Flat,
    Gouraud,
    Phong,
    Adaptive,
}

#[derive(Deserialize, Clone, Copy)]
#[serde(rename_all = "lowercase")]
enum SpecularName {
    Reflect,
    Halfway,
}

#[derive(Deserialize, Clone, Copy)]
#[serde(rename_all = "lowercase")]
enum CullName {
    None,
    Back,
    Front,
}

#[derive(Deserialize, Clone, Copy)]
#[serde(rename_all = "snake_case")]
enum FlatNormalName {
    VertexMean,
    Geometric,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct NormalsSection {
    source: Option<NormalSource>,
    weighting: Option<WeightingName>,
    crease: Option<Spanned<f32>>,
    weld: Option<bool>,
}

/// Where vertex normals come from (`[normals] source`).
#[derive(Deserialize, Clone, Copy, Debug, Default, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub(crate) enum NormalSource {
    /// The file's normals where it has them, computed otherwise.
    #[default]
    Auto,
    /// The file's normals; an object without them is an error.
    File,
    /// Always computed (the file's normals are dropped).
    Computed,
}

#[derive(Deserialize, Clone, Copy)]
#[serde(rename_all = "lowercase")]
enum WeightingName {
    Uniform,
    Area,
    Angle,
    Max,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ObjectSection {
    model: Spanned<String>,
    name: Option<String>,
    fit: Option<bool>,
    translate: Option<Spanned<[f32; 3]>>,
    rotate: Option<Spanned<[f32; 3]>>,
    scale: Option<Spanned<Scale>>,
    material: Option<MaterialSection>,
    radius: Option<Spanned<f32>>,
    slices: Option<Spanned<u32>>,
    stacks: Option<Spanned<u32>>,
    level: Option<Spanned<u32>>,
    major_radius: Option<Spanned<f32>>,
    minor_radius: Option<Spanned<f32>>,
    major_segments: Option<Spanned<u32>>,
    minor_segments: Option<Spanned<u32>>,
    semi_axes: Option<Spanned<[f32; 3]>>,
    size: Option<Spanned<f32>>,
    subdivisions: Option<Spanned<u32>>,
    cells: Option<Spanned<u32>>,
    jitter: Option<Spanned<f32>>,
    seed: Option<Spanned<u64>>,
}

#[derive(Deserialize, Clone, Copy)]
#[serde(untagged)]
enum Scale {
    Uniform(f32),
    PerAxis([f32; 3]),
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct MaterialSection {
    ka: Option<Spanned<[f32; 3]>>,
    kd: Option<Spanned<[f32; 3]>>,
    ks: Option<Spanned<[f32; 3]>>,
    shininess: Option<Spanned<f32>>,
    emission: Option<Spanned<[f32; 3]>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct LightSection {
    #[serde(rename = "type")]
    kind: Option<LightType>,
    position: Option<Spanned<[f32; 3]>>,
    direction: Option<Spanned<[f32; 3]>>,
    ambient: Option<Spanned<[f32; 3]>>,
    diffuse: Option<Spanned<[f32; 3]>>,
    specular: Option<Spanned<[f32; 3]>>,
    attenuation: Option<Spanned<[f32; 3]>>,
    range: Option<Spanned<f32>>,
    inner_angle: Option<Spanned<f32>>,
    outer_angle: Option<Spanned<f32>>,
}

/// `[[light]] type`.
#[derive(Deserialize, Clone, Copy, Debug, Default, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub(crate) enum LightType {
    /// A point light (the default).
    #[default]
    Point,
    /// A directional light.
    Directional,
    /// A spot light.
    Spot,
}

/// Where an object's mesh comes from.
#[derive(Clone, Debug)]
pub(crate) enum ModelSource {
    /// A model file (.obj, .gltf, .glb), already resolved against the
    /// scene file's folder.
    File(PathBuf),
    /// A built-in shape.
    Builtin(Shape, ShapeParameters),
}

/// Per-field material overrides (`[object.material]`).
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct MaterialOverride {
    pub ka: Option<Vec3>,
    pub kd: Option<Vec3>,
    pub ks: Option<Vec3>,
    pub shininess: Option<f32>,
    pub emission: Option<Vec3>,
}

/// One checked `[[object]]`.
#[derive(Clone, Debug)]
pub(crate) struct ObjectSpec {
    pub source: ModelSource,
    pub name: Option<String>,
    pub fit: bool,
    /// translate · rotate · scale.
    pub transform: Mat4,
    pub material: MaterialOverride,
    /// Line and column of `model` in the scene file (`None` for a model
    /// loaded alone).
    pub position: Option<(usize, usize)>,
}

/// The checked `[camera]` (absent fields are filled in from the fit).
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct CameraSpec {
    pub eye: Option<Vec3>,
    pub target: Option<Vec3>,
    pub up: Option<Vec3>,
    pub fov_y: Option<f32>,
    pub near: Option<f32>,
    pub far: Option<f32>,
}

/// One checked `[[light]]`; absent position and direction default to the
/// camera's eye and viewing direction.
#[derive(Clone, Copy, Debug)]
pub(crate) struct LightSpec {
    pub kind: LightType,
    pub position: Option<Vec3>,
    pub direction: Option<Vec3>,
    pub ambient: Vec3,
    pub diffuse: Vec3,
    pub specular: Vec3,
    pub attenuation: Attenuation,
    pub inner_angle: f32,
    pub outer_angle: f32,
}

/// `[camera] gltf = ...`: a camera of a glTF model, and where the scene
/// file selects it (`None` for `--camera` on the command line).
#[derive(Clone, Debug)]
pub(crate) struct CameraChoice {
    pub selector: GltfCamera,
    pub position: Option<(usize, usize)>,
}

/// A checked scene description, before any model is loaded.
#[derive(Clone, Debug)]
pub(crate) struct SceneSpec {
    pub options: RenderOptions,
    pub camera: Option<CameraSpec>,
    /// A glTF camera to look through (then `camera` is `None`).
    pub gltf_camera: Option<CameraChoice>,
    pub normal_source: NormalSource,
    pub normal_options: NormalOptions,
    pub objects: Vec<ObjectSpec>,
    pub lights: Vec<LightSpec>,
}

impl SceneSpec {
    /// The scene for a model alone: defaults everywhere, `fit = true`.
    pub(crate) fn for_model(source: ModelSource) -> SceneSpec {
        SceneSpec {
            options: RenderOptions::default(),
            camera: None,
            gltf_camera: None,
            normal_source: NormalSource::Auto,
            normal_options: NormalOptions::default(),
            objects: vec![ObjectSpec {
                source,
                name: None,
                fit: true,
                transform: Mat4::IDENTITY,
                material: MaterialOverride::default(),
                position: None,
            }],
            lights: Vec::new(),
        }
    }
}

/// Default spot cone half-angles, degrees.
pub(crate) const DEFAULT_INNER_ANGLE_DEG: f32 = 15.0;
/// See [`DEFAULT_INNER_ANGLE_DEG`].
pub(crate) const DEFAULT_OUTER_ANGLE_DEG: f32 = 25.0;

struct Ctx<'a> {
    origin: &'a Path,
    source: &'a str,
}

impl Ctx<'_> {
    fn error(&self, span: Range<usize>, problem: impl Into<String>) -> SceneError {
        SceneError::at_offset(self.origin, self.source, span.start, problem)
    }

    fn vec3(&self, field: &str, value: &Spanned<[f32; 3]>) -> Result<Vec3, SceneError> {
        let v = Vec3::from_array(*value.get_ref());
        if v.is_finite() {
            Ok(v)
        } else {
            Err(self.error(value.span(), format!("{field} must be finite")))
        }
    }

    fn color(&self, field: &str, value: &Spanned<[f32; 3]>) -> Result<Vec3, SceneError> {
        let v = self.vec3(field, value)?;
        if v.min_element() >= 0.0 {
            Ok(v)
        } else {
            Err(self.error(
                value.span(),
                format!(
                    "{field} must be non-negative, got [{}, {}, {}]",
                    v.x, v.y, v.z
                ),
            ))
        }
    }

    fn direction(&self, field: &str, value: &Spanned<[f32; 3]>) -> Result<Vec3, SceneError> {
        let v = self.vec3(field, value)?;
        if v.length_squared() > 0.0 {
            Ok(v)
        } else {
            Err(self.error(value.span(), format!("{field} must not be the zero vector")))
        }
    }

    fn opt_color(
        &self,
        field: &str,
        v: Option<&Spanned<[f32; 3]>>,
    ) -> Result<Option<Vec3>, SceneError> {
        v.map(|v| self.color(field, v)).transpose()
    }
}

/// Parses and checks a TOML scene. `origin` names the file in messages and
/// anchors relative model paths.
pub(crate) fn parse_scene(source: &str, origin: &Path) -> Result<SceneSpec, SceneError> {
    let file: SceneFile = toml::from_str(source).map_err(|e| {
        let message = e.message().trim().to_owned();
        match e.span() {
            Some(span) => SceneError::at_offset(origin, source, span.start, message),
            None => SceneError::new(origin, message),
        }
    })?;
    let ctx = Ctx { origin, source };
    let options = image_and_shading(&ctx, &file)?;

    let gltf_camera = file
        .camera
        .as_ref()
        .map(|c| gltf_camera(&ctx, c))
        .transpose()?
        .flatten();
    let camera = match gltf_camera {
        Some(_) => None,
        None => file.camera.as_ref().map(|c| camera(&ctx, c)).transpose()?,
    };

    let weighting = file.normals.weighting.map(|w| match w {
        WeightingName::Uniform => Weighting::Uniform,
        WeightingName::Area => Weighting::Area,
        WeightingName::Angle => Weighting::Angle,
        WeightingName::Max => Weighting::Max,
    });
    let mut normal_options = NormalOptions::default();
    if let Some(w) = weighting {
        normal_options.weighting = w;
    }
    if let Some(crease) = &file.normals.crease {
        let c = *crease.get_ref();
        if !(c.is_finite() && (0.0..=180.0).contains(&c)) {
            return Err(ctx.error(
                crease.span(),
                format!("crease must lie in 0..=180 degrees, got {c}"),
            ));
        }
        normal_options.crease_angle_deg = c;
    }
    if file.normals.weld == Some(false) {
        normal_options.weld_tolerance = None;
    }

    if file.objects.is_empty() {
        return Err(SceneError::new(
            origin,
            "the scene has no [[object]]: add at least one, e.g. [[object]] model = \"builtin:uv_sphere\"",
        ));
    }
    let objects = file
        .objects
        .iter()
        .map(|o| object(&ctx, o))
        .collect::<Result<Vec<_>, _>>()?;
    let lights = file
        .lights
        .iter()
        .map(|l| light(&ctx, l))
        .collect::<Result<Vec<_>, _>>()?;
    Ok(SceneSpec {
        options,
        camera,
        gltf_camera,
        normal_source: file.normals.source.unwrap_or_default(),
        normal_options,
        objects,
        lights,
    })
}

fn image_and_shading(ctx: &Ctx<'_>, file: &SceneFile) -> Result<RenderOptions, SceneError> {
    let mut options = RenderOptions::default();
    let image = &file.image;
    for (field, value, target) in [
        ("width", &image.width, &mut options.width),
        ("height", &image.height, &mut options.height),
    ] {
        if let Some(v) = value {
            let n = *v.get_ref();
            if n == 0 {
                return Err(ctx.error(v.span(), format!("image {field} must be at least 1")));
            }
            if n > MAX_IMAGE_SIZE {
                return Err(ctx.error(
                    v.span(),
                    format!("image {field} {n} is over the limit of {MAX_IMAGE_SIZE}"),
                ));
            }
            *target = n;
        }
    }
    if let Some(b) = &image.background {
        options.background = ctx.color("background", b)?;
    }
    if let Some(c) = image.color {
        options.encoding = match c {
            ColorName::Srgb => Encoding::Srgb,
            ColorName::Linear => Encoding::Linear,
        };
    }
    if let Some(s) = &image.ssaa {
        let n = *s.get_ref();
        if !(1..=4).contains(&n) {
            return Err(ctx.error(
                s.span(),
                format!("ssaa must be 1, 2, 3 or 4 (samples per pixel side), got {n}"),
            ));
        }
        options.ssaa = n;
    }
    let shading = &file.shading;
    if let Some(m) = &shading.method {
        options.method = match *m.get_ref() {
            MethodName::Flat => Method::Flat,
            MethodName::Gouraud => Method::Gouraud,
            MethodName::Phong => Method::Phong,
            MethodName::Adaptive => Method::Adaptive,
        };
    }
    if let Some(s) = shading.specular {
        options.specular = match s {
            SpecularName::Reflect => Specular::Reflect,
            SpecularName::Halfway => Specular::Halfway,
        };
    }
    if let Some(t) = shading.two_sided {
        options.two_sided = t;
    }
    if let Some(c) = shading.cull {
        options.cull = match c {
            CullName::None => CullMode::None,
            CullName::Back => CullMode::Back,
            CullName::Front => CullMode::Front,
        };
    }
    if let Some(f) = shading.flat_normal {
        options.flat_normal = match f {
            FlatNormalName::VertexMean => FlatNormal::VertexMean,
            FlatNormalName::Geometric => FlatNormal::Geometric,
        };
    }
    Ok(options)
}

/// `[camera] gltf`: a name (string) or an index (non-negative integer),
/// and nothing else in the table.
fn gltf_camera(ctx: &Ctx<'_>, c: &CameraSection) -> Result<Option<CameraChoice>, SceneError> {
    let Some(value) = &c.gltf else {
        return Ok(None);
    };
    let others = [
        ("eye", c.eye.as_ref().map(Spanned::span)),
        ("target", c.target.as_ref().map(Spanned::span)),
        ("up", c.up.as_ref().map(Spanned::span)),
        ("fov_y", c.fov_y.as_ref().map(Spanned::span)),
        ("near", c.near.as_ref().map(Spanned::span)),
        ("far", c.far.as_ref().map(Spanned::span)),
    ];
    if let Some((key, Some(span))) = others.into_iter().find(|(_, s)| s.is_some()) {
        return Err(ctx.error(
            span,
            format!(
                "'{key}' cannot be combined with gltf: the glTF camera sets the whole view (its node transform, yfov, znear, zfar)"
            ),
        ));
    }
    let selector = match value.get_ref() {
        toml::Value::String(name) if !name.is_empty() => GltfCamera::Name(name.clone()),
        toml::Value::Integer(i) if *i >= 0 => match usize::try_from(*i) {
            Ok(i) => GltfCamera::Index(i),
            Err(_) => return Err(ctx.error(value.span(), format!("camera index {i} is too large"))),
        },
        other => {
            return Err(ctx.error(
                value.span(),
                format!(
                    "gltf must be a camera name (a non-empty string) or index (an integer >= 0), got {other}"
                ),
            ));
        }
    };
    Ok(Some(CameraChoice {
        selector,
        position: Some(crate::error::line_column(ctx.source, value.span().start)),
    }))
}

fn camera(ctx: &Ctx<'_>, c: &CameraSection) -> Result<CameraSpec, SceneError> {
    let spec = CameraSpec {
        eye: c.eye.as_ref().map(|v| ctx.vec3("eye", v)).transpose()?,
        target: c
            .target
            .as_ref()
            .map(|v| ctx.vec3("target", v))
            .transpose()?,
        up: c.up.as_ref().map(|v| ctx.direction("up", v)).transpose()?,
        fov_y: c.fov_y.as_ref().map(|v| *v.get_ref()),
        near: c.near.as_ref().map(|v| *v.get_ref()),
        far: c.far.as_ref().map(|v| *v.get_ref()),
    };
    if let (Some(f), Some(span)) = (spec.fov_y, c.fov_y.as_ref().map(Spanned::span))
        && !(f.is_finite() && f > 0.0 && f < 180.0)
    {
        return Err(ctx.error(
            span,
            format!("fov_y must lie strictly between 0 and 180 degrees, got {f}"),
        ));
    }
    if let (Some(n), Some(span)) = (spec.near, c.near.as_ref().map(Spanned::span))
        && !(n.is_finite() && n > 0.0)
    {
        return Err(ctx.error(span, format!("near must be finite and positive, got {n}")));
    }
    if let (Some(f), Some(span)) = (spec.far, c.far.as_ref().map(Spanned::span)) {
        let near = spec.near.unwrap_or(0.0);
        if !(f.is_finite() && f > near) {
            return Err(ctx.error(
                span,
                format!("far must be finite and greater than near, got {f}"),
            ));
        }
    }
    if let (Some(eye), Some(target), Some(span)) =
        (spec.eye, spec.target, c.target.as_ref().map(Spanned::span))
        && eye == target
    {
        return Err(ctx.error(span, "target must differ from eye"));
    }
    Ok(spec)
}

fn object(ctx: &Ctx<'_>, o: &ObjectSection) -> Result<ObjectSpec, SceneError> {
    let model = o.model.get_ref();
    let model_span = o.model.span();
    let parameters: [(&'static str, Option<Range<usize>>); 14] = [
        ("radius", o.radius.as_ref().map(Spanned::span)),
        ("slices", o.slices.as_ref().map(Spanned::span)),
        ("stacks", o.stacks.as_ref().map(Spanned::span)),
        ("level", o.level.as_ref().map(Spanned::span)),
        ("major_radius", o.major_radius.as_ref().map(Spanned::span)),
        ("minor_radius", o.minor_radius.as_ref().map(Spanned::span)),
        (
            "major_segments",
            o.major_segments.as_ref().map(Spanned::span),
        ),
        (
            "minor_segments",
            o.minor_segments.as_ref().map(Spanned::span),
        ),
        ("semi_axes", o.semi_axes.as_ref().map(Spanned::span)),
        ("size", o.size.as_ref().map(Spanned::span)),
        ("subdivisions", o.subdivisions.as_ref().map(Spanned::span)),
        ("cells", o.cells.as_ref().map(Spanned::span)),
        ("jitter", o.jitter.as_ref().map(Spanned::span)),
        ("seed", o.seed.as_ref().map(Spanned::span)),
    ];
    let source = if let Some(name) = model.strip_prefix("builtin:") {
        let Some(shape) = Shape::from_name(name) else {
            return Err(ctx.error(
                model_span,
                format!("unknown built-in shape '{name}' (known: {})", Shape::list()),
            ));
        };
        for (parameter, span) in &parameters {
            if let Some(span) = span
                && !shape.parameters().contains(parameter)
            {
                return Err(ctx.error(
                    span.clone(),
                    format!(
                        "builtin:{name} takes no parameter '{parameter}' (it takes: {})",
                        shape.parameters().join(", ")
                    ),
                ));
            }
        }
        let get_f = |v: &Option<Spanned<f32>>| v.as_ref().map(|v| *v.get_ref());
        let get_u = |v: &Option<Spanned<u32>>| v.as_ref().map(|v| *v.get_ref());
        let p = ShapeParameters {
            radius: get_f(&o.radius),
            slices: get_u(&o.slices),
            stacks: get_u(&o.stacks),
            level: get_u(&o.level),
            major_radius: get_f(&o.major_radius),
            minor_radius: get_f(&o.minor_radius),
            major_segments: get_u(&o.major_segments),
            minor_segments: get_u(&o.minor_segments),
            semi_axes: o.semi_axes.as_ref().map(|v| *v.get_ref()),
            size: get_f(&o.size),
            subdivisions: get_u(&o.subdivisions),
            cells: get_u(&o.cells),
            jitter: get_f(&o.jitter),
            seed: o.seed.as_ref().map(|v| *v.get_ref()),
        };
        // Check the ranges now, so the message points at the parameter.
        if let Err((parameter, problem)) = crate::builtin::build_check(shape, &p) {
            let span = parameters
                .iter()
                .find(|(n, _)| *n == parameter)
                .and_then(|(_, s)| s.clone())
                .unwrap_or(model_span);
            return Err(ctx.error(span, problem));
        }
        ModelSource::Builtin(shape, p)
    } else {
        if let Some((parameter, Some(span))) = parameters.iter().find(|(_, s)| s.is_some()) {
            return Err(ctx.error(
                span.clone(),
                format!(
                    "'{parameter}' is a built-in shape parameter, but model '{model}' is a file"
                ),
            ));
        }
        if model.trim().is_empty() {
            return Err(ctx.error(model_span, "model must name a file or a built-in shape"));
        }
        let folder = ctx.origin.parent().unwrap_or(Path::new(""));
        ModelSource::File(folder.join(model))
    };

    let translate = o
        .translate
        .as_ref()
        .map(|v| ctx.vec3("translate", v))
        .transpose()?;
    let rotate = o
        .rotate
        .as_ref()
        .map(|v| ctx.vec3("rotate", v))
        .transpose()?;
    let scale = match &o.scale {
        None => Vec3::ONE,
        Some(s) => {
            let v = match *s.get_ref() {
                Scale::Uniform(k) => Vec3::splat(k),
                Scale::PerAxis(a) => Vec3::from_array(a),
            };
            if !(v.is_finite() && v.abs().min_element() > 0.0) {
                return Err(ctx.error(s.span(), "scale must be finite and non-zero"));
            }
            v
        }
    };
    let rotation = rotate.map_or(Quat::IDENTITY, |r| {
        let r = r * (std::f32::consts::PI / 180.0);
        Quat::from_euler(EulerRot::ZYX, r.z, r.y, r.x)
    });
    let transform =
        Mat4::from_scale_rotation_translation(scale, rotation, translate.unwrap_or(Vec3::ZERO));

    let material = match &o.material {
        None => MaterialOverride::default(),
        Some(m) => {
            let shininess = match &m.shininess {
                Some(s) if !(s.get_ref().is_finite() && *s.get_ref() >= 0.0) => {
                    return Err(ctx.error(
                        s.span(),
                        format!(
                            "shininess must be finite and non-negative, got {}",
                            s.get_ref()
                        ),
                    ));
                }
                Some(s) => Some(*s.get_ref()),
                None => None,
            };
            MaterialOverride {
                ka: ctx.opt_color("ka", m.ka.as_ref())?,
                kd: ctx.opt_color("kd", m.kd.as_ref())?,
                ks: ctx.opt_color("ks", m.ks.as_ref())?,
                shininess,
                emission: ctx.opt_color("emission", m.emission.as_ref())?,
            }
        }
    };
    Ok(ObjectSpec {
        source,
        name: o.name.clone(),
        fit: o.fit.unwrap_or(false),
        transform,
        material,
        position: Some(crate::error::line_column(ctx.source, model_span.start)),
    })
}

fn light(ctx: &Ctx<'_>, l: &LightSection) -> Result<LightSpec, SceneError> {
    let kind = l.kind.unwrap_or_default();
    let kind_name = match kind {
        LightType::Point => "point",
        LightType::Directional => "directional",
        LightType::Spot => "spot",
    };
    if kind == LightType::Directional
        && let Some(p) = &l.position
    {
        return Err(ctx.error(
            p.span(),
            "a directional light has no position (give its direction)",
        ));
    }
    if kind == LightType::Point
        && let Some(d) = &l.direction
    {
        return Err(ctx.error(
            d.span(),
            "a point light has no direction (use type = \"spot\")",
        ));
    }
    if kind != LightType::Spot
        && let Some(angle) = l.inner_angle.as_ref().or(l.outer_angle.as_ref())
    {
        return Err(ctx.error(
            angle.span(),
            format!("a {kind_name} light has no cone angles"),
        ));
    }
    if kind == LightType::Directional
        && let Some(a) = &l.attenuation
    {
        return Err(ctx.error(a.span(), "a directional light has no attenuation"));
    }
    if kind == LightType::Directional
        && let Some(r) = &l.range
    {
        return Err(ctx.error(r.span(), "a directional light has no range"));
    }
    let position = l
        .position
        .as_ref()
        .map(|v| ctx.vec3("position", v))
        .transpose()?;
    let direction = l
        .direction
        .as_ref()
        .map(|v| ctx.direction("direction", v))
        .transpose()?;
    let ambient = ctx
        .opt_color("ambient", l.ambient.as_ref())?
        .unwrap_or(Vec3::ZERO);
    let diffuse = ctx
        .opt_color("diffuse", l.diffuse.as_ref())?
        .unwrap_or(Vec3::ONE);
    let specular = ctx
        .opt_color("specular", l.specular.as_ref())?
        .unwrap_or(diffuse);
    let attenuation = match &l.attenuation {
        None => Attenuation::NONE,
        Some(a) => {
            let [c, b, q] = *a.get_ref();
            Attenuation::new(c, b, q)
                .map_err(|e| ctx.error(a.span(), format!("attenuation: {e}")))?
        }
    };
    let attenuation = match &l.range {
        None => attenuation,
        Some(r) => {
            let range = *r.get_ref();
            attenuation
                .with_range(range)
                .map_err(|e| ctx.error(r.span(), e.to_string()))?
        }
    };
    let inner = l
        .inner_angle
        .as_ref()
        .map_or(DEFAULT_INNER_ANGLE_DEG, |v| *v.get_ref());
    let outer = l
        .outer_angle
        .as_ref()
        .map_or(DEFAULT_OUTER_ANGLE_DEG, |v| *v.get_ref());
    if kind == LightType::Spot {
        if let Some(o) = &l.outer_angle
            && !(outer > 0.0 && outer <= 90.0)
        {
            return Err(ctx.error(
                o.span(),
                format!("outer_angle must lie in (0, 90] degrees, got {outer}"),
            ));
        }
        if !(inner >= 0.0 && inner <= outer) {
            let span = l
                .inner_angle
                .as_ref()
                .or(l.outer_angle.as_ref())
                .map(Spanned::span);
            let problem =
                format!("inner_angle must lie in [0, outer_angle = {outer}] degrees, got {inner}");
            return Err(match span {
                Some(span) => ctx.error(span, problem),
                None => SceneError::new(ctx.origin, problem),
            });
        }
    }
    Ok(LightSpec {
        kind,
        position,
        direction,
        ambient,
        diffuse,
        specular,
        attenuation,
        inner_angle: inner.to_radians(),
        outer_angle: outer.to_radians(),
    })
}
