//! Loads each scene or model named on the command line and prints what it
//! holds and how long loading took: `cargo run -p lucerna-scene --example
//! load -- scene.toml model.obj builtin:torus`.

use std::path::Path;
use std::process::ExitCode;

fn main() -> ExitCode {
    let mut status = ExitCode::SUCCESS;
    for arg in std::env::args().skip(1) {
        match lucerna_scene::load(Path::new(&arg)) {
            Ok(loaded) => {
                let s = loaded.stats;
                println!(
                    "{arg}: {} objects, {} triangles, {} vertices, {} lights; load {:.1} ms (normals {:.1} ms, {} computed)",
                    s.objects,
                    s.triangles,
                    s.vertices,
                    s.lights,
                    s.load_ms,
                    s.normals_ms,
                    s.computed_normals
                );
                for note in &loaded.notes {
                    println!("  note: {note}");
                }
            }
            Err(e) => {
                eprintln!("error: {e}");
                status = ExitCode::FAILURE;
            }
        }
    }
    status
}
