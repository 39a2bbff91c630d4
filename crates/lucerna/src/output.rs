//! Image formats and atomic file writing.

use std::fs::File;
use std::io::{self, BufWriter};
use std::path::{Path, PathBuf};

use image::{ImageBuffer, ImageEncoder, Rgb};
use lucerna_shading::Frame;

/// What an output file holds, chosen by its extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OutputFormat {
    /// 8-bit RGB PNG of the encoded frame.
    Png8,
    /// 16-bit RGB PNG encoded from the linear frame.
    Png16,
    /// OpenEXR, RGB 32-bit float, the linear frame.
    Exr,
}

impl OutputFormat {
    /// The format for `path` (`.png` or `.exr`, case-insensitive).
    ///
    /// # Errors
    /// An unsupported extension, in words.
    pub fn from_path(path: &Path, png16: bool) -> Result<OutputFormat, String> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        match ext.as_deref() {
            Some("png") if png16 => Ok(OutputFormat::Png16),
            Some("png") => Ok(OutputFormat::Png8),
            Some("exr") if !png16 => Ok(OutputFormat::Exr),
            Some("exr") => Err("--png16 needs a .png output".to_owned()),
            _ => Err("unsupported output format (use .png or .exr)".to_owned()),
        }
    }

    /// Whether the frame must carry its linear buffer.
    pub fn needs_linear(self) -> bool {
        self != OutputFormat::Png8
    }

    /// Encodes `frame` into `out`.
    ///
    /// # Errors
    /// I/O or encoder errors.
    pub fn write(self, frame: &Frame, out: &mut BufWriter<File>) -> io::Result<()> {
        let (w, h) = (frame.width, frame.height);
        let to_io = |e: image::ImageError| io::Error::other(e.to_string());
        match self {
            OutputFormat::Png8 => image::codecs::png::PngEncoder::new(&mut *out)
                .write_image(&frame.rgb8_bytes(), w, h, image::ExtendedColorType::Rgb8)
                .map_err(to_io),
            OutputFormat::Png16 | OutputFormat::Exr => {
                let linear = frame
                    .linear
                    .as_ref()
                    .ok_or_else(|| io::Error::other("the frame has no linear buffer"))?;
                if self == OutputFormat::Exr {
                    let data: Vec<f32> = linear
                        .as_slice()
                        .iter()
                        .flat_map(|c| c.to_array())
                        .collect();
                    let image: ImageBuffer<Rgb<f32>, Vec<f32>> = ImageBuffer::from_raw(w, h, data)
                        .ok_or_else(|| io::Error::other("frame size mismatch"))?;
                    image
                        .write_to(out, image::ImageFormat::OpenExr)
                        .map_err(to_io)
                } else {
                    let encoding = frame.encoding;
                    let bytes: Vec<u8> = linear
                        .as_slice()
                        .iter()
                        .flat_map(|c| [c.x, c.y, c.z])
                        .flat_map(|v| encoding.encode16(v).to_be_bytes())
                        .collect();
                    image::codecs::png::PngEncoder::new(&mut *out)
                        .write_image(&bytes, w, h, image::ExtendedColorType::Rgb16)
                        .map_err(to_io)
                }
            }
        }
    }
}

/// Checks, before any work, that `path` can be written: its folder exists
/// and `path` is not itself a folder. (The write can still fail later, e.g.
/// on a full disk; then nothing is left behind either.)
///
/// # Errors
/// The problem, in words.
pub fn check_writable(path: &Path) -> Result<(), String> {
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    if path.is_dir() {
        return Err("cannot write: the path is a folder (Is a directory)".to_owned());
    }
    match std::fs::metadata(dir) {
        Ok(meta) if meta.is_dir() => Ok(()),
        Ok(_) => Err(format!("cannot write: '{}' is not a folder", dir.display())),
        Err(e) if e.kind() == io::ErrorKind::NotFound => Err(format!(
            "cannot write: the folder '{}' does not exist (No such file or directory)",
            dir.display()
        )),
        Err(e) => Err(format!("cannot write: '{}': {e}", dir.display())),
    }
}

/// Writes a file through a temporary file in the same folder and a rename,
/// so the destination is either the old file or the complete new one.
///
/// # Errors
/// Creating, writing, flushing or renaming failed (the temporary file is
/// removed).
pub fn write_atomically(
    path: &Path,
    write: impl FnOnce(&mut BufWriter<File>) -> io::Result<()>,
) -> io::Result<()> {
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let temp = dir.join(format!(".{name}.{}.tmp", std::process::id()));
    let result = (|| {
        let mut out = BufWriter::new(File::create(&temp)?);
        write(&mut out)?;
        let file = out.into_inner().map_err(|e| e.into_error())?;
        file.sync_all()?;
        drop(file);
        std::fs::rename(&temp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&temp);
    }
    result
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Write;

    #[test]
    fn formats_by_extension() {
        assert_eq!(
            OutputFormat::from_path(Path::new("a.PNG"), false),
            Ok(OutputFormat::Png8)
        );
        assert_eq!(
            OutputFormat::from_path(Path::new("a.png"), true),
            Ok(OutputFormat::Png16)
        );
        assert_eq!(
            OutputFormat::from_path(Path::new("a.exr"), false),
            Ok(OutputFormat::Exr)
        );
        assert!(OutputFormat::from_path(Path::new("a.jpg"), false).is_err());
        assert!(OutputFormat::from_path(Path::new("a"), false).is_err());
    }

    #[test]
    fn unwritable_destinations_are_found_before_any_work() {
        let dir = std::env::temp_dir();
        assert_eq!(check_writable(&dir.join("lucerna-check.png")), Ok(()));
        assert_eq!(check_writable(Path::new("relative.png")), Ok(()));
        let e = check_writable(Path::new("/nonexistent-lucerna/out.png")).unwrap_err();
        assert!(e.contains("'/nonexistent-lucerna' does not exist"), "{e}");
        let e = check_writable(&dir).unwrap_err();
        assert!(e.contains("folder"), "{e}");
    }

    #[test]
    fn failed_write_leaves_no_file() {
        let dir = std::env::temp_dir().join(format!("lucerna-atomic-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let target = dir.join("out.png");
        let err = write_atomically(&target, |f| {
            f.write_all(b"partial")?;
            Err(io::Error::other("boom"))
        });
        assert!(err.is_err());
        assert!(!target.exists());
        assert_eq!(
            std::fs::read_dir(&dir).unwrap().count(),
            0,
            "temporary file left behind"
        );
        write_atomically(&target, |f| f.write_all(b"whole")).unwrap();
        assert_eq!(std::fs::read(&target).unwrap(), b"whole");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
