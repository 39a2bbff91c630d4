//! Every kind of bad input gives one exact message naming the file (and the
//! line and column where known), never a panic.

use std::path::{Path, PathBuf};

use lucerna_scene::{load, load_toml_str};

/// A fresh folder under the system temp dir, removed on drop.
struct Scratch(PathBuf);

impl Scratch {
    fn new(name: &str) -> Scratch {
        let dir = std::env::temp_dir().join(format!(
            "lucerna-scene-errors-{}-{name}",
            std::process::id()
        ));
        std::fs::create_dir_all(&dir).unwrap();
        Scratch(dir)
    }

    fn write(&self, name: &str, contents: impl AsRef<[u8]>) -> PathBuf {
        let path = self.0.join(name);
        std::fs::write(&path, contents).unwrap();
        path
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn load_error(path: &Path) -> String {
    match load(path) {
        Ok(_) => panic!("{} loaded", path.display()),
        Err(e) => e.to_string(),
    }
}

fn toml_error(source: &str) -> String {
    match load_toml_str(source, Path::new("scene.toml")) {
        Ok(_) => panic!("scene loaded:\n{source}"),
        Err(e) => e.to_string(),
    }
}

fn obj_error(name: &str, text: &str) -> (String, String) {
    let dir = Scratch::new(name);
    let path = dir.write(&format!("{name}.obj"), text);
    (load_error(&path), path.display().to_string())
}

const TRIANGLE: &str = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";

#[test]
fn missing_file() {
    assert_eq!(
        load_error(Path::new("no/such/model.obj")),
        "no/such/model.obj: file not found"
    );
    assert_eq!(
        load_error(Path::new("no/such/scene.toml")),
        "no/such/scene.toml: file not found"
    );
}

#[test]
fn missing_model_named_by_a_scene_points_at_the_scene_line() {
    let e = toml_error("[image]\nwidth = 10\n\n[[object]]\nmodel = \"gone.obj\"\n");
    assert_eq!(e, "scene.toml:5:9: model file 'gone.obj' not found");
}

#[test]
fn unknown_extension_and_unknown_builtin() {
    assert_eq!(
        load_error(Path::new("model.stl")),
        "model.stl: unsupported file type '.stl' (expected .toml, .obj, .gltf, .glb or builtin:<shape>)"
    );
    assert_eq!(
        load_error(Path::new("builtin:teapot")),
        "builtin:teapot: unknown built-in shape 'teapot' (known: uv_sphere, icosphere, torus, ellipsoid, cube, plane, jittered_sphere)"
    );
}

#[test]
fn malformed_obj_position() {
    let (e, path) = obj_error("position", "v 0 0 0\nv 1 zero 0\n");
    assert_eq!(
        e,
        format!("{path}:2:5: malformed vertex position: 'zero' is not a number")
    );
    let (e, path) = obj_error("short", "v 0 0\n");
    assert_eq!(
        e,
        format!("{path}:1:1: malformed vertex position: needs 3 numbers, found 2")
    );
}

#[test]
fn nan_position_in_obj() {
    let (e, path) = obj_error("nan", "v 0 0 0\nv 1 0 0\nv 0 NaN 0\nf 1 2 3\n");
    assert_eq!(
        e,
        format!("{path}:3:5: non-finite vertex position component 'NaN'")
    );
    let (e, path) = obj_error("inf", "v 0 0 0\nvn 0 inf 1\n");
    assert_eq!(e, format!("{path}:2:6: non-finite normal component 'inf'"));
}

#[test]
fn obj_face_referring_to_vertex_zero() {
    let (e, path) = obj_error("zero", &format!("{TRIANGLE}f 0 1 2\n"));
    assert_eq!(
        e,
        format!("{path}:4:3: face refers to vertex 0 (OBJ indices start at 1)")
    );
    let (e, path) = obj_error("zero_vt", &format!("{TRIANGLE}vt 0 0\nf 1/0 2/1 3/1\n"));
    assert_eq!(
        e,
        format!("{path}:5:3: face refers to texture coordinate 0 (OBJ indices start at 1)")
    );
}

#[test]
fn obj_index_out_of_range() {
    let (e, path) = obj_error("range", &format!("{TRIANGLE}f 1 2 4\n"));
    assert_eq!(
        e,
        format!(
            "{path}:4:7: face refers to vertex 4, but only 3 vertices are defined before this line"
        )
    );
    let (e, path) = obj_error("relative", &format!("{TRIANGLE}f -1 -2 -4\n"));
    assert_eq!(
        e,
        format!(
            "{path}:4:9: face refers to vertex -4 (relative), but only 3 vertices are defined before this line"
        )
    );
    let (e, path) = obj_error("normal", &format!("{TRIANGLE}vn 0 0 1\nf 1//1 2//1 3//2\n"));
    assert_eq!(
        e,
        format!(
            "{path}:5:13: face refers to normal 2, but only 1 normal is defined before this line"
        )
    );
    let (e, path) = obj_error("token", &format!("{TRIANGLE}f 1 2 x\n"));
    assert_eq!(
        e,
        format!("{path}:4:7: malformed face vertex 'x': 'x' is not an integer")
    );
}

#[test]
fn obj_without_faces() {
    let (e, path) = obj_error("empty", TRIANGLE);
    assert_eq!(e, format!("{path}: the OBJ file has no faces"));
}

#[test]
fn malformed_mtl_is_an_error_with_its_line() {
    let dir = Scratch::new("mtl");
    let mtl = dir.write("bad.mtl", "newmtl red\nKd 1 0\n");
    let obj = dir.write(
        "m.obj",
        format!("mtllib bad.mtl\nusemtl red\n{TRIANGLE}f 1 2 3\n"),
    );
    assert_eq!(
        load_error(&obj),
        format!(
            "{}:2:1 (material library of {}): malformed MTL: Kd needs 3 numbers, found 2",
            mtl.display(),
            obj.display()
        )
    );
    let mtl = dir.write("nan.mtl", "newmtl red\nNs nan\n");
    let obj = dir.write("n.obj", format!("mtllib nan.mtl\n{TRIANGLE}f 1 2 3\n"));
    assert_eq!(
        load_error(&obj),
        format!(
            "{}:2:4 (material library of {}): malformed MTL: Ns value 'nan' is not a finite number",
            mtl.display(),
            obj.display()
        )
    );
}

#[test]
fn crlf_obj_lines_are_counted_like_lf() {
    let (e, path) = obj_error("crlf", "v 0 0 0\r\nv 1 0 0\r\nv 0 1 0\r\nf 1 2 0\r\n");
    assert_eq!(
        e,
        format!("{path}:4:7: face refers to vertex 0 (OBJ indices start at 1)")
    );
}

// ---------------------------------------------------------------- TOML

#[test]
fn typo_in_a_toml_key() {
    let e = toml_error("[image]\nwidth = 64\nhieght = 48\n[[object]]\nmodel = \"builtin:cube\"\n");
    assert_eq!(
        e,
        "scene.toml:3:1: unknown field `hieght`, expected one of `width`, `height`, `background`, `color`, `ssaa`"
    );
    let e = toml_error(
        "[[object]]\nmodel = \"builtin:cube\"\n[object.material]\nkd = [1, 0, 0]\nshinyness = 3\n",
    );
    assert_eq!(
        e,
        "scene.toml:5:1: unknown field `shinyness`, expected one of `ka`, `kd`, `ks`, `shininess`, `emission`"
    );
    let e = toml_error("[imag]\nwidth = 64\n");
    assert!(
        e.starts_with("scene.toml:1:2: unknown field `imag`, expected one of"),
        "{e}"
    );
}

#[test]
fn wrong_type_in_toml() {
    let e = toml_error("[image]\nwidth = \"wide\"\n[[object]]\nmodel = \"builtin:cube\"\n");
    assert_eq!(
        e,
        "scene.toml:2:9: invalid type: string \"wide\", expected u32"
    );
    let e = toml_error("[[object]]\nmodel = \"builtin:cube\"\ntranslate = [1, 2]\n");
    assert_eq!(
        e,
        "scene.toml:3:13: invalid length 2, expected an array of length 3"
    );
}

#[test]
fn malformed_toml_syntax() {
    let e = toml_error("[image\nwidth = 64\n");
    assert!(e.starts_with("scene.toml:1:7: "), "{e}");
}

#[test]
fn image_size_over_the_limit() {
    let e = toml_error("[image]\nwidth = 16385\n[[object]]\nmodel = \"builtin:cube\"\n");
    assert_eq!(
        e,
        "scene.toml:2:9: image width 16385 is over the limit of 16384"
    );
    let e = toml_error("[image]\nheight = 0\n[[object]]\nmodel = \"builtin:cube\"\n");
    assert_eq!(e, "scene.toml:2:10: image height must be at least 1");
    // The limit itself is accepted.
    let ok = load_toml_str(
        "[image]\nwidth = 16384\nheight = 1\n[[object]]\nmodel = \"builtin:cube\"\n",
        Path::new("s.toml"),
    );
    assert_eq!(ok.unwrap().options.width, lucerna_scene::MAX_IMAGE_SIZE);
}

#[test]
fn adaptive_method_parses_and_unknown_methods_are_named() {
    let ok = load_toml_str(
        "[shading]\nmethod = \"adaptive\"\n[[object]]\nmodel = \"builtin:cube\"\n",
        Path::new("s.toml"),
    );
    assert_eq!(
        ok.unwrap().options.method,
        lucerna_shading::Method::Adaptive
    );
    let e = toml_error("[shading]\nmethod = \"toon\"\n[[object]]\nmodel = \"builtin:cube\"\n");
    assert_eq!(
        e,
        "scene.toml:2:10: unknown variant `toon`, expected one of `flat`, `gouraud`, `phong`, `adaptive`"
    );
}

#[test]
fn scene_without_objects_and_bad_builtin_parameters() {
    assert_eq!(
        toml_error("[image]\nwidth = 8\n"),
        "scene.toml: the scene has no [[object]]: add at least one, e.g. [[object]] model = \"builtin:uv_sphere\""
    );
    assert_eq!(
        toml_error("[[object]]\nmodel = \"builtin:cube\"\nlevel = 2\n"),
        "scene.toml:3:9: builtin:cube takes no parameter 'level' (it takes: size)"
    );
    assert_eq!(
        toml_error("[[object]]\nmodel = \"builtin:icosphere\"\nlevel = 12\n"),
        "scene.toml:3:9: level must lie in 0..=8, got 12"
    );
    assert_eq!(
        toml_error("[[object]]\nmodel = \"bunny.obj\"\nradius = 2\n"),
        "scene.toml:3:10: 'radius' is a built-in shape parameter, but model 'bunny.obj' is a file"
    );
}

#[test]
fn bad_lights_and_camera_in_toml() {
    let object = "[[object]]\nmodel = \"builtin:cube\"\n";
    assert_eq!(
        toml_error(&format!(
            "{object}[[light]]\ntype = \"directional\"\nposition = [1, 2, 3]\n"
        )),
        "scene.toml:5:12: a directional light has no position (give its direction)"
    );
    assert_eq!(
        toml_error(&format!("{object}[[light]]\ndiffuse = [1, -1, 1]\n")),
        "scene.toml:4:11: diffuse must be non-negative, got [1, -1, 1]"
    );
    assert_eq!(
        toml_error(&format!(
            "{object}[[light]]\ntype = \"spot\"\ninner_angle = 40\nouter_angle = 30\n"
        )),
        "scene.toml:5:15: inner_angle must lie in [0, outer_angle = 30] degrees, got 40"
    );
    assert_eq!(
        toml_error(&format!(
            "{object}[[light]]\ndirection = [0, 0, 0]\ntype = \"spot\"\n"
        )),
        "scene.toml:4:13: direction must not be the zero vector"
    );
    assert_eq!(
        toml_error(&format!("{object}[camera]\nfov_y = 180\n")),
        "scene.toml:4:9: fov_y must lie strictly between 0 and 180 degrees, got 180"
    );
    let e = toml_error(&format!("{object}[[light]]\nattenuation = [0, 0, 1]\n"));
    assert!(e.starts_with("scene.toml:4:15: attenuation: "), "{e}");
}

// ---------------------------------------------------------------- glTF

fn base64(bytes: &[u8]) -> String {
    const TABLE: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::new();
    for chunk in bytes.chunks(3) {
        let b = [
            chunk[0],
            *chunk.get(1).unwrap_or(&0),
            *chunk.get(2).unwrap_or(&0),
        ];
        let n = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
        for i in 0..4 {
            if i <= chunk.len() {
                out.push(TABLE[(n >> (18 - 6 * i) & 63) as usize] as char);
            } else {
                out.push('=');
            }
        }
    }
    out
}

/// A one-triangle glTF with embedded buffer: three positions, then three
/// u16 indices. `extra` is spliced into the top-level object.
fn gltf(positions: [[f32; 3]; 3], indices: [u16; 3], extra: &str, node_extra: &str) -> String {
    let bytes = gltf_buffer(positions, indices);
    format!(
        r#"{{
  "asset": {{"version": "2.0"}},
  "scene": 0,
  "scenes": [{{"nodes": [0]}}],
  "nodes": [{{"mesh": 0{node_extra}}}],
  "meshes": [{{"primitives": [{{"attributes": {{"POSITION": 0}}, "indices": 1}}]}}],
  "buffers": [{{"byteLength": {len}, "uri": "data:application/octet-stream;base64,{data}"}}],
  "bufferViews": [
    {{"buffer": 0, "byteOffset": 0, "byteLength": 36}},
    {{"buffer": 0, "byteOffset": 36, "byteLength": 6}}
  ],
  "accessors": [
    {{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]}},
    {{"bufferView": 1, "componentType": 5123, "count": 3, "type": "SCALAR"}}
  ]{extra}
}}"#,
        len = bytes.len(),
        data = base64(&bytes)
    )
}

/// The buffer of [`gltf`]: three positions, three u16 indices, padding.
fn gltf_buffer(positions: [[f32; 3]; 3], indices: [u16; 3]) -> Vec<u8> {
    let mut bytes = Vec::new();
    for p in positions {
        for c in p {
            bytes.extend_from_slice(&c.to_le_bytes());
        }
    }
    for i in indices {
        bytes.extend_from_slice(&i.to_le_bytes());
    }
    bytes.extend_from_slice(&[0, 0]);
    bytes
}

/// The good glTF with its buffer's URI replaced by `uri`.
fn gltf_with_buffer_uri(uri: &str) -> String {
    let text = gltf(GOOD, [0, 1, 2], "", "");
    let start = text.find("\"uri\": \"").unwrap() + 8;
    let end = start + text[start..].find('"').unwrap();
    format!("{}{uri}{}", &text[..start], &text[end..])
}

const GOOD: [[f32; 3]; 3] = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];

fn gltf_error(name: &str, text: &str) -> (String, String) {
    let dir = Scratch::new(name);
    let path = dir.write(&format!("{name}.gltf"), text);
    (load_error(&path), path.display().to_string())
}

#[test]
fn the_synthetic_gltf_is_valid() {
    // The positive control for the cases below.
    let dir = Scratch::new("good");
    let path = dir.write("good.gltf", gltf(GOOD, [0, 1, 2], "", ""));
    let loaded = load(&path).unwrap();
    assert_eq!(loaded.stats.triangles, 1);
}

#[test]
fn malformed_gltf_json() {
    let (e, path) = gltf_error(
        "json",
        "{\n  \"asset\": {\"version\": \"2.0\"},\n  oops\n}\n",
    );
    assert_eq!(
        e,
        format!("{path}:3:3: malformed glTF JSON: key must be a string")
    );
    let (e, path) = gltf_error("empty", "");
    assert_eq!(
        e,
        format!("{path}:1:1: malformed glTF JSON: EOF while parsing a value")
    );
}

#[test]
fn gltf_index_out_of_range() {
    let (e, path) = gltf_error("index", &gltf(GOOD, [0, 1, 3], "", ""));
    assert!(
        e.starts_with(&format!("{path}: mesh '0' primitive 0: ")),
        "{e}"
    );
    assert!(e.contains('3'), "{e}");
}

#[test]
fn gltf_nan_position() {
    let mut bad = GOOD;
    bad[1][2] = f32::NAN;
    let (e, path) = gltf_error("nan", &gltf(bad, [0, 1, 2], "", ""));
    assert_eq!(
        e,
        format!("{path}: mesh '0' primitive 0: POSITION 1 is not finite")
    );
}

#[test]
fn gltf_accessor_overrunning_its_view() {
    let text = gltf(GOOD, [0, 1, 2], "", "").replace(
        r#""componentType": 5126, "count": 3"#,
        r#""componentType": 5126, "count": 4"#,
    );
    let (e, path) = gltf_error("overrun", &text);
    assert_eq!(
        e,
        format!(
            "{path}: mesh '0' primitive 0: POSITION accessor 0: 4 elements from byte 0 overrun buffer view 0 (36 bytes)"
        )
    );
}

#[test]
fn gltf_bad_lights_are_errors_not_panics() {
    let lights = |body: &str| {
        format!(
            r#", "extensionsUsed": ["KHR_lights_punctual"], "extensions": {{"KHR_lights_punctual": {{"lights": [{body}]}}}}"#
        )
    };
    let on_node = r#", "extensions": {"KHR_lights_punctual": {"light": 0}}"#;
    let (e, path) = gltf_error(
        "laser",
        &gltf(GOOD, [0, 1, 2], &lights(r#"{"type": "laser"}"#), on_node),
    );
    assert_eq!(
        e,
        format!(
            "{path}: KHR_lights_punctual light 0: type \"laser\" is not \"directional\", \"point\" or \"spot\""
        )
    );
    let (e, path) = gltf_error(
        "spot",
        &gltf(GOOD, [0, 1, 2], &lights(r#"{"type": "spot"}"#), on_node),
    );
    assert_eq!(
        e,
        format!("{path}: KHR_lights_punctual light 0: a spot light without a 'spot' object")
    );
    let (e, path) = gltf_error(
        "cone",
        &gltf(
            GOOD,
            [0, 1, 2],
            &lights(r#"{"type": "spot", "spot": {"innerConeAngle": 1.0, "outerConeAngle": 0.5}}"#),
            on_node,
        ),
    );
    assert_eq!(
        e,
        format!(
            "{path}: KHR_lights_punctual light 0: cone angles inner 1, outer 0.5 must satisfy 0 <= inner < outer <= pi/2"
        )
    );
    let missing = r#", "extensions": {"KHR_lights_punctual": {"light": 3}}"#;
    let (e, path) = gltf_error(
        "which",
        &gltf(GOOD, [0, 1, 2], &lights(r#"{"type": "point"}"#), missing),
    );
    assert_eq!(
        e,
        format!("{path}: node 0: KHR_lights_punctual light 3 does not exist (1 light defined)")
    );
    let (e, path) = gltf_error("nolights", &gltf(GOOD, [0, 1, 2], "", on_node));
    assert_eq!(
        e,
        format!("{path}: node 0: KHR_lights_punctual light 0 does not exist (0 lights defined)")
    );
}

#[test]
fn gltf_node_cycle_is_an_error() {
    let text = gltf(GOOD, [0, 1, 2], "", r#", "children": [0]"#);
    let (e, path) = gltf_error("cycle", &text);
    assert_eq!(
        e,
        format!("{path}: the node graph has a cycle: node 0 is its own ancestor (through node 0)")
    );
}

#[test]
fn gltf_missing_buffer_file() {
    let text = gltf(GOOD, [0, 1, 2], "", "");
    let start = text.find("\"uri\": \"").unwrap() + 8;
    let end = start + text[start..].find('"').unwrap();
    let text = format!("{}gone.bin{}", &text[..start], &text[end..]);
    let (e, path) = gltf_error("buffer", &text);
    assert_eq!(
        e,
        format!("{path}: buffer 0: cannot read 'gone.bin': No such file or directory (os error 2)")
    );
}

#[test]
fn gltf_buffer_uri_that_does_not_percent_decode() {
    // `%FF` decodes to a byte that is not UTF-8: an error, not a panic.
    let text = gltf(GOOD, [0, 1, 2], "", "");
    let start = text.find("\"uri\": \"").unwrap() + 8;
    let end = start + text[start..].find('"').unwrap();
    let text = format!("{}%FF.bin{}", &text[..start], &text[end..]);
    let result = std::panic::catch_unwind(|| gltf_error("percent", &text));
    let (e, path) = result.expect("no panic");
    assert!(e.starts_with(&format!("{path}: buffer 0: ")), "{e}");
}

#[test]
fn gltf_buffer_uris_are_percent_decoded_before_they_are_checked() {
    // The gltf crate reads `folder/percent-decoded(uri)`; the regular-file
    // check must look at the same path, or a `%2F` smuggles a device or a
    // folder past it.
    let dir = Scratch::new("decoded");
    let buffer = gltf_buffer(GOOD, [0, 1, 2]);
    // Positive: `my%20file.bin` is the file `my file.bin`; it loads, and the
    // CLI's overwrite guard knows the decoded name.
    dir.write("my file.bin", &buffer);
    let path = dir.write("space.gltf", gltf_with_buffer_uri("my%20file.bin"));
    assert_eq!(load(&path).unwrap().stats.triangles, 1);
    let referenced = lucerna_scene::referenced_files(&path);
    assert!(
        referenced.contains(&dir.0.join("my file.bin")),
        "{referenced:?}"
    );
    assert!(!referenced.contains(&dir.0.join("my%20file.bin")));
    // A folder behind an escape: `my%20dir` is the folder `my dir`.
    std::fs::create_dir_all(dir.0.join("my dir")).unwrap();
    let path = dir.write("folder.gltf", gltf_with_buffer_uri("my%20dir"));
    assert_eq!(
        load_error(&path),
        format!(
            "{}: buffer 0: 'my%20dir' is not a regular file",
            path.display()
        )
    );
    // An absolute device path spelled with escapes: `%2Fdev%2Fzero` is
    // `/dev/zero`, which the gltf crate would read until memory runs out.
    // Without decoding the check would look for `folder/%2Fdev%2Fzero`,
    // which does not exist, and let it through (the negative control).
    assert!(!dir.0.join("%2Fdev%2Fzero").exists());
    if Path::new("/dev/zero").exists() {
        let path = dir.write("device.gltf", gltf_with_buffer_uri("%2Fdev%2Fzero"));
        assert_eq!(
            load_error(&path),
            format!(
                "{}: buffer 0: '%2Fdev%2Fzero' is not a regular file",
                path.display()
            )
        );
        // The same device through a file: URI.
        let path = dir.write("scheme.gltf", gltf_with_buffer_uri("file:///dev/zero"));
        assert_eq!(
            load_error(&path),
            format!(
                "{}: buffer 0: 'file:///dev/zero' is not a regular file",
                path.display()
            )
        );
    }
    // A `%` that starts no escape stays a `%`, as in the gltf crate.
    dir.write("100%.bin", &buffer);
    let path = dir.write("percent.gltf", gltf_with_buffer_uri("100%.bin"));
    assert_eq!(load(&path).unwrap().stats.triangles, 1);
}

#[test]
fn gltf_buffer_shorter_than_its_byte_length() {
    let text = gltf(GOOD, [0, 1, 2], "", "");
    assert!(text.contains(r#""byteLength": 44, "uri""#));
    let text = text.replace(r#""byteLength": 44, "uri""#, r#""byteLength": 64, "uri""#);
    let (e, path) = gltf_error("length", &text);
    assert_eq!(
        e,
        format!("{path}: buffer 0: byteLength is 64, but its data has 44 bytes")
    );
}

#[test]
fn a_glb_must_start_with_its_magic() {
    let dir = Scratch::new("magic");
    let path = dir.write("empty.glb", b"");
    assert_eq!(
        load_error(&path),
        format!("{}: not a GLB file (the file is empty)", path.display())
    );
    let path = dir.write("json.glb", b"{\"asset\": {\"version\": \"2.0\"}}");
    assert_eq!(
        load_error(&path),
        format!(
            "{}: not a GLB file (bad magic \"{{\\\"as\", expected \"glTF\")",
            path.display()
        )
    );
    // Negative control: the same JSON named .gltf is read as JSON (and
    // fails later, for having nothing to draw).
    let path = dir.write("json.gltf", b"{\"asset\": {\"version\": \"2.0\"}}");
    assert_eq!(
        load_error(&path),
        format!(
            "{}: the glTF scene has no triangles to draw",
            path.display()
        )
    );
}

#[test]
fn glb_with_a_lying_header() {
    let dir = Scratch::new("glb");
    // Declared length 0: the gltf crate would subtract 12 from it.
    let path = dir.write("short.glb", b"glTF\x02\0\0\0\0\0\0\0JSON");
    assert_eq!(
        load_error(&path),
        format!(
            "{}: malformed GLB: the header declares 0 bytes, but the file has 16 (and a GLB needs at least 20)",
            path.display()
        )
    );
    let path = dir.write("cut.glb", b"glTF\x02\0");
    assert_eq!(
        load_error(&path),
        format!(
            "{}: malformed GLB: the file ends inside its 12-byte header",
            path.display()
        )
    );
    let path = dir.write("v1.glb", b"glTF\x01\0\0\0\x14\0\0\0\0\0\0\0JSON");
    assert_eq!(
        load_error(&path),
        format!(
            "{}: malformed GLB: version 1 (only glTF 2.0 is supported)",
            path.display()
        )
    );
}

#[test]
fn gltf_position_accessor_out_of_range() {
    // The gltf crate's validation would index the accessor list with it.
    let text = gltf(GOOD, [0, 1, 2], "", "").replace(r#""POSITION": 0"#, r#""POSITION": 7"#);
    let (e, path) = gltf_error("position", &text);
    assert_eq!(
        e,
        format!(
            "{path}: mesh 0 primitive 0: attribute POSITION refers to accessor 7, but 2 accessors are defined"
        )
    );
}
