//! The suite's renderer: `lucerna_scene::load` and `lucerna_shading::render`.

use std::path::Path;

use image::RgbImage;
use lucerna_shading::{Frame, Method, RenderOptions, Scene};

/// A scene file loaded for the suite: the scene and the options it asks for.
#[derive(Clone, Debug)]
pub struct LoadedCase {
    /// The render-ready scene.
    pub scene: Scene,
    /// The scene file's options; the method is overridden per case.
    pub options: RenderOptions,
}

/// Renders through the real lucerna crates.
pub struct LucernaRenderer;

/// Converts a frame's RGBA pixels to an RGB image (alpha is always 255).
pub fn frame_to_image(frame: &Frame) -> Result<RgbImage, String> {
    RgbImage::from_raw(frame.width, frame.height, frame.rgb8_bytes()).ok_or_else(|| {
        format!(
            "frame of {}x{} has {} pixels",
            frame.width,
            frame.height,
            frame.pixels.len()
        )
    })
}

/// Renders `case` with `method` instead of the scene's own, on the current rayon pool.
pub fn render_with(case: &LoadedCase, method: Method) -> Result<RgbImage, String> {
    let options = RenderOptions {
        method,
        ..case.options
    };
    frame_to_image(&lucerna_shading::render(&case.scene, &options))
}

impl super::Renderer for LucernaRenderer {
    type Scene = LoadedCase;

    fn load(&self, path: &Path) -> Result<LoadedCase, String> {
        let loaded = lucerna_scene::load(path).map_err(|e| e.to_string())?;
        Ok(LoadedCase {
            scene: loaded.scene,
            options: loaded.options,
        })
    }

    fn triangles(&self, scene: &LoadedCase) -> usize {
        scene.scene.triangle_count()
    }

    fn render(&self, scene: &LoadedCase, method: &str) -> Result<RgbImage, String> {
        let method: Method = method
            .parse()
            .map_err(|_| format!("unknown method {method:?}"))?;
        render_with(scene, method)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render_all::Renderer as _;
    use crate::render_all::compare::{Comparison, Rule};
    use lucerna_reflection::{Light, LightKind, Material};

    /// The scene the negative tests perturb: a point-lit sphere with a highlight.
    fn reference_case() -> LoadedCase {
        let path =
            Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets/scenes/sphere-lowpoly.toml");
        LucernaRenderer
            .load(&path)
            .expect("the reference scene loads")
    }

    fn judge_both(golden: &RgbImage, actual: &RgbImage) -> [bool; 2] {
        let comparison = Comparison::of(golden, actual);
        [
            Rule::Exact.judge(&comparison).passed(),
            Rule::Tolerant.judge(&comparison).passed(),
        ]
    }

    #[test]
    fn an_identical_render_passes_both_rules() {
        let case = reference_case();
        for method in Method::ALL {
            let golden = render_with(&case, method).unwrap();
            let again = render_with(&case, method).unwrap();
            assert_eq!(judge_both(&golden, &again), [true, true], "{method}");
        }
    }

    #[test]
    fn a_light_moved_by_one_percent_fails_both_rules() {
        let case = reference_case();
        let (index, light) = case
            .scene
            .lights
            .iter()
            .enumerate()
            .find(|(_, l)| matches!(l.kind(), LightKind::Point { .. }))
            .expect("the reference scene has a point light");
        let LightKind::Point {
            position,
            attenuation,
        } = *light.kind()
        else {
            unreachable!("matched above")
        };
        let moved_kind = LightKind::Point {
            position: position * 1.01,
            attenuation,
        };
        let moved = Light::new(
            moved_kind,
            light.ambient(),
            light.diffuse(),
            light.specular(),
        )
        .unwrap();
        let mut perturbed = case.clone();
        perturbed.scene.lights[index] = moved;
        for method in Method::ALL {
            let golden = render_with(&case, method).unwrap();
            let actual = render_with(&perturbed, method).unwrap();
            assert_eq!(judge_both(&golden, &actual), [false, false], "{method}");
        }
    }

    #[test]
    fn a_shininess_change_fails_both_rules() {
        let case = reference_case();
        let mut perturbed = case.clone();
        for object in &mut perturbed.scene.objects {
            let m = object.material;
            object.material =
                Material::new(m.ka(), m.kd(), m.ks(), m.shininess() * 1.1, m.emission()).unwrap();
        }
        for method in Method::ALL {
            let golden = render_with(&case, method).unwrap();
            let actual = render_with(&perturbed, method).unwrap();
            assert_eq!(judge_both(&golden, &actual), [false, false], "{method}");
        }
    }
}
