//! The golden images on disk: `assets/golden/<scene>/<method>.png`.
//!
//! [`GoldenStore::bless`] and [`GoldenStore::remove_stray`] are the only functions
//! in the project that write under `assets/golden/`, and only `--bless` calls them.

use std::collections::BTreeSet;
use std::fs;
use std::io::{self, Write};
use std::path::{Path, PathBuf};

use image::RgbImage;

/// Encodes `image` as an 8-bit RGB PNG (deterministic bytes for the same pixels).
pub fn encode_png(image: &RgbImage) -> Result<Vec<u8>, String> {
    use image::ImageEncoder;
    use image::codecs::png::{CompressionType, FilterType, PngEncoder};
    let mut bytes = Vec::new();
    PngEncoder::new_with_quality(&mut bytes, CompressionType::Best, FilterType::Adaptive)
        .write_image(
            image.as_raw(),
            image.width(),
            image.height(),
            image::ExtendedColorType::Rgb8,
        )
        .map_err(|e| format!("encoding PNG: {e}"))?;
    Ok(bytes)
}

/// Writes `bytes` to `path` atomically: a temporary file in the same folder, flushed,
/// then renamed over `path`, so a reader never sees a half-written file.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> Result<(), String> {
    let folder = path
        .parent()
        .ok_or_else(|| format!("{} has no parent folder", path.display()))?;
    fs::create_dir_all(folder).map_err(|e| format!("creating {}: {e}", folder.display()))?;
    let mut temporary = tempfile::NamedTempFile::new_in(folder)
        .map_err(|e| format!("creating a temporary file in {}: {e}", folder.display()))?;
    temporary
        .write_all(bytes)
        .and_then(|()| temporary.as_file().sync_all())
        .map_err(|e| format!("writing {}: {e}", path.display()))?;
    temporary
        .persist(path)
        .map_err(|e| format!("renaming into {}: {}", path.display(), e.error))?;
    Ok(())
}

/// Writes `image` as a PNG to `path` atomically.
pub fn write_png(path: &Path, image: &RgbImage) -> Result<(), String> {
    write_atomically(path, &encode_png(image)?)
}

/// Reads a PNG as 8-bit RGB; `Ok(None)` when the file does not exist.
pub fn read_png(path: &Path) -> Result<Option<RgbImage>, String> {
    match fs::read(path) {
        Ok(bytes) => image::load_from_memory_with_format(&bytes, image::ImageFormat::Png)
            .map(|decoded| Some(decoded.into_rgb8()))
            .map_err(|e| format!("{}: {e}", path.display())),
        Err(e) if e.kind() == io::ErrorKind::NotFound => Ok(None),
        Err(e) => Err(format!("{}: {e}", path.display())),
    }
}

/// What [`GoldenStore::bless`] did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BlessOutcome {
    /// The golden was missing or different and has been written.
    Written,
    /// The golden already had exactly these pixels; the file was left alone.
    Unchanged,
}

/// The folder of golden images.
#[derive(Clone, Debug)]
pub struct GoldenStore {
    root: PathBuf,
}

impl GoldenStore {
    /// A store rooted at `root` (normally `assets/golden`).
    pub fn new(root: impl Into<PathBuf>) -> GoldenStore {
        GoldenStore { root: root.into() }
    }

    /// The golden's path for one case.
    pub fn path(&self, scene: &str, method: &str) -> PathBuf {
        self.root.join(scene).join(format!("{method}.png"))
    }

    /// The golden for one case, `Ok(None)` when there is none yet.
    pub fn load(&self, scene: &str, method: &str) -> Result<Option<RgbImage>, String> {
        read_png(&self.path(scene, method))
    }

    /// Makes `image` the golden of one case (atomically); keeps the file when its
    /// pixels are already the same, so blessing an unchanged suite changes nothing.
    pub fn bless(
        &self,
        scene: &str,
        method: &str,
        image: &RgbImage,
    ) -> Result<BlessOutcome, String> {
        if self.load(scene, method)?.as_ref() == Some(image) {
            return Ok(BlessOutcome::Unchanged);
        }
        write_png(&self.path(scene, method), image)?;
        Ok(BlessOutcome::Written)
    }

    /// Every file under the store that is not the golden of one of `expected`
    /// (scene, method) cases, sorted. A missing store has no strays.
    pub fn stray(&self, expected: &[(String, String)]) -> Result<Vec<PathBuf>, String> {
        let expected: BTreeSet<PathBuf> = expected
            .iter()
            .map(|(scene, method)| self.path(scene, method))
            .collect();
        let mut stray = Vec::new();
        let mut pending = vec![self.root.clone()];
        while let Some(folder) = pending.pop() {
            let entries = match fs::read_dir(&folder) {
                Ok(entries) => entries,
                Err(e) if e.kind() == io::ErrorKind::NotFound && folder == self.root => continue,
                Err(e) => return Err(format!("{}: {e}", folder.display())),
            };
            for entry in entries {
                let entry = entry.map_err(|e| format!("{}: {e}", folder.display()))?;
                let path = entry.path();
                let kind = entry
                    .file_type()
                    .map_err(|e| format!("{}: {e}", path.display()))?;
                if kind.is_dir() {
                    pending.push(path);
                } else if !expected.contains(&path) {
                    stray.push(path);
                }
            }
        }
        stray.sort();
        Ok(stray)
    }

    /// Deletes a stray golden (from [`GoldenStore::stray`]) and its folder once empty.
    pub fn remove_stray(&self, path: &Path) -> Result<(), String> {
        if !path.starts_with(&self.root) {
            return Err(format!(
                "{} is not under {}",
                path.display(),
                self.root.display()
            ));
        }
        fs::remove_file(path).map_err(|e| format!("removing {}: {e}", path.display()))?;
        if let Some(folder) = path.parent()
            && folder != self.root
            && fs::read_dir(folder).is_ok_and(|mut entries| entries.next().is_none())
        {
            fs::remove_dir(folder).map_err(|e| format!("removing {}: {e}", folder.display()))?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn image(seed: u8) -> RgbImage {
        RgbImage::from_fn(7, 5, |x, y| image::Rgb([seed, x as u8 * 30, y as u8 * 40]))
    }

    fn cases(list: &[(&str, &str)]) -> Vec<(String, String)> {
        list.iter()
            .map(|(s, m)| (s.to_string(), m.to_string()))
            .collect()
    }

    #[test]
    fn png_round_trips_bit_exactly() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("a/b.png");
        write_png(&path, &image(3)).unwrap();
        assert_eq!(read_png(&path).unwrap(), Some(image(3)));
        assert_eq!(read_png(&dir.path().join("missing.png")).unwrap(), None);
        assert_eq!(
            encode_png(&image(3)).unwrap(),
            encode_png(&image(3)).unwrap()
        );
    }

    #[test]
    fn corrupt_png_is_an_error_naming_the_file() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("bad.png");
        fs::write(&path, b"not a png").unwrap();
        let error = read_png(&path).unwrap_err();
        assert!(error.contains("bad.png"), "{error}");
    }

    #[test]
    fn atomic_write_leaves_no_temporary_files() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("x.png");
        write_png(&path, &image(1)).unwrap();
        write_png(&path, &image(2)).unwrap();
        let names: Vec<_> = fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names, vec![std::ffi::OsString::from("x.png")]);
        assert_eq!(read_png(&path).unwrap(), Some(image(2)));
    }

    #[test]
    fn bless_writes_then_keeps_unchanged() {
        let dir = tempfile::tempdir().unwrap();
        let store = GoldenStore::new(dir.path().join("golden"));
        assert_eq!(store.load("s", "flat").unwrap(), None);
        assert_eq!(
            store.bless("s", "flat", &image(1)).unwrap(),
            BlessOutcome::Written
        );
        assert_eq!(
            store.bless("s", "flat", &image(1)).unwrap(),
            BlessOutcome::Unchanged
        );
        assert_eq!(
            store.bless("s", "flat", &image(2)).unwrap(),
            BlessOutcome::Written
        );
        assert_eq!(store.load("s", "flat").unwrap(), Some(image(2)));
    }

    #[test]
    fn stray_goldens_are_found_and_removed() {
        let dir = tempfile::tempdir().unwrap();
        let store = GoldenStore::new(dir.path().join("golden"));
        assert!(store.stray(&cases(&[("s", "flat")])).unwrap().is_empty());
        store.bless("s", "flat", &image(1)).unwrap();
        store.bless("s", "phong", &image(1)).unwrap();
        store.bless("gone", "flat", &image(1)).unwrap();
        let stray = store
            .stray(&cases(&[("s", "flat"), ("s", "phong")]))
            .unwrap();
        assert_eq!(stray, vec![store.path("gone", "flat")]);
        let stray_method = store
            .stray(&cases(&[("s", "flat"), ("gone", "flat")]))
            .unwrap();
        assert_eq!(stray_method, vec![store.path("s", "phong")]);
        store.remove_stray(&stray[0]).unwrap();
        assert!(!dir.path().join("golden/gone").exists());
        assert!(
            store
                .stray(&cases(&[("s", "flat"), ("s", "phong")]))
                .unwrap()
                .is_empty()
        );
        assert!(store.remove_stray(Path::new("/etc/passwd")).is_err());
    }
}
