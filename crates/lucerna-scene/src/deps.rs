//! The files a scene or model refers to, so that a tool writing output can
//! refuse to overwrite any of them.

use std::path::{Path, PathBuf};

/// How deep scene → model → material references are followed.
const MAX_DEPTH: u32 = 4;

/// Every file `path` refers to, itself included: the models of a TOML scene,
/// the material libraries and texture maps of an OBJ, the external buffers
/// and images of a glTF (.gltf, or the JSON chunk of a .glb). Best effort and infallible: unreadable or malformed
/// files simply contribute no further references (loading reports those
/// errors). Paths are as written, joined to the referring file's folder; a
/// glTF's URIs are percent-decoded first, as the loader reads them.
#[must_use]
pub fn referenced_files(path: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    collect(path, 0, &mut out);
    out
}

fn collect(path: &Path, depth: u32, out: &mut Vec<PathBuf>) {
    if out.iter().any(|p| p == path) {
        return;
    }
    out.push(path.to_path_buf());
    if depth >= MAX_DEPTH {
        return;
    }
    // Only regular files of a sane size are read for references.
    let Ok(meta) = std::fs::metadata(path) else {
        return;
    };
    if !meta.is_file() || meta.len() > 1 << 30 {
        return;
    }
    let folder = path.parent().unwrap_or(Path::new(""));
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    let mut children = Vec::new();
    match ext.as_deref() {
        Some("toml") => {
            if let Ok(text) = std::fs::read_to_string(path)
                && let Ok(table) = text.parse::<toml::Table>()
                && let Some(objects) = table.get("object").and_then(|o| o.as_array())
            {
                for object in objects {
                    if let Some(model) = object.get("model").and_then(|m| m.as_str())
                        && !model.starts_with("builtin:")
                    {
                        children.push(folder.join(model));
                    }
                }
            }
        }
        Some("obj") | Some("mtl") => {
            if let Ok(bytes) = std::fs::read(path) {
                for line in reference_lines(&bytes) {
                    let line = String::from_utf8_lossy(line);
                    let mut words = line.split_whitespace();
                    let Some(keyword) = words.next() else {
                        continue;
                    };
                    let is_ref = REFERRING.contains(&keyword) || keyword.starts_with("map_");
                    if is_ref && let Some(name) = words.last() {
                        children.push(folder.join(name));
                    }
                }
            }
        }
        Some(kind @ ("gltf" | "glb")) => {
            let bytes = std::fs::read(path).unwrap_or_default();
            // A GLB's references are in its JSON chunk (external buffers and
            // images are allowed beside the embedded BIN chunk).
            let json = if kind == "glb" {
                gltf::Glb::from_slice(&bytes).map(|glb| glb.json).ok()
            } else {
                Some(std::borrow::Cow::Borrowed(&bytes[..]))
            };
            if let Some(json) = json
                && let Ok(root) = serde_json::from_slice::<serde_json::Value>(&json)
            {
                for key in ["buffers", "images"] {
                    for item in root
                        .get(key)
                        .and_then(|v| v.as_array())
                        .into_iter()
                        .flatten()
                    {
                        if let Some(uri) = item.get("uri").and_then(|u| u.as_str())
                            && let Some(file) = crate::gltf_loader::uri_file(folder, uri)
                        {
                            children.push(file);
                        }
                    }
                }
            }
        }
        _ => {}
    }
    for child in children {
        collect(&child, depth + 1, out);
    }
}

/// The OBJ and MTL keywords whose line names a file (its last word), with
/// every `map_*` keyword besides.
const REFERRING: [&str; 6] = ["mtllib", "bump", "disp", "decal", "refl", "norm"];

/// The lines of an OBJ or MTL file that hold a referring keyword (the
/// `REFERRING` words or `map_`) anywhere, in file order, each once: a
/// superset of the lines whose first word refers to a file, found with
/// `memchr::memmem` instead of walking every line. On the 1M-triangle
/// anchor OBJ (31 MB, none of the keywords) the check went from ≈ 550 M
/// instructions (every line decoded and split into words) to ≈ 140 M, the
/// file read included (cachegrind, `lucerna render` with and without an
/// existing output file); a line is still judged by its words, as before.
fn reference_lines(bytes: &[u8]) -> Vec<&[u8]> {
    let mut starts: Vec<usize> = REFERRING
        .iter()
        .chain(&["map_"])
        .flat_map(|keyword| memchr::memmem::find_iter(bytes, keyword.as_bytes()))
        .map(|at| memchr::memrchr(b'\n', &bytes[..at]).map_or(0, |newline| newline + 1))
        .collect();
    starts.sort_unstable();
    starts.dedup();
    starts
        .into_iter()
        .map(|start| {
            let rest = &bytes[start..];
            &rest[..memchr::memchr(b'\n', rest).unwrap_or(rest.len())]
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    // The tests against the shipped models are in tests/models.rs (the
    // published package has no assets/).
    #[test]
    fn missing_or_unreadable_files_contribute_only_themselves() {
        let files = referenced_files(Path::new("/nonexistent/scene.toml"));
        assert_eq!(files, [PathBuf::from("/nonexistent/scene.toml")]);
    }

    #[test]
    fn an_objs_material_libraries_are_found_anywhere_in_it() {
        let dir = std::env::temp_dir().join(format!("lucerna-deps-obj-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let mut obj = String::from("# a comment naming mtllib nothing.mtl\r\n");
        for i in 0..1000 {
            obj.push_str(&format!("v {i} 0 0\r\nvn 0 0 1\r\n"));
        }
        // After the vertices, indented, with CRLF; then one after a
        // non-ASCII (Unicode) space, which split_whitespace skips too.
        obj.push_str("  \tmtllib  first.mtl\r\nf 1 2 3\n\u{3000}mtllib second.mtl\nusemtl x\n");
        let path = dir.join("model.obj");
        std::fs::write(&path, &obj).unwrap();
        std::fs::write(
            dir.join("first.mtl"),
            "newmtl x\n  map_Kd tex one.png\nKd 1 1 1\n",
        )
        .unwrap();
        let files = referenced_files(&path);
        std::fs::remove_dir_all(&dir).unwrap();
        assert_eq!(
            files,
            [
                path,
                dir.join("first.mtl"),
                dir.join("one.png"),
                dir.join("second.mtl")
            ]
        );
        // The candidate lines: each line holding a keyword, once, in order
        // (a keyword that is not the first word is a candidate too, and the
        // words decide).
        let text = b"v 1 2 3\nmtllib a.mtl b.mtl\n# bump map_Kd\r\nf 1 2 3\nnorm n.png";
        assert_eq!(
            reference_lines(text),
            [
                &b"mtllib a.mtl b.mtl"[..],
                b"# bump map_Kd\r",
                b"norm n.png"
            ]
        );
        assert!(reference_lines(b"v 1 2 3\nvn 0 0 1\nf 1 2 3\n").is_empty());
    }

    /// A minimal GLB container: a 12-byte header, then one JSON chunk.
    fn glb(json: &str) -> Vec<u8> {
        let mut chunk = json.as_bytes().to_vec();
        while !chunk.len().is_multiple_of(4) {
            chunk.push(b' ');
        }
        let total = 12 + 8 + chunk.len();
        let mut out = Vec::new();
        out.extend_from_slice(b"glTF");
        out.extend_from_slice(&2u32.to_le_bytes());
        out.extend_from_slice(&(total as u32).to_le_bytes());
        out.extend_from_slice(&(chunk.len() as u32).to_le_bytes());
        out.extend_from_slice(b"JSON");
        out.extend_from_slice(&chunk);
        out
    }

    #[test]
    fn a_glbs_external_buffers_and_images_are_listed() {
        let dir = std::env::temp_dir().join(format!("lucerna-deps-glb-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let json = r#"{"asset":{"version":"2.0"},
            "buffers":[{"byteLength":4},{"byteLength":4,"uri":"outside%20it.bin"}],
            "images":[{"uri":"data:image/png;base64,AAAA"},{"uri":"tex.png"}]}"#;
        let path = dir.join("model.glb");
        std::fs::write(&path, glb(json)).unwrap();
        let files = referenced_files(&path);
        // Not a GLB (the same bytes as JSON text): only the file itself.
        let text = dir.join("not-a-container.glb");
        std::fs::write(&text, json).unwrap();
        let text_files = referenced_files(&text);
        std::fs::remove_dir_all(&dir).unwrap();
        assert_eq!(
            files,
            [path, dir.join("outside it.bin"), dir.join("tex.png")],
            "the BIN chunk and data URIs are not files"
        );
        assert_eq!(text_files, [text]);
    }
}
