//! `lucerna`: render OBJ, glTF and TOML scenes with flat, Gouraud or Phong
//! shading on the lucerna CPU rasterizer, compare the three methods side by
//! side, and inspect models.
//!
//! This binary is the only part of Lucerna that writes files. It is a thin
//! layer: loading is `lucerna-scene`, rendering is `lucerna-shading`; here
//! live the command line (clap), progress bars (indicatif), timings, and
//! writing images atomically (a temporary file in the output's folder, then
//! a rename, so a failed run never leaves a partial file). It is NOT an
//! interactive viewer.

#![forbid(unsafe_code)]

mod font;
mod info;
mod output;

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use clap::{Args, Parser, Subcommand, ValueEnum};
use indicatif::{ProgressBar, ProgressStyle};
use lucerna_raster::CullMode;
use lucerna_reflection::Specular;
use lucerna_shading::bench_scenes::AnchorSphere;
use lucerna_shading::{Encoding, Frame, Method, RenderOptions, StageTimings};

use crate::output::{OutputFormat, check_writable, write_atomically};

/// Command-line renderer for OBJ and glTF models with flat, Gouraud and
/// Phong shading on a fast CPU rasterizer.
#[derive(Debug, Parser)]
#[command(name = "lucerna", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Render a scene or model to an image (no input: the built-in demo).
    Render(RenderArgs),
    /// Render flat, Gouraud and Phong (or the --methods given) side by side
    /// in one labelled image.
    Compare(CompareArgs),
    /// Print what a model contains: triangles, vertices, bounds, normals,
    /// degenerate/boundary/non-manifold counts, materials, lights, cameras.
    Info {
        /// The model (.obj, .gltf, .glb) or scene (.toml).
        model: PathBuf,
    },
}

/// Options shared by `render` and `compare`.
#[derive(Debug, Args)]
struct SharedArgs {
    /// A scene (.toml), a model (.obj, .gltf, .glb), `builtin:<shape>`, or
    /// `anchor:lo|80k|1m` (the performance anchors' scenes); none = the
    /// built-in demo.
    input: Option<PathBuf>,
    /// Image size (per panel for `compare`), e.g. 1920x1080.
    #[arg(long, value_parser = parse_size, value_name = "WxH")]
    size: Option<(u32, u32)>,
    /// Supersampling per axis: 1 (off), 2, 3 or 4.
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=4))]
    ssaa: Option<u32>,
    /// Linear 8-bit output (no sRGB transfer curve).
    #[arg(long)]
    linear: bool,
    /// Worker threads (default: all cores).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=1024))]
    threads: Option<u32>,
    /// Specular term: the seed's r·v or Blinn's n·h.
    #[arg(long, value_enum)]
    specular: Option<SpecularArg>,
    /// Light back faces with the flipped normal.
    #[arg(long)]
    two_sided: bool,
    /// Which faces to discard.
    #[arg(long, value_enum)]
    cull: Option<CullArg>,
    /// Look through a camera of the glTF model: its name, or its index in
    /// the file's camera list (digits only). Replaces the scene's `[camera]`.
    #[arg(long, value_name = "NAME|INDEX")]
    camera: Option<lucerna_scene::GltfCamera>,
    /// Print the per-stage time breakdown.
    #[arg(long)]
    timings: bool,
}

#[derive(Debug, Args)]
struct RenderArgs {
    #[command(flatten)]
    shared: SharedArgs,
    /// Output image: .png (8-bit, or 16-bit with --png16) or .exr (linear f32).
    #[arg(short, long, default_value = "lucerna.png")]
    output: PathBuf,
    /// Shading method (default: the scene's, else phong).
    #[arg(long, value_enum)]
    method: Option<MethodArg>,
    /// Write a 16-bit PNG (from the linear frame).
    #[arg(long)]
    png16: bool,
    /// Render N timed frames after one warm-up frame.
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=100_000))]
    frames: Option<u32>,
    /// Write frame-time statistics as JSON to this file.
    #[arg(long, value_name = "PATH")]
    stats: Option<PathBuf>,
}

#[derive(Debug, Args)]
struct CompareArgs {
    #[command(flatten)]
    shared: SharedArgs,
    /// Output image (.png).
    #[arg(short, long, default_value = "lucerna-compare.png")]
    output: PathBuf,
    /// The methods to show, left to right, one labelled panel each.
    #[arg(
        long,
        value_enum,
        value_delimiter = ',',
        value_name = "LIST",
        default_value = "flat,gouraud,phong"
    )]
    methods: Vec<MethodArg>,
}

#[derive(Clone, Copy, Debug, ValueEnum)]
enum MethodArg {
    Flat,
    Gouraud,
    Phong,
    Adaptive,
}

#[derive(Clone, Copy, Debug, ValueEnum)]
enum SpecularArg {
    Reflect,
    Halfway,
}

#[derive(Clone, Copy, Debug, ValueEnum)]
enum CullArg {
    None,
    Back,
    Front,
}

fn parse_size(s: &str) -> Result<(u32, u32), String> {
    let (w, h) = s
        .split_once(['x', 'X'])
        .ok_or_else(|| format!("`{s}` is not WIDTHxHEIGHT (e.g. 1920x1080)"))?;
    let parse = |v: &str| {
        v.trim()
            .parse::<u32>()
            .map_err(|_| format!("`{s}` is not WIDTHxHEIGHT (e.g. 1920x1080)"))
    };
    let (w, h) = (parse(w)?, parse(h)?);
    let max = lucerna_scene::MAX_IMAGE_SIZE;
    if w == 0 || h == 0 || w > max || h > max {
        return Err(format!(
            "image size {w}x{h} is out of range (1 to {max} on each side)"
        ));
    }
    Ok((w, h))
}

/// A failure, printed as one `error: ...` line.
#[derive(Debug, thiserror::Error)]
enum CliError {
    #[error("{0}")]
    Scene(#[from] lucerna_scene::SceneError),
    #[error("{path}: {problem}")]
    File { path: PathBuf, problem: String },
    #[error("{0}")]
    Usage(String),
}

impl CliError {
    fn file(path: &Path, problem: impl std::fmt::Display) -> CliError {
        CliError::File {
            path: path.to_path_buf(),
            problem: problem.to_string(),
        }
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let threads = match &cli.command {
        Command::Render(a) => a.shared.threads,
        Command::Compare(a) => a.shared.threads,
        Command::Info { .. } => None,
    };
    let result = match threads {
        Some(n) => match rayon::ThreadPoolBuilder::new()
            .num_threads(n as usize)
            .build()
        {
            Ok(pool) => pool.install(|| run(cli)),
            Err(e) => Err(CliError::Usage(format!("cannot start {n} threads: {e}"))),
        },
        None => run(cli),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

fn run(cli: Cli) -> Result<(), CliError> {
    match cli.command {
        Command::Render(args) => render(&args),
        Command::Compare(args) => compare(&args),
        Command::Info { model } => {
            let info = lucerna_scene::inspect(&model)?;
            print!("{}", info::report(&info));
            Ok(())
        }
    }
}

/// A spinner or bar on stderr, hidden when stderr is not a terminal.
fn progress(len: Option<u64>, message: &str) -> ProgressBar {
    if !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let bar = match len {
        Some(n) => ProgressBar::new(n).with_style(
            ProgressStyle::with_template("{msg} [{bar:30}] {pos}/{len} {elapsed}")
                .unwrap_or_else(|_| ProgressStyle::default_bar())
                .progress_chars("=> "),
        ),
        None => {
            let spinner = ProgressBar::new_spinner();
            spinner.enable_steady_tick(std::time::Duration::from_millis(100));
            spinner
        }
    };
    bar.set_message(message.to_owned());
    bar
}

/// The loaded scene with the command line's options applied.
struct Prepared {
    loaded: lucerna_scene::LoadedScene,
    options: RenderOptions,
    load_ms: f64,
}

fn load(shared: &SharedArgs) -> Result<Prepared, CliError> {
    let start = Instant::now();
    let anchor = shared
        .input
        .as_deref()
        .and_then(Path::to_str)
        .and_then(|s| s.strip_prefix("anchor:"));
    if let Some(camera) = &shared.camera
        && (anchor.is_some() || shared.input.is_none())
    {
        return Err(CliError::file(
            &input_name(shared),
            format!(
                "--camera {camera}: this built-in scene has no glTF model to take cameras from"
            ),
        ));
    }
    let loaded = match (&shared.input, anchor) {
        (_, Some(name)) => anchor_scene(name)?,
        (Some(path), None) => {
            let bar = progress(None, &format!("loading {}", path.display()));
            let options = lucerna_scene::LoadOptions {
                camera: shared.camera.clone(),
            };
            let loaded = lucerna_scene::load_with(path, &options);
            bar.finish_and_clear();
            loaded?
        }
        (None, None) => lucerna_scene::demo(),
    };
    let load_ms = start.elapsed().as_secs_f64() * 1e3;
    let mut options = loaded.options;
    if let Some((w, h)) = shared.size {
        options.width = w;
        options.height = h;
    }
    if let Some(n) = shared.ssaa {
        options.ssaa = n;
    }
    if shared.linear {
        options.encoding = Encoding::Linear;
    }
    if let Some(s) = shared.specular {
        options.specular = match s {
            SpecularArg::Reflect => Specular::Reflect,
            SpecularArg::Halfway => Specular::Halfway,
        };
    }
    if shared.two_sided {
        options.two_sided = true;
    }
    if let Some(c) = shared.cull {
        options.cull = match c {
            CullArg::None => CullMode::None,
            CullArg::Back => CullMode::Back,
            CullArg::Front => CullMode::Front,
        };
    }
    for note in &loaded.notes {
        eprintln!("note: {note}");
    }
    Ok(Prepared {
        loaded,
        options,
        load_ms,
    })
}

/// `anchor:lo`, `anchor:80k`, `anchor:1m`: the performance anchors' scenes
/// (`lucerna_shading::bench_scenes`, the same the criterion benches render).
fn anchor_scene(name: &str) -> Result<lucerna_scene::LoadedScene, CliError> {
    let sphere = AnchorSphere::ALL
        .into_iter()
        .find(|s| s.name() == name)
        .ok_or_else(|| {
            CliError::file(
                Path::new(&format!("anchor:{name}")),
                "unknown anchor scene (expected anchor:lo, anchor:80k or anchor:1m)",
            )
        })?;
    let scene = sphere.scene();
    let stats = lucerna_scene::LoadStats {
        objects: 1,
        triangles: scene.triangle_count(),
        vertices: scene.objects.iter().map(|o| o.mesh.vertex_count()).sum(),
        lights: scene.lights.len(),
        ..lucerna_scene::LoadStats::default()
    };
    Ok(lucerna_scene::LoadedScene {
        options: sphere.options(Method::Phong),
        scene,
        notes: Vec::new(),
        stats,
    })
}

fn input_name(shared: &SharedArgs) -> PathBuf {
    shared
        .input
        .clone()
        .unwrap_or_else(|| PathBuf::from("<demo>"))
}

fn check_options(shared: &SharedArgs, options: &RenderOptions) -> Result<(), CliError> {
    options
        .validate()
        .map_err(|e| CliError::file(&input_name(shared), e))
}

/// Refuses an output path that is the input file or any file the input
/// refers to (a scene's models, an OBJ's material libraries and textures, a
/// glTF's buffers and images).
fn check_not_input(shared: &SharedArgs, output: &Path) -> Result<(), CliError> {
    let Some(input) = &shared.input else {
        return Ok(());
    };
    let Ok(output_real) = output.canonicalize() else {
        // The output does not exist yet, so it cannot be one of the inputs.
        return Ok(());
    };
    for source in lucerna_scene::referenced_files(input) {
        if source.canonicalize().is_ok_and(|s| s == output_real) {
            let what = if &source == input {
                "refusing to overwrite the input file".to_string()
            } else {
                format!(
                    "refusing to overwrite {}, which the input refers to",
                    source.display()
                )
            };
            return Err(CliError::file(output, what));
        }
    }
    Ok(())
}

fn method_of(arg: MethodArg) -> Method {
    match arg {
        MethodArg::Flat => Method::Flat,
        MethodArg::Gouraud => Method::Gouraud,
        MethodArg::Phong => Method::Phong,
        MethodArg::Adaptive => Method::Adaptive,
    }
}

fn median(values: &mut [f64]) -> f64 {
    values.sort_by(f64::total_cmp);
    let n = values.len();
    if n == 0 {
        0.0
    } else if n % 2 == 1 {
        values[n / 2]
    } else {
        0.5 * (values[n / 2 - 1] + values[n / 2])
    }
}

fn render(args: &RenderArgs) -> Result<(), CliError> {
    check_not_input(&args.shared, &args.output)?;
    if let Some(stats) = &args.stats {
        check_not_input(&args.shared, stats)?;
        let same = match (stats.canonicalize(), args.output.canonicalize()) {
            (Ok(a), Ok(b)) => a == b,
            _ => stats == &args.output,
        };
        if same {
            return Err(CliError::file(stats, "--stats and -o name the same file"));
        }
    }
    let format = OutputFormat::from_path(&args.output, args.png16)
        .map_err(|p| CliError::file(&args.output, p))?;
    // Both destinations are checked before any work, so that a run which
    // cannot write its statistics does not leave the image behind.
    check_writable(&args.output).map_err(|p| CliError::file(&args.output, p))?;
    if let Some(stats) = &args.stats {
        check_writable(stats).map_err(|p| CliError::file(stats, p))?;
    }
    let Prepared {
        loaded,
        mut options,
        load_ms,
    } = load(&args.shared)?;
    if let Some(m) = args.method {
        options.method = method_of(m);
    }
    check_options(&args.shared, &options)?;
    let scene = &loaded.scene;
    let needs_linear = format.needs_linear();
    // Every frame renders into the previous one's memory (`render_into`),
    // as an application drawing frame after frame would: each timed frame
    // still writes every pixel, but does not pay a fresh zero-filled
    // allocation of its output.
    let render_once = |frame: &mut lucerna_shading::Frame| {
        if needs_linear {
            lucerna_shading::render_linear_into(scene, &options, frame);
        } else {
            lucerna_shading::render_into(scene, &options, frame);
        }
    };

    // With --frames the first render is an untimed warm-up; without, it is
    // the one timed frame.
    let start = Instant::now();
    let mut frame = lucerna_shading::Frame::default();
    render_once(&mut frame);
    let first_ms = start.elapsed().as_secs_f64() * 1e3;
    let mut frame_ms = Vec::new();
    let mut stage_samples: Vec<StageTimings> = Vec::new();
    if let Some(n) = args.frames {
        let bar = progress(Some(u64::from(n)), "rendering");
        for _ in 0..n {
            let start = Instant::now();
            render_once(&mut frame);
            frame_ms.push(start.elapsed().as_secs_f64() * 1e3);
            stage_samples.push(frame.timings);
            bar.inc(1);
        }
        bar.finish_and_clear();
    } else {
        frame_ms.push(first_ms);
        stage_samples.push(frame.timings);
    }
    let stages = median_stages(&stage_samples);

    let start = Instant::now();
    write_atomically(&args.output, |file| format.write(&frame, file))
        .map_err(|e| CliError::file(&args.output, format!("cannot write: {e}")))?;
    let encode_ms = start.elapsed().as_secs_f64() * 1e3;

    if args.shared.timings {
        print_timings(load_ms, &loaded, &stages, encode_ms, &frame_ms);
        if let Some([flat, gouraud, phong]) = frame.adaptive_counts {
            // Only triangles with a visible sample are decided (hidden and
            // off-screen ones cost nothing), so the shares are of those.
            let decided = flat + gouraud + phong;
            let total = decided.max(1) as f64;
            println!(
                "adaptive  flat {flat} ({:.1} %), gouraud {gouraud} ({:.1} %), phong {phong} ({:.1} %) of the {decided} decided triangles (those with a visible sample; {} in the scene)",
                100.0 * flat as f64 / total,
                100.0 * gouraud as f64 / total,
                100.0 * phong as f64 / total,
                scene.triangle_count()
            );
        }
    }
    if let Some(path) = &args.stats {
        let threads = rayon::current_num_threads();
        let (min, max) = frame_ms
            .iter()
            .fold((f64::INFINITY, 0.0f64), |(lo, hi), &v| {
                (lo.min(v), hi.max(v))
            });
        let frames = frame_ms.len();
        let median_ms = median(&mut frame_ms.clone());
        let json = serde_json::json!({
            "frames": frames,
            "threads": threads,
            "triangles": scene.triangle_count(),
            "width": options.width,
            "height": options.height,
            "method": options.method.name(),
            "ssaa": options.ssaa,
            "encoding": options.encoding.to_string(),
            "median_ms": median_ms,
            "min_ms": if frames == 0 { 0.0 } else { min },
            "max_ms": max,
            "frame_ms": frame_ms,
            "stages_ms": {
                "vertex": stages.vertex_ms,
                "raster": stages.raster_ms,
                "shade": stages.shade_ms,
                "resolve": stages.resolve_ms,
                "encode": stages.encode_ms,
            },
        });
        let text = serde_json::to_string_pretty(&json).map_err(|e| CliError::file(path, e))?;
        write_atomically(path, |file| {
            use std::io::Write;
            writeln!(file, "{text}")
        })
        .map_err(|e| CliError::file(path, format!("cannot write: {e}")))?;
    }
    Ok(())
}

fn median_stages(samples: &[StageTimings]) -> StageTimings {
    let pick = |f: fn(&StageTimings) -> f64| median(&mut samples.iter().map(f).collect::<Vec<_>>());
    StageTimings {
        vertex_ms: pick(|t| t.vertex_ms),
        raster_ms: pick(|t| t.raster_ms),
        shade_ms: pick(|t| t.shade_ms),
        resolve_ms: pick(|t| t.resolve_ms),
        encode_ms: pick(|t| t.encode_ms),
    }
}

fn print_timings(
    load_ms: f64,
    loaded: &lucerna_scene::LoadedScene,
    stages: &StageTimings,
    write_ms: f64,
    frames: &[f64],
) {
    let stats = &loaded.stats;
    println!(
        "load      {load_ms:9.2} ms  (of which normals {:.2} ms)",
        stats.normals_ms
    );
    println!("vertex    {:9.2} ms", stages.vertex_ms);
    println!(
        "raster    {:9.2} ms  (fused with the fragment stage: per-pixel lighting and 8-bit encoding)",
        stages.raster_ms
    );
    println!(
        "shade     {:9.2} ms  (lighting as a separate pass: Gouraud per vertex)",
        stages.shade_ms
    );
    println!("resolve   {:9.2} ms", stages.resolve_ms);
    println!(
        "encode    {:9.2} ms  (linear frame to 8 bits)",
        stages.encode_ms
    );
    println!("frame     {:9.2} ms", stages.total_ms());
    println!("write     {write_ms:9.2} ms  (image file encode + write)");
    if !frames.is_empty() {
        let mut v = frames.to_vec();
        println!(
            "frames    {:9.2} ms median over {}",
            median(&mut v),
            frames.len()
        );
    }
}

/// Font scale of the labels for a panel width (5 × 7 glyphs, 1 to 6 image
/// pixels per font pixel).
fn label_scale(panel_width: u32) -> u32 {
    (panel_width / 150).clamp(1, 6)
}

fn compare(args: &CompareArgs) -> Result<(), CliError> {
    check_not_input(&args.shared, &args.output)?;
    let format = OutputFormat::from_path(&args.output, false)
        .map_err(|p| CliError::file(&args.output, p))?;
    check_writable(&args.output).map_err(|p| CliError::file(&args.output, p))?;
    if format.needs_linear() {
        return Err(CliError::file(
            &args.output,
            "compare writes 8-bit PNG only",
        ));
    }
    let Prepared {
        loaded,
        options,
        load_ms,
    } = load(&args.shared)?;
    check_options(&args.shared, &options)?;
    let methods: Vec<Method> = args.methods.iter().copied().map(method_of).collect();
    let panels = u32::try_from(methods.len()).unwrap_or(u32::MAX);
    if panels == 0 {
        return Err(CliError::Usage(
            "--methods needs at least one method".to_owned(),
        ));
    }
    let (w, h) = (options.width, options.height);
    let max = lucerna_scene::MAX_IMAGE_SIZE;
    if u64::from(w) * u64::from(panels) > u64::from(max) {
        return Err(CliError::file(
            &input_name(&args.shared),
            format!("{panels} panels of width {w} exceed the image size limit {max}"),
        ));
    }
    let scale = label_scale(w);
    let strip = font::text_height(scale) + 4 * scale;
    let (sheet_w, sheet_h) = (panels * w, h + strip);
    let mut rgb = vec![24u8; sheet_w as usize * sheet_h as usize * 3];
    let bar = progress(Some(u64::from(panels)), "rendering");
    let mut stage_samples = Vec::new();
    for (i, method) in methods.into_iter().enumerate() {
        let frame = lucerna_shading::render(&loaded.scene, &RenderOptions { method, ..options });
        stage_samples.push(frame.timings);
        blit(&frame, &mut rgb, sheet_w, i as u32 * w, strip);
        let label = method.name().to_ascii_uppercase();
        let x = i as u32 * w + (w.saturating_sub(font::text_width(&label, scale))) / 2;
        font::draw_text(
            &mut rgb,
            sheet_w,
            x,
            2 * scale,
            &label,
            scale,
            [235, 235, 235],
        );
        bar.inc(1);
    }
    bar.finish_and_clear();
    let sheet = Frame {
        width: sheet_w,
        height: sheet_h,
        pixels: rgb
            .chunks_exact(3)
            .map(|p| [p[0], p[1], p[2], 255])
            .collect(),
        encoding: options.encoding,
        linear: None,
        timings: StageTimings::default(),
        adaptive_counts: None,
    };
    let start = Instant::now();
    write_atomically(&args.output, |file| format.write(&sheet, file))
        .map_err(|e| CliError::file(&args.output, format!("cannot write: {e}")))?;
    if args.shared.timings {
        let stages = median_stages(&stage_samples);
        print_timings(
            load_ms,
            &loaded,
            &stages,
            start.elapsed().as_secs_f64() * 1e3,
            &[],
        );
    }
    Ok(())
}

fn blit(frame: &Frame, rgb: &mut [u8], sheet_width: u32, left: u32, top: u32) {
    for y in 0..frame.height {
        let row = &frame.pixels[(y * frame.width) as usize..((y + 1) * frame.width) as usize];
        let start = 3 * ((top + y) as usize * sheet_width as usize + left as usize);
        for (dst, src) in rgb[start..start + 3 * frame.width as usize]
            .chunks_exact_mut(3)
            .zip(row)
        {
            dst.copy_from_slice(&src[..3]);
        }
    }
}
