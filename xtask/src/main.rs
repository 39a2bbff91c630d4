//! Project automation for Lucerna, run as `cargo xtask <command>`
//! (see <https://github.com/matklad/cargo-xtask/>).
//!
//! A thin dispatcher: every command lives in its own module.

mod chart;
mod normals;
mod render_all;

use std::process::ExitCode;

/// A command's entry point: its arguments in, an error message out.
type Command = fn(&[String]) -> Result<(), String>;

/// The commands, their one-line help and their entry points.
const COMMANDS: &[(&str, &str, Command)] = &[
    (
        "normals",
        "angular error and speed of every vertex-normal weighting (accuracy.md §6(1)); \
     writes target/normals.csv",
        normals::run,
    ),
    (
        "render-all",
        "golden-image regression suite: every scene x method against assets/golden/ \
     (--bless, --tolerant, --filter, --threads)",
        render_all::run,
    ),
    (
        "chart",
        "speed against accuracy (issue 6, accuracy.md §6(2)): error vs triangles and vs time; \
     writes docs/chart.csv, charts and accuracy-table.md (--quick, --no-timing, --baseline)",
        chart::run,
    ),
];

fn usage() -> String {
    let mut text = String::from("usage: cargo xtask <command> [options]\n\ncommands:\n");
    for (name, help, _) in COMMANDS {
        text.push_str(&format!("  {name:<10} {help}\n"));
    }
    text
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let Some(command) = args.first() else {
        eprint!("{}", usage());
        return ExitCode::FAILURE;
    };
    match COMMANDS.iter().find(|(name, _, _)| name == command) {
        Some((_, _, run)) => match run(&args[1..]) {
            Ok(()) => ExitCode::SUCCESS,
            Err(message) => {
                eprintln!("xtask {command}: {message}");
                ExitCode::FAILURE
            }
        },
        None if command == "help" || command == "--help" || command == "-h" => {
            print!("{}", usage());
            ExitCode::SUCCESS
        }
        None => {
            eprintln!("unknown command `{command}`\n");
            eprint!("{}", usage());
            ExitCode::FAILURE
        }
    }
}

/// The workspace's `target` directory (honours `CARGO_TARGET_DIR`).
pub(crate) fn target_dir() -> std::path::PathBuf {
    match std::env::var_os("CARGO_TARGET_DIR") {
        Some(dir) => dir.into(),
        None => std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .parent()
            .map_or_else(|| "target".into(), |root| root.join("target")),
    }
}
