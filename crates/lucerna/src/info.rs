//! The text `lucerna info` prints, from the fields of
//! `lucerna_scene::ModelInfo`.

use std::fmt::Write;

use lucerna_reflection::LightKind;
use lucerna_scene::ModelInfo;

/// Formats `info` as an indented, human-readable report.
pub fn report(info: &ModelInfo) -> String {
    let mut s = String::new();
    let d = &info.diagnostics;
    let w = &info.welded;
    let _ = writeln!(s, "file        {}", info.file.display());
    let _ = writeln!(s, "triangles   {}", info.triangles);
    let _ = writeln!(s, "vertices    {}", info.vertices);
    match info.bounds {
        Some(b) => {
            let _ = writeln!(
                s,
                "bounds      min {} max {} (size {})",
                b.min,
                b.max,
                b.size()
            );
        }
        None => {
            let _ = writeln!(s, "bounds      none (no vertices)");
        }
    }
    let _ = writeln!(
        s,
        "normals     {} of {} objects carry vertex normals",
        info.objects_with_normals,
        info.objects.len()
    );
    let _ = writeln!(
        s,
        "mesh        {} degenerate triangles, {} slivers (a corner >= {}°), {} boundary edges, {} non-manifold edges, {} duplicate and {} unused vertices",
        d.degenerate_triangles,
        d.sliver_triangles,
        lucerna_mesh::SLIVER_CORNER_DEGREES,
        d.boundary_edges,
        d.non_manifold_edges,
        d.duplicate_vertices,
        d.unused_vertices
    );
    let _ = writeln!(
        s,
        "welded      {} vertices, {} boundary edges, {} non-manifold edges",
        w.vertices, w.boundary_edges, w.non_manifold_edges
    );
    let _ = writeln!(s, "objects     {}", info.objects.len());
    for o in &info.objects {
        let _ = writeln!(
            s,
            "  {}: {} triangles, {} vertices, normals {}, material {}",
            o.name,
            o.triangles,
            o.vertices,
            if o.has_normals { "yes" } else { "no" },
            o.material.as_deref().unwrap_or("-")
        );
    }
    let _ = writeln!(s, "materials   {}", info.materials.len());
    for m in &info.materials {
        let p = &m.material;
        let _ = writeln!(
            s,
            "  {}: ka {} kd {} ks {} shininess {} emission {}",
            m.name,
            p.ka(),
            p.kd(),
            p.ks(),
            p.shininess(),
            p.emission()
        );
    }
    let _ = writeln!(s, "lights      {}", info.lights.len());
    for l in &info.lights {
        let range = |a: &lucerna_reflection::Attenuation| {
            a.range()
                .map_or_else(String::new, |r| format!(", range {r}"))
        };
        let kind = match l.light.kind() {
            LightKind::Point {
                position,
                attenuation,
            } => format!("point at {position}{}", range(attenuation)),
            LightKind::Directional { direction } => format!("directional towards {direction}"),
            LightKind::Spot {
                position,
                direction,
                attenuation,
                ..
            } => format!(
                "spot at {position} towards {direction}{}",
                range(attenuation)
            ),
        };
        let _ = writeln!(s, "  {}: {kind}, diffuse {}", l.name, l.light.diffuse());
    }
    let _ = writeln!(s, "cameras     {}", info.cameras.len());
    for c in &info.cameras {
        let cam = &c.camera;
        let _ = writeln!(
            s,
            "  {} '{}': eye {} target {} fov_y {}°",
            c.index, c.name, cam.eye, cam.target, cam.fov_y_degrees
        );
    }
    for note in &info.notes {
        let _ = writeln!(s, "note: {note}");
    }
    s
}
