//! `cargo xtask render-all`: the golden-image regression suite.
//!
//! Renders every scene in `assets/scenes/*.toml` with every shading method, checks
//! that a 1-thread render equals the multi-threaded one bit for bit, compares the
//! image with `assets/golden/<scene>/<method>.png`, prints a table and writes
//! `target/render-all/index.html`. See `xtask/README.md`.

mod compare;
mod golden;
mod lucerna;
mod report;

use std::io::IsTerminal as _;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use image::RgbImage;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use compare::{Comparison, Rule};
use golden::{BlessOutcome, GoldenStore};
use report::{CaseImages, CaseReport, Outcome};

/// Every scene is rendered with each of these methods (overriding the scene's own).
pub const METHODS: [&str; 4] = ["flat", "gouraud", "phong", "adaptive"];

const USAGE: &str = "\
cargo xtask render-all [--bless] [--tolerant] [--filter PATTERN] [--threads N]

Renders every assets/scenes/*.toml with flat, Gouraud, Phong and adaptive
shading and compares each image with assets/golden/<scene>/<method>.png.

  --bless           write the rendered images as the new goldens (without
                    --filter, also delete goldens whose scene is gone); the
                    only way goldens change
  --tolerant        allow at most 1 code on at most 0.1 % of pixels, mean FLIP
                    <= 0.005 and p99 FLIP <= 0.05 (default: bit-exact)
  --filter PATTERN  only cases whose \"scene/method\" contains PATTERN
  --threads N       threads for the multi-threaded render (default: all cores,
                    at least 2); every case is also rendered with 1 thread and
                    must match
  -h, --help        this text

Results: target/render-all/index.html (golden | actual | difference).";

/// Parsed command-line options.
#[derive(Clone, Debug, PartialEq)]
struct Options {
    bless: bool,
    rule: Rule,
    filter: Option<String>,
    threads: usize,
}

/// What the command line asked for.
#[derive(Clone, Debug, PartialEq)]
enum Command {
    Help,
    Run(Options),
}

fn parse_args(args: &[String]) -> Result<Command, String> {
    let mut options = Options {
        bless: false,
        rule: Rule::Exact,
        filter: None,
        // At least 2, so the determinism check always compares different thread counts.
        threads: std::thread::available_parallelism().map_or(2, |n| n.get().max(2)),
    };
    let mut args = args.iter();
    while let Some(arg) = args.next() {
        let (flag, inline) = match arg.split_once('=') {
            Some((flag, value)) if flag.starts_with("--") => (flag, Some(value.to_string())),
            _ => (arg.as_str(), None),
        };
        let mut value = |name: &str| {
            inline
                .clone()
                .or_else(|| args.next().cloned())
                .ok_or_else(|| format!("{name} needs a value\n\n{USAGE}"))
        };
        match flag {
            "-h" | "--help" => return Ok(Command::Help),
            "--bless" => options.bless = true,
            "--tolerant" => options.rule = Rule::Tolerant,
            "--filter" => options.filter = Some(value("--filter")?),
            "--threads" => {
                let text = value("--threads")?;
                options.threads = match text.parse::<usize>() {
                    Ok(n) if n > 0 => n,
                    _ => return Err(format!("--threads needs a positive integer, got {text:?}")),
                };
            }
            other => return Err(format!("unknown argument {other:?}\n\n{USAGE}")),
        }
    }
    if options.bless && options.rule == Rule::Tolerant {
        return Err(
            "--bless and --tolerant do not go together: blessing writes exact goldens".into(),
        );
    }
    Ok(Command::Run(options))
}

/// Loads and renders scenes: the real implementation is [`lucerna::LucernaRenderer`];
/// tests substitute fakes to exercise the suite's logic.
trait Renderer: Sync {
    /// A loaded, render-ready scene.
    type Scene: Sync;
    /// Loads a scene file; the error names the file and the problem.
    fn load(&self, path: &Path) -> Result<Self::Scene, String>;
    /// Triangles in the scene (for the table).
    fn triangles(&self, scene: &Self::Scene) -> usize;
    /// Renders with `method` (one of [`METHODS`]) on the current rayon pool.
    fn render(&self, scene: &Self::Scene, method: &str) -> Result<RgbImage, String>;
}

/// Where the suite reads and writes.
#[derive(Clone, Debug)]
struct Paths {
    scenes: PathBuf,
    goldens: GoldenStore,
    output: PathBuf,
}

impl Paths {
    fn of_workspace() -> Paths {
        let root = Path::new(env!("CARGO_MANIFEST_DIR"))
            .parent()
            .unwrap_or(Path::new("."));
        Paths {
            scenes: root.join("assets/scenes"),
            goldens: GoldenStore::new(root.join("assets/golden")),
            output: crate::target_dir().join("render-all"),
        }
    }
}

/// The scenes in `folder`: every `*.toml`, by name (the file stem), sorted.
fn discover_scenes(folder: &Path) -> Result<Vec<(String, PathBuf)>, String> {
    let entries = std::fs::read_dir(folder).map_err(|e| format!("{}: {e}", folder.display()))?;
    let mut scenes = Vec::new();
    for entry in entries {
        let path = entry
            .map_err(|e| format!("{}: {e}", folder.display()))?
            .path();
        if path.extension().is_some_and(|ext| ext == "toml") {
            let name = path
                .file_stem()
                .and_then(|stem| stem.to_str())
                .filter(|stem| {
                    !stem.is_empty()
                        && stem.chars().all(|c| {
                            c.is_ascii_lowercase() || c.is_ascii_digit() || c == '-' || c == '_'
                        })
                })
                .ok_or_else(|| {
                    format!(
                        "{}: scene names must be lower-case ASCII letters, digits, '-' or '_'",
                        path.display()
                    )
                })?
                .to_string();
            scenes.push((name, path));
        }
    }
    scenes.sort();
    Ok(scenes)
}

/// The result of a whole run.
struct RunReport {
    cases: Vec<CaseReport>,
    /// Problems outside any case (stray goldens, unwritable output).
    problems: Vec<String>,
    /// Notes that are not failures (stray goldens removed by --bless).
    notes: Vec<String>,
    elapsed: Duration,
}

impl RunReport {
    fn failed(&self) -> bool {
        !self.problems.is_empty() || self.cases.iter().any(|c| c.outcome.is_failure())
    }

    fn summary(&self, options: &Options) -> String {
        let count = |outcome| self.cases.iter().filter(|c| c.outcome == outcome).count();
        let rule = match options.rule {
            Rule::Exact => "exact",
            Rule::Tolerant => "tolerant",
        };
        let mut parts = vec![format!("{} cases", self.cases.len())];
        for (outcome, word) in [
            (Outcome::Pass, "passed"),
            (Outcome::Fail, "failed"),
            (Outcome::MissingGolden, "without golden"),
            (Outcome::Error, "errors"),
            (Outcome::Blessed, "blessed"),
            (Outcome::Unchanged, "unchanged"),
        ] {
            let n = count(outcome);
            if n > 0 {
                parts.push(format!("{n} {word}"));
            }
        }
        format!(
            "{}; rule {rule}, {} threads vs 1; {:.1} s",
            parts.join(", "),
            options.threads,
            self.elapsed.as_secs_f64()
        )
    }
}

/// Entry point of `cargo xtask render-all`; `args` are the arguments after
/// `render-all`. `Err` when any case fails, a golden is missing or stray, or the
/// suite cannot run.
pub fn run(args: &[String]) -> Result<(), String> {
    let options = match parse_args(args)? {
        Command::Help => {
            println!("{USAGE}");
            return Ok(());
        }
        Command::Run(options) => options,
    };
    let paths = Paths::of_workspace();
    let progress = if std::io::stderr().is_terminal() {
        ProgressDrawTarget::stderr()
    } else {
        ProgressDrawTarget::hidden()
    };
    let report = run_suite(&options, &paths, &lucerna::LucernaRenderer, progress)?;
    print!("{}", report::table(&report.cases));
    for note in &report.notes {
        println!("{note}");
    }
    for problem in &report.problems {
        println!("error: {problem}");
    }
    let summary = report.summary(&options);
    println!("{summary}");
    println!("results: {}", paths.output.join("index.html").display());
    if !report.failed() {
        return Ok(());
    }
    if report
        .cases
        .iter()
        .any(|c| c.outcome == Outcome::MissingGolden)
    {
        println!("missing goldens: run `cargo xtask render-all --bless` and commit assets/golden/");
    }
    Err(format!("regressions found ({summary})"))
}

fn thread_pool(threads: usize) -> Result<rayon::ThreadPool, String> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| format!("building a {threads}-thread pool: {e}"))
}

/// Runs the suite. `Err` only for problems that stop it from running at all.
fn run_suite<R: Renderer>(
    options: &Options,
    paths: &Paths,
    renderer: &R,
    progress: ProgressDrawTarget,
) -> Result<RunReport, String> {
    let start = Instant::now();
    let scenes = discover_scenes(&paths.scenes)?;
    let expected: Vec<(String, String)> = scenes
        .iter()
        .flat_map(|(scene, _)| METHODS.iter().map(move |m| (scene.clone(), m.to_string())))
        .collect();
    let is_selected = |scene: &str, method: &str| {
        options
            .filter
            .as_ref()
            .is_none_or(|pattern| format!("{scene}/{method}").contains(pattern.as_str()))
    };
    let selected = expected
        .iter()
        .filter(|(scene, method)| is_selected(scene, method))
        .count();
    if selected == 0 {
        return Err(match &options.filter {
            Some(pattern) => format!("no case matches --filter {pattern:?}"),
            None => format!("no scenes in {}", paths.scenes.display()),
        });
    }

    if paths.output.exists() {
        std::fs::remove_dir_all(&paths.output)
            .map_err(|e| format!("clearing {}: {e}", paths.output.display()))?;
    }
    std::fs::create_dir_all(&paths.output)
        .map_err(|e| format!("creating {}: {e}", paths.output.display()))?;

    let pool = thread_pool(options.threads)?;
    let single = thread_pool(1)?;
    let bar = ProgressBar::with_draw_target(Some(selected as u64), progress);
    if let Ok(style) = ProgressStyle::with_template("{bar:30} {pos}/{len} {elapsed} {msg}") {
        bar.set_style(style);
    }

    let mut cases = Vec::with_capacity(selected);
    for (scene_name, path) in &scenes {
        let methods: Vec<&str> = METHODS
            .into_iter()
            .filter(|method| is_selected(scene_name, method))
            .collect();
        if methods.is_empty() {
            continue;
        }
        let scene = renderer.load(path);
        for method in methods {
            bar.set_message(format!("{scene_name}/{method}"));
            cases.push(run_case(
                options,
                paths,
                renderer,
                scene.as_ref(),
                scene_name,
                method,
                &pool,
                &single,
            ));
            bar.inc(1);
        }
    }
    bar.finish_and_clear();

    let mut problems = Vec::new();
    let mut notes = Vec::new();
    if options.threads == 1 {
        notes.push("--threads 1: the determinism check compared two 1-thread renders".into());
    }
    for stray in paths.goldens.stray(&expected)? {
        if options.bless && options.filter.is_none() {
            paths.goldens.remove_stray(&stray)?;
            notes.push(format!("removed stray golden {}", stray.display()));
        } else {
            problems.push(format!(
                "stray golden {} has no scene (delete it, or run --bless without --filter)",
                stray.display()
            ));
        }
    }

    let mut report = RunReport {
        cases,
        problems,
        notes,
        elapsed: start.elapsed(),
    };
    let page = report::html(&report.cases, &report.summary(options));
    if let Err(e) = golden::write_atomically(&paths.output.join("index.html"), page.as_bytes()) {
        report.problems.push(e);
    }
    report.elapsed = start.elapsed();
    Ok(report)
}

/// Renders, checks and compares one case; never fails (errors become its outcome).
fn run_case<R: Renderer>(
    options: &Options,
    paths: &Paths,
    renderer: &R,
    scene: Result<&R::Scene, &String>,
    scene_name: &str,
    method: &str,
    pool: &rayon::ThreadPool,
    single: &rayon::ThreadPool,
) -> CaseReport {
    let mut case = CaseReport {
        scene: scene_name.to_string(),
        method: method.to_string(),
        triangles: 0,
        render_time: Duration::ZERO,
        comparison: None,
        outcome: Outcome::Error,
        reasons: Vec::new(),
        images: CaseImages::default(),
    };
    let scene = match scene {
        Ok(scene) => scene,
        Err(message) => {
            case.reasons.push(message.clone());
            return case;
        }
    };
    case.triangles = renderer.triangles(scene);
    let started = Instant::now();
    let actual = pool.install(|| renderer.render(scene, method));
    case.render_time = started.elapsed();
    let sequential = single.install(|| renderer.render(scene, method));
    let (actual, sequential) = match (actual, sequential) {
        (Ok(a), Ok(s)) => (a, s),
        (Err(e), _) | (_, Err(e)) => {
            case.reasons.push(e);
            return case;
        }
    };
    let output = |kind: &str| {
        paths
            .output
            .join(CaseImages::file(scene_name, method, kind))
    };
    let mut write = |kind: &str, image: &RgbImage, flag: fn(&mut CaseImages) -> &mut bool| {
        match golden::write_png(&output(kind), image) {
            Ok(()) => *flag(&mut case.images) = true,
            Err(e) => case.reasons.push(e),
        }
    };
    write("actual", &actual, |i| &mut i.actual);

    let determinism = Comparison::of(&sequential, &actual);
    let deterministic = determinism.identical();
    let determinism_reason = format!(
        "the {}-thread render differs from the 1-thread render in {} pixels (up to {} codes)",
        options.threads, determinism.pixels_differing, determinism.max_code_difference
    );

    let golden = match paths.goldens.load(scene_name, method) {
        Ok(golden) => golden,
        Err(e) => {
            case.reasons.push(e);
            return case;
        }
    };
    if let Some(golden) = &golden {
        let comparison = Comparison::of(golden, &actual);
        write("golden", golden, |i| &mut i.golden);
        write("diff", &compare::difference_image(golden, &actual), |i| {
            &mut i.difference
        });
        if !comparison.identical()
            && let Some(heat) = compare::flip_heat_map(golden, &actual)
        {
            write("flip", &heat, |i| &mut i.flip);
        }
        case.comparison = Some(comparison);
    }
    let write_failed = !case.reasons.is_empty();

    if options.bless {
        if !deterministic {
            case.reasons
                .push(format!("{determinism_reason}; not blessed"));
            return case;
        }
        match paths.goldens.bless(scene_name, method, &actual) {
            Ok(BlessOutcome::Written) => case.outcome = Outcome::Blessed,
            Ok(BlessOutcome::Unchanged) => case.outcome = Outcome::Unchanged,
            Err(e) => case.reasons.push(e),
        }
        return case;
    }

    if !deterministic {
        case.reasons.push(determinism_reason);
    }
    case.outcome = match (&case.comparison, write_failed) {
        (_, true) => Outcome::Error,
        (None, false) => {
            case.reasons.push(format!(
                "no golden at {} (run `cargo xtask render-all --bless`)",
                paths.goldens.path(scene_name, method).display()
            ));
            Outcome::MissingGolden
        }
        (Some(comparison), false) => {
            let judgement = options.rule.judge(comparison);
            let passed = judgement.passed() && deterministic;
            case.reasons.extend(judgement.reasons);
            if passed { Outcome::Pass } else { Outcome::Fail }
        }
    };
    case
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A fake renderer: a scene file holds a number (the seed of a test pattern),
    /// optionally followed by `nondeterministic` (the image then depends on the
    /// thread count) or the word `broken` (the load fails).
    struct Fake;

    struct FakeScene {
        seed: u8,
        nondeterministic: bool,
    }

    impl Renderer for Fake {
        type Scene = FakeScene;

        fn load(&self, path: &Path) -> Result<FakeScene, String> {
            let text = std::fs::read_to_string(path).map_err(|e| e.to_string())?;
            let mut words = text.split_whitespace();
            let seed = words
                .next()
                .and_then(|w| w.parse().ok())
                .ok_or_else(|| format!("{}: broken scene", path.display()))?;
            Ok(FakeScene {
                seed,
                nondeterministic: words.next() == Some("nondeterministic"),
            })
        }

        fn triangles(&self, scene: &FakeScene) -> usize {
            usize::from(scene.seed) * 2
        }

        fn render(&self, scene: &FakeScene, method: &str) -> Result<RgbImage, String> {
            let m = METHODS
                .iter()
                .position(|x| *x == method)
                .ok_or("bad method")? as u8;
            let mut image = RgbImage::from_fn(24, 16, |x, y| {
                image::Rgb([
                    scene.seed.wrapping_mul(7),
                    (x * 10) as u8 + m * 3,
                    (y * 15) as u8,
                ])
            });
            if scene.nondeterministic {
                image.get_pixel_mut(3, 3).0[1] = rayon::current_num_threads() as u8;
            }
            Ok(image)
        }
    }

    struct Fixture {
        _dir: tempfile::TempDir,
        paths: Paths,
    }

    impl Fixture {
        fn new(scenes: &[(&str, &str)]) -> Fixture {
            let dir = tempfile::tempdir().unwrap();
            let paths = Paths {
                scenes: dir.path().join("scenes"),
                goldens: GoldenStore::new(dir.path().join("golden")),
                output: dir.path().join("out/render-all"),
            };
            std::fs::create_dir_all(&paths.scenes).unwrap();
            let fixture = Fixture { _dir: dir, paths };
            for (name, text) in scenes {
                fixture.scene(name, text);
            }
            fixture
        }

        fn scene(&self, name: &str, text: &str) {
            std::fs::write(self.paths.scenes.join(format!("{name}.toml")), text).unwrap();
        }

        fn run(&self, options: &Options) -> RunReport {
            run_suite(options, &self.paths, &Fake, ProgressDrawTarget::hidden()).unwrap()
        }
    }

    fn options(bless: bool, rule: Rule) -> Options {
        Options {
            bless,
            rule,
            filter: None,
            threads: 2,
        }
    }

    fn outcomes(report: &RunReport) -> Vec<(String, Outcome)> {
        report
            .cases
            .iter()
            .map(|c| (format!("{}/{}", c.scene, c.method), c.outcome))
            .collect()
    }

    #[test]
    fn missing_goldens_fail_and_bless_then_check_passes() {
        let f = Fixture::new(&[("alpha", "1"), ("beta", "2")]);
        let first = f.run(&options(false, Rule::Exact));
        assert_eq!(first.cases.len(), 2 * METHODS.len());
        assert!(
            first
                .cases
                .iter()
                .all(|c| c.outcome == Outcome::MissingGolden)
        );
        assert!(first.failed());
        assert!(first.cases[0].reasons[0].contains("--bless"));

        let blessed = f.run(&options(true, Rule::Exact));
        assert!(!blessed.failed());
        assert!(blessed.cases.iter().all(|c| c.outcome == Outcome::Blessed));
        assert!(f.paths.goldens.path("beta", "gouraud").exists());

        let again = f.run(&options(true, Rule::Exact));
        assert!(again.cases.iter().all(|c| c.outcome == Outcome::Unchanged));

        let check = f.run(&options(false, Rule::Exact));
        assert!(!check.failed(), "{:?}", outcomes(&check));
        assert!(check.cases.iter().all(|c| c.outcome == Outcome::Pass));
        assert_eq!(check.cases[1].triangles, 2);
        let page = std::fs::read_to_string(f.paths.output.join("index.html")).unwrap();
        assert!(page.contains("beta/phong-golden.png"));
        for kind in ["golden", "actual", "diff"] {
            assert!(
                f.paths
                    .output
                    .join(format!("alpha/flat-{kind}.png"))
                    .exists(),
                "{kind}"
            );
        }
        assert!(!f.paths.output.join("alpha/flat-flip.png").exists());
    }

    #[test]
    fn a_changed_scene_fails_both_rules_and_writes_the_evidence() {
        let f = Fixture::new(&[("alpha", "1"), ("beta", "2")]);
        f.run(&options(true, Rule::Exact));
        f.scene("beta", "3");
        for rule in [Rule::Exact, Rule::Tolerant] {
            let report = f.run(&options(false, rule));
            assert!(report.failed());
            let failed: Vec<_> = report
                .cases
                .iter()
                .filter(|c| c.outcome == Outcome::Fail)
                .collect();
            assert_eq!(failed.len(), METHODS.len(), "{rule:?}");
            assert!(failed.iter().all(|c| c.scene == "beta"));
            assert_eq!(failed[0].comparison.unwrap().max_code_difference, 7);
            assert!(f.paths.output.join("beta/gouraud-flip.png").exists());
            let page = std::fs::read_to_string(f.paths.output.join("index.html")).unwrap();
            assert!(
                page.find("id=\"beta-flat\"").unwrap() < page.find("id=\"alpha-flat\"").unwrap()
            );
        }
    }

    #[test]
    fn nondeterminism_fails_and_is_never_blessed() {
        let f = Fixture::new(&[("alpha", "1 nondeterministic")]);
        let bless = f.run(&options(true, Rule::Exact));
        assert!(bless.failed());
        assert!(bless.cases.iter().all(|c| c.outcome == Outcome::Error));
        assert!(
            bless.cases[0].reasons[0].contains("1-thread"),
            "{:?}",
            bless.cases[0].reasons
        );
        assert!(!f.paths.goldens.path("alpha", "flat").exists());

        // Even with a golden equal to the multi-threaded image, the check fails.
        f.scene("alpha", "1");
        let pool = thread_pool(2).unwrap();
        let scene = Fake.load(&f.paths.scenes.join("alpha.toml")).unwrap();
        for method in METHODS {
            let mut image = Fake.render(&scene, method).unwrap();
            image.get_pixel_mut(3, 3).0[1] = pool.install(rayon::current_num_threads) as u8;
            golden::write_png(&f.paths.goldens.path("alpha", method), &image).unwrap();
        }
        f.scene("alpha", "1 nondeterministic");
        let check = f.run(&options(false, Rule::Tolerant));
        assert!(
            check.cases.iter().all(|c| c.outcome == Outcome::Fail),
            "{:?}",
            outcomes(&check)
        );
        assert!(
            check
                .cases
                .iter()
                .all(|c| c.comparison.unwrap().identical())
        );
    }

    #[test]
    fn stray_goldens_fail_the_check_and_bless_removes_them() {
        let f = Fixture::new(&[("alpha", "1"), ("gone", "2")]);
        f.run(&options(true, Rule::Exact));
        std::fs::remove_file(f.paths.scenes.join("gone.toml")).unwrap();
        let check = f.run(&options(false, Rule::Exact));
        assert!(check.cases.iter().all(|c| c.outcome == Outcome::Pass));
        assert!(check.failed());
        assert_eq!(check.problems.len(), METHODS.len(), "{:?}", check.problems);
        let filtered = Options {
            filter: Some("alpha".into()),
            ..options(true, Rule::Exact)
        };
        let kept = f.run(&filtered);
        assert!(kept.failed() && kept.notes.is_empty());
        assert!(f.paths.goldens.path("gone", "flat").exists());
        let bless = f.run(&options(true, Rule::Exact));
        assert_eq!(bless.notes.len(), METHODS.len());
        assert!(!f.paths.goldens.path("gone", "flat").exists());
        assert!(!f.run(&options(false, Rule::Exact)).failed());
    }

    #[test]
    fn filter_selects_cases_and_a_broken_scene_is_an_error() {
        let f = Fixture::new(&[("alpha", "1"), ("beta", "broken")]);
        let only = Options {
            filter: Some("alpha/phong".into()),
            ..options(true, Rule::Exact)
        };
        let report = f.run(&only);
        assert_eq!(
            outcomes(&report),
            vec![("alpha/phong".to_string(), Outcome::Blessed)]
        );
        assert!(!f.paths.goldens.path("alpha", "flat").exists());

        let all = f.run(&options(false, Rule::Exact));
        let beta: Vec<_> = all.cases.iter().filter(|c| c.scene == "beta").collect();
        assert!(beta.iter().all(|c| c.outcome == Outcome::Error));
        assert!(beta[0].reasons[0].contains("broken"));

        let none = Options {
            filter: Some("nothing".into()),
            ..options(false, Rule::Exact)
        };
        assert!(run_suite(&none, &f.paths, &Fake, ProgressDrawTarget::hidden()).is_err());
    }

    #[test]
    fn scene_names_are_checked() {
        let f = Fixture::new(&[("Bad Name", "1")]);
        assert!(
            discover_scenes(&f.paths.scenes)
                .unwrap_err()
                .contains("lower-case")
        );
    }

    fn args(list: &[&str]) -> Vec<String> {
        list.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn arguments_parse() {
        let Ok(Command::Run(o)) =
            parse_args(&args(&["--bless", "--filter", "cube", "--threads=3"]))
        else {
            panic!("should parse");
        };
        assert!(o.bless);
        assert_eq!(o.filter.as_deref(), Some("cube"));
        assert_eq!(o.threads, 3);
        assert_eq!(o.rule, Rule::Exact);
        let Ok(Command::Run(o)) = parse_args(&args(&["--tolerant"])) else {
            panic!("should parse");
        };
        assert_eq!(o.rule, Rule::Tolerant);
        assert!(o.threads >= 2);
        assert_eq!(parse_args(&args(&["--help"])), Ok(Command::Help));
        assert!(parse_args(&args(&["--threads", "0"])).is_err());
        assert!(parse_args(&args(&["--threads"])).is_err());
        assert!(parse_args(&args(&["--frobnicate"])).is_err());
        assert!(parse_args(&args(&["--bless", "--tolerant"])).is_err());
    }
}
