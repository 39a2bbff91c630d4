//! Wavefront OBJ and MTL through tobj.
//!
//! tobj does the parsing (`triangulate: true` = fan triangulation,
//! `single_index: true` = one vertex per distinct (v, vt, vn) triple). Before
//! tobj sees the text, [`scan_obj`] checks every face index (a few malformed
//! indices would overflow inside tobj). When tobj or the mesh rejects the
//! file, a second, full scan (positions and normals too: malformed,
//! non-finite, w = 0) finds the line and column for the message, since tobj
//! itself reports no positions.
//!
//! A missing MTL library is a **warning** (a note; the objects get the
//! default material): models are often passed around without it. A present
//! but malformed MTL library is an **error** that names the MTL (with the
//! line and column) and the OBJ that refers to it.

use std::cell::RefCell;
use std::io::Cursor;
use std::path::{Path, PathBuf};

use glam::Vec3;
use lucerna_mesh::Mesh;
use lucerna_reflection::Material;

use crate::SceneError;
use crate::model::{LoadedModel, ModelObject, NamedMaterial, make_material, mesh_error};

/// Loads an OBJ file from its text. `file` is used for messages and to find
/// MTL libraries (relative to its folder).
pub(crate) fn load_obj_source(file: &Path, text: &str) -> Result<LoadedModel, SceneError> {
    scan_obj(file, text, false)?;
    // When tobj or the mesh rejects the file, the full scan finds the line.
    let located = || scan_obj(file, text, true).err();
    let folder = file.parent().map(Path::to_path_buf).unwrap_or_default();
    let notes = RefCell::new(Vec::new());
    let mtl_error: RefCell<Option<SceneError>> = RefCell::new(None);
    let options = tobj::LoadOptions {
        single_index: true,
        triangulate: true,
        ignore_points: true,
        ignore_lines: true,
    };
    let loader = |name: &Path| load_mtl(file, &folder, name, &notes, &mtl_error);
    let (models, materials) =
        tobj::load_obj_buf(&mut Cursor::new(text.as_bytes()), &options, loader).map_err(|e| {
            located().unwrap_or_else(|| SceneError::new(file, format!("malformed OBJ: {e}")))
        })?;
    if let Some(error) = mtl_error.into_inner() {
        return Err(error.referred_to_by(file, "material library"));
    }
    let mut notes = notes.into_inner();
    let tobj_materials = materials.unwrap_or_default();

    let defaults = Material::default();
    let mut mapped = Vec::with_capacity(tobj_materials.len());
    for m in &tobj_materials {
        let what = format!("material '{}'", m.name);
        let get = |v: Option<[f32; 3]>, d: Vec3| v.map_or(d, Vec3::from_array);
        let material = make_material(
            file,
            &what,
            get(m.ambient, defaults.ka()),
            get(m.diffuse, defaults.kd()),
            get(m.specular, defaults.ks()),
            m.shininess.unwrap_or(defaults.shininess()),
            get(m.emissive, defaults.emission()),
        )?;
        if m.diffuse_texture.is_some() || m.ambient_texture.is_some() {
            notes.push(format!(
                "textures ignored: {} material '{}' uses a colour texture (map_Kd/map_Ka); its Kd/Ka colour is used",
                file.display(),
                m.name
            ));
        }
        mapped.push(material);
    }

    let stem = file
        .file_stem()
        .map_or_else(|| "obj".to_owned(), |s| s.to_string_lossy().into_owned());
    let mut objects = Vec::with_capacity(models.len());
    let mut missing_material = false;
    for model in models {
        let mesh = model.mesh;
        if mesh.indices.is_empty() {
            continue;
        }
        let name = if model.name.is_empty() || model.name == "unnamed_object" {
            stem.clone()
        } else {
            model.name.clone()
        };
        let positions: Vec<Vec3> = mesh
            .positions
            .chunks_exact(3)
            .map(|c| Vec3::new(c[0], c[1], c[2]))
            .collect();
        if mesh.indices.len() % 3 != 0 {
            return Err(SceneError::new(
                file,
                format!(
                    "object '{name}': triangulation left {} indices, not a multiple of 3",
                    mesh.indices.len()
                ),
            ));
        }
        let indices: Vec<[u32; 3]> = mesh
            .indices
            .chunks_exact(3)
            .map(|c| [c[0], c[1], c[2]])
            .collect();
        let what = format!("object '{name}'");
        let mut built = Mesh::new(positions, indices)
            .map_err(|e| located().unwrap_or_else(|| mesh_error(file, &what, e)))?;
        if !mesh.normals.is_empty() {
            if mesh.normals.len() == mesh.positions.len() {
                let normals: Vec<Vec3> = mesh
                    .normals
                    .chunks_exact(3)
                    .map(|c| Vec3::new(c[0], c[1], c[2]))
                    .collect();
                built = built
                    .with_normals(normals)
                    .map_err(|e| located().unwrap_or_else(|| mesh_error(file, &what, e)))?;
            } else {
                notes.push(format!(
                    "{}: object '{name}' has normals on only some face vertices; they are ignored and computed",
                    file.display()
                ));
            }
        }
        let (material, material_name) = match mesh.material_id {
            Some(id) if id < mapped.len() => (mapped[id], Some(tobj_materials[id].name.clone())),
            _ => {
                missing_material |= !tobj_materials.is_empty();
                (Material::default(), None)
            }
        };
        let name = match &material_name {
            Some(m) if objects.iter().any(|o: &ModelObject| o.name == name) => {
                format!("{name} ({m})")
            }
            _ => name,
        };
        objects.push(ModelObject {
            name,
            mesh: built,
            material,
            material_name,
            model_from_object: glam::Mat4::IDENTITY,
        });
    }
    if missing_material {
        notes.push(format!(
            "{}: some faces use no material or an undefined one; they get the default material",
            file.display()
        ));
    }
    if objects.is_empty() {
        return Err(located().unwrap_or_else(|| SceneError::new(file, "the OBJ file has no faces")));
    }
    let materials = tobj_materials
        .iter()
        .zip(&mapped)
        .map(|(m, &material)| NamedMaterial {
            name: m.name.clone(),
            material,
        })
        .collect();
    Ok(LoadedModel {
        objects,
        lights: Vec::new(),
        cameras: Vec::new(),
        materials,
        notes,
    })
}

/// tobj's material loader: reads `name` relative to the OBJ's folder. A
/// missing file is a note; a malformed one is recorded as the error.
fn load_mtl(
    obj: &Path,
    folder: &Path,
    name: &Path,
    notes: &RefCell<Vec<String>>,
    error: &RefCell<Option<SceneError>>,
) -> tobj::MTLLoadResult {
    let path: PathBuf = folder.join(name);
    let empty = || Ok((Vec::new(), Default::default()));
    if let Ok(meta) = std::fs::metadata(&path)
        && !meta.is_file()
    {
        notes.borrow_mut().push(format!(
            "{}: material library '{}' is not a regular file; default materials used",
            obj.display(),
            path.display()
        ));
        return empty();
    }
    let text = match std::fs::read(&path) {
        Ok(bytes) => bytes,
        Err(e) => {
            notes.borrow_mut().push(format!(
                "{}: material library '{}' could not be read ({e}); default materials used",
                obj.display(),
                path.display()
            ));
            return empty();
        }
    };
    let Ok(text) = String::from_utf8(text) else {
        error
            .borrow_mut()
            .get_or_insert_with(|| SceneError::new(&path, "malformed MTL: not UTF-8 text"));
        return empty();
    };
    if let Err(e) = scan_mtl(&path, &text) {
        error.borrow_mut().get_or_insert(e);
        return empty();
    }
    match tobj::load_mtl_buf(&mut Cursor::new(text.as_bytes())) {
        Ok(result) => Ok(result),
        Err(e) => {
            error
                .borrow_mut()
                .get_or_insert_with(|| SceneError::new(&path, format!("malformed MTL: {e}")));
            empty()
        }
    }
}

/// Words of a line with their 1-based character columns.
fn words(line: &str) -> impl Iterator<Item = (usize, &str)> {
    line.split_whitespace()
        .map(move |w| (column_of(line, w), w))
}

/// 1-based character column of `word`, a sub-slice of `line`.
fn column_of(line: &str, word: &str) -> usize {
    let byte = word.as_ptr() as usize - line.as_ptr() as usize;
    line[..byte].chars().count() + 1
}

/// Checks what tobj does not report well: face indices (0, out of range,
/// malformed) and positions and normals (malformed, non-finite, w = 0).
///
/// One pass, no allocation per line; columns are computed only for the
/// error message. Face indices are always checked (a few malformed ones
/// would overflow inside tobj); numbers only with `check_numbers`, which
/// the loader sets when tobj or the mesh rejected the file, to find the
/// line.
pub(crate) fn scan_obj(file: &Path, text: &str, check_numbers: bool) -> Result<(), SceneError> {
    let mut counts = [0usize; 3]; // v, vt, vn defined so far
    for (number, line) in text.lines().enumerate() {
        let number = number + 1;
        let mut words = line.split_whitespace();
        let Some(keyword) = words.next() else {
            continue;
        };
        let at = |word: &str, problem: String| {
            SceneError::at(file, number, column_of(line, word), problem)
        };
        match keyword {
            "v" | "vn" if !check_numbers => counts[if keyword == "v" { 0 } else { 2 }] += 1,
            "v" | "vn" => {
                let is_position = keyword == "v";
                let what = if is_position {
                    "vertex position"
                } else {
                    "normal"
                };
                let wanted = if is_position { 4 } else { 3 };
                let mut found = 0;
                let mut last = 1.0f32;
                for word in words.by_ref().take(wanted) {
                    match word.parse::<f32>() {
                        Ok(x) if x.is_finite() => last = x,
                        Ok(_) => {
                            return Err(at(word, format!("non-finite {what} component '{word}'")));
                        }
                        Err(_) => {
                            return Err(at(
                                word,
                                format!("malformed {what}: '{word}' is not a number"),
                            ));
                        }
                    }
                    found += 1;
                }
                if found < 3 {
                    return Err(SceneError::at(
                        file,
                        number,
                        1,
                        format!("malformed {what}: needs 3 numbers, found {found}"),
                    ));
                }
                if is_position && found == 4 && words.next().is_none() && last == 0.0 {
                    return Err(SceneError::at(
                        file,
                        number,
                        1,
                        "vertex position with w = 0",
                    ));
                }
                counts[if is_position { 0 } else { 2 }] += 1;
            }
            "vt" => counts[1] += 1,
            "f" | "l" | "p" => {
                for word in words {
                    if let Err(problem) = check_face_vertex(word, counts) {
                        return Err(at(word, problem));
                    }
                }
            }
            _ => {}
        }
    }
    Ok(())
}

fn check_face_vertex(word: &str, counts: [usize; 3]) -> Result<(), String> {
    const WHAT: [&str; 3] = ["vertex", "texture coordinate", "normal"];
    const PLURAL: [&str; 3] = ["vertices", "texture coordinates", "normals"];
    let malformed =
        || format!("malformed face vertex '{word}' (expected v, v/vt, v//vn or v/vt/vn)");
    for (k, part) in word.split('/').enumerate() {
        if k > 2 || (k == 0 && part.is_empty()) {
            return Err(malformed());
        }
        if part.is_empty() {
            continue;
        }
        let what = WHAT[k];
        let count = counts[k];
        let Ok(index) = part.parse::<i64>() else {
            return Err(format!(
                "malformed face vertex '{word}': '{part}' is not an integer"
            ));
        };
        if index != 0 && index.unsigned_abs() <= count as u64 {
            continue;
        }
        if index == 0 {
            return Err(format!("face refers to {what} 0 (OBJ indices start at 1)"));
        }
        let counted = if count == 1 {
            format!("{count} {what} is")
        } else {
            format!("{count} {} are", PLURAL[k])
        };
        let relative = if index < 0 { " (relative)" } else { "" };
        return Err(format!(
            "face refers to {what} {index}{relative}, but only {counted} defined before this line"
        ));
    }
    Ok(())
}

/// Checks the MTL statements tobj parses as numbers, with line and column.
fn scan_mtl(file: &Path, text: &str) -> Result<(), SceneError> {
    for (number, line) in text.lines().enumerate() {
        let number = number + 1;
        let mut words = words(line);
        let Some((_, keyword)) = words.next() else {
            continue;
        };
        let needed = match keyword {
            "Ka" | "Kd" | "Ks" | "Ke" => 3,
            "Ns" | "Ni" | "d" | "Tr" => 1,
            _ => continue,
        };
        let values: Vec<(usize, &str)> = words.collect();
        if values.len() < needed {
            return Err(SceneError::at(
                file,
                number,
                1,
                format!(
                    "malformed MTL: {keyword} needs {needed} number{}, found {}",
                    if needed == 1 { "" } else { "s" },
                    values.len()
                ),
            ));
        }
        for &(column, word) in values.iter().take(needed) {
            match word.parse::<f32>() {
                Ok(x) if x.is_finite() => {}
                _ => {
                    return Err(SceneError::at(
                        file,
                        number,
                        column,
                        format!("malformed MTL: {keyword} value '{word}' is not a finite number"),
                    ));
                }
            }
        }
    }
    Ok(())
}
