//! The results of a run: the text table and `index.html`.

use std::fmt::Write as _;
use std::time::Duration;

use super::compare::Comparison;

/// How one case ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Outcome {
    /// Matches its golden under the chosen rule, and is deterministic.
    Pass,
    /// Differs from its golden, or the 1-thread render differs from the multi-threaded one.
    Fail,
    /// No golden yet (run `--bless`).
    MissingGolden,
    /// The scene could not be loaded or an image could not be read or written.
    Error,
    /// `--bless` wrote a new golden.
    Blessed,
    /// `--bless` found the golden already equal.
    Unchanged,
}

impl Outcome {
    /// True for outcomes that make the run exit non-zero.
    pub fn is_failure(self) -> bool {
        matches!(
            self,
            Outcome::Fail | Outcome::MissingGolden | Outcome::Error
        )
    }

    /// The word in the table's verdict column.
    pub fn label(self) -> &'static str {
        match self {
            Outcome::Pass => "ok",
            Outcome::Fail => "FAIL",
            Outcome::MissingGolden => "NO GOLDEN",
            Outcome::Error => "ERROR",
            Outcome::Blessed => "blessed",
            Outcome::Unchanged => "unchanged",
        }
    }
}

/// Which of a case's images exist under the output folder (file names from
/// [`CaseImages::file`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct CaseImages {
    /// `<method>-golden.png`, a copy of the golden.
    pub golden: bool,
    /// `<method>-actual.png`, the multi-threaded render.
    pub actual: bool,
    /// `<method>-diff.png`, see [`super::compare::difference_image`].
    pub difference: bool,
    /// `<method>-flip.png`, the ꟻLIP heat map (only where the images differ).
    pub flip: bool,
}

impl CaseImages {
    /// The file name of one of a case's images, relative to the output folder.
    pub fn file(scene: &str, method: &str, kind: &str) -> String {
        format!("{scene}/{method}-{kind}.png")
    }
}

/// Everything known about one scene × method case after a run.
#[derive(Clone, Debug)]
pub struct CaseReport {
    /// Scene name (the file stem in `assets/scenes/`).
    pub scene: String,
    /// Shading method, lower case.
    pub method: String,
    /// Triangles in the scene.
    pub triangles: usize,
    /// Wall time of the multi-threaded render.
    pub render_time: Duration,
    /// The comparison with the golden, where there is one.
    pub comparison: Option<Comparison>,
    /// The verdict.
    pub outcome: Outcome,
    /// Why it failed (or notes, such as the pixels a determinism check found).
    pub reasons: Vec<String>,
    /// Which images were written for it.
    pub images: CaseImages,
}

/// The plain-text table: scene, method, triangles, time, max diff, pixels differing,
/// mean FLIP, verdict; followed by the reasons of every failing case.
pub fn table(cases: &[CaseReport]) -> String {
    let header = [
        "scene",
        "method",
        "triangles",
        "time ms",
        "max diff",
        "pixels differing",
        "mean FLIP",
        "verdict",
    ];
    let rows: Vec<[String; 8]> = cases
        .iter()
        .map(|case| {
            let (max_diff, differing, flip) = match &case.comparison {
                Some(c) => (
                    c.max_code_difference.to_string(),
                    format!(
                        "{} ({:.3} %)",
                        c.pixels_differing,
                        100.0 * c.share_differing()
                    ),
                    format!("{:.4}", c.mean_flip),
                ),
                None => ("-".into(), "-".into(), "-".into()),
            };
            [
                case.scene.clone(),
                case.method.clone(),
                case.triangles.to_string(),
                format!("{:.1}", case.render_time.as_secs_f64() * 1e3),
                max_diff,
                differing,
                flip,
                case.outcome.label().to_string(),
            ]
        })
        .collect();
    let mut widths = header.map(str::len);
    for row in &rows {
        for (width, cell) in widths.iter_mut().zip(row) {
            *width = (*width).max(cell.chars().count());
        }
    }
    // Text columns left-aligned, numbers right-aligned.
    let numeric = [false, false, true, true, true, true, true, false];
    let line = |cells: &[String]| {
        let mut out = String::new();
        for (i, cell) in cells.iter().enumerate() {
            if i > 0 {
                out.push_str("  ");
            }
            let pad = widths[i] - cell.chars().count();
            if numeric[i] {
                out.push_str(&" ".repeat(pad));
                out.push_str(cell);
            } else {
                out.push_str(cell);
                if i + 1 < cells.len() {
                    out.push_str(&" ".repeat(pad));
                }
            }
        }
        out.push('\n');
        out
    };
    let mut out = line(&header.map(String::from));
    out.push_str(&line(&widths.map(|w| "-".repeat(w))));
    for row in &rows {
        out.push_str(&line(row));
    }
    // A missing golden's reason is the same for every case; the summary says it once.
    for case in cases.iter().filter(|c| c.outcome != Outcome::MissingGolden) {
        for reason in &case.reasons {
            let _ = writeln!(out, "{}/{}: {reason}", case.scene, case.method);
        }
    }
    out
}

fn escape(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// `index.html`: golden | actual | difference (| ꟻLIP) for every case, failing
/// cases first; image paths relative to the page, so the folder can be moved or
/// uploaded as a CI artifact.
pub fn html(cases: &[CaseReport], summary: &str) -> String {
    let mut order: Vec<&CaseReport> = cases.iter().collect();
    order.sort_by_key(|c| !c.outcome.is_failure());
    let mut out = String::from(
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
         <title>Lucerna render-all</title>\n<style>\n\
         body { font-family: system-ui, sans-serif; background: #1e1e1e; color: #ddd; margin: 1.5em; }\n\
         section { margin-bottom: 2em; }\n\
         h2 { font-size: 1.05em; margin: 0.2em 0; }\n\
         .fail h2 { color: #ff6b6b; } .pass h2 { color: #8fd18f; }\n\
         figure { display: inline-block; margin: 0 0.6em 0 0; }\n\
         figcaption { font-size: 0.8em; color: #aaa; }\n\
         img { width: 256px; image-rendering: pixelated; border: 1px solid #444; }\n\
         .missing { width: 256px; height: 192px; border: 1px dashed #666; display: flex;\n\
                    align-items: center; justify-content: center; color: #888; }\n\
         p { margin: 0.2em 0; font-size: 0.9em; }\n\
         </style>\n</head>\n<body>\n<h1>Lucerna render-all</h1>\n",
    );
    let _ = writeln!(out, "<p>{}</p>", escape(summary));
    for case in order {
        let class = if case.outcome.is_failure() {
            "fail"
        } else {
            "pass"
        };
        let _ = writeln!(
            out,
            "<section class=\"{class}\" id=\"{}-{}\">\n<h2>{} / {}: {}</h2>",
            escape(&case.scene),
            escape(&case.method),
            escape(&case.scene),
            escape(&case.method),
            case.outcome.label()
        );
        let stats = match &case.comparison {
            Some(c) => format!(
                "{} triangles, {:.1} ms; max diff {}, {} pixels differing ({:.3} %), mean FLIP {:.4}, p99 FLIP {:.4}",
                case.triangles,
                case.render_time.as_secs_f64() * 1e3,
                c.max_code_difference,
                c.pixels_differing,
                100.0 * c.share_differing(),
                c.mean_flip,
                c.p99_flip
            ),
            None => format!(
                "{} triangles, {:.1} ms",
                case.triangles,
                case.render_time.as_secs_f64() * 1e3
            ),
        };
        let _ = writeln!(out, "<p>{}</p>", escape(&stats));
        for reason in &case.reasons {
            let _ = writeln!(out, "<p>{}</p>", escape(reason));
        }
        let figures = [
            ("golden", case.images.golden),
            ("actual", case.images.actual),
            ("diff", case.images.difference),
            ("flip", case.images.flip),
        ];
        for (kind, present) in figures {
            if kind == "flip" && !present {
                continue;
            }
            let caption = match kind {
                "diff" => "difference",
                "flip" => "FLIP",
                other => other,
            };
            if present {
                let file = escape(&CaseImages::file(&case.scene, &case.method, kind));
                let _ = writeln!(
                    out,
                    "<figure><a href=\"{file}\"><img src=\"{file}\" alt=\"{caption}\"></a><figcaption>{caption}</figcaption></figure>"
                );
            } else {
                let _ = writeln!(
                    out,
                    "<figure><div class=\"missing\">none</div><figcaption>{caption}</figcaption></figure>"
                );
            }
        }
        out.push_str("</section>\n");
    }
    out.push_str("</body>\n</html>\n");
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn case(scene: &str, outcome: Outcome, comparison: Option<Comparison>) -> CaseReport {
        CaseReport {
            scene: scene.into(),
            method: "phong".into(),
            triangles: 528,
            render_time: Duration::from_micros(12_345),
            comparison,
            outcome,
            reasons: if outcome.is_failure() {
                vec!["something moved".into()]
            } else {
                vec![]
            },
            images: CaseImages {
                golden: outcome != Outcome::MissingGolden,
                actual: true,
                difference: outcome != Outcome::MissingGolden,
                flip: outcome == Outcome::Fail,
            },
        }
    }

    fn comparison(differing: u64) -> Comparison {
        Comparison {
            golden_size: (10, 10),
            actual_size: (10, 10),
            max_code_difference: u8::from(differing > 0) * 3,
            pixels_differing: differing,
            pixel_count: 100,
            mean_flip: 0.0,
            p99_flip: 0.0,
        }
    }

    #[test]
    fn table_has_every_column_and_the_reasons() {
        let text = table(&[
            case("sphere", Outcome::Pass, Some(comparison(0))),
            case("cube-smooth", Outcome::Fail, Some(comparison(7))),
        ]);
        let lines: Vec<&str> = text.lines().collect();
        for column in [
            "scene",
            "method",
            "triangles",
            "time ms",
            "max diff",
            "pixels differing",
            "mean FLIP",
            "verdict",
        ] {
            assert!(lines[0].contains(column), "{column}");
        }
        assert!(lines[2].starts_with("sphere ") && lines[2].ends_with("ok"));
        assert!(lines[3].contains("7 (7.000 %)") && lines[3].ends_with("FAIL"));
        assert!(lines[2].contains("12.3"));
        assert_eq!(lines[4], "cube-smooth/phong: something moved");
        // Every row lines up with the header.
        let width = lines[1].len();
        assert!(lines[2..4].iter().all(|l| l.len() <= width));
    }

    #[test]
    fn html_lists_failures_first_with_relative_images() {
        let page = html(
            &[
                case("a-pass", Outcome::Pass, Some(comparison(0))),
                case("b-fail", Outcome::Fail, Some(comparison(2))),
                case("c-new", Outcome::MissingGolden, None),
            ],
            "3 cases <1 failed>",
        );
        let fail = page.find("id=\"b-fail-phong\"").unwrap();
        let new = page.find("id=\"c-new-phong\"").unwrap();
        let pass = page.find("id=\"a-pass-phong\"").unwrap();
        assert!(fail < pass && new < pass);
        assert!(page.contains("src=\"b-fail/phong-flip.png\""));
        assert!(!page.contains("src=\"a-pass/phong-flip.png\""));
        assert!(page.contains("src=\"a-pass/phong-golden.png\""));
        assert!(page.contains("src=\"a-pass/phong-diff.png\""));
        assert!(!page.contains("src=\"/"));
        assert!(page.contains("3 cases &lt;1 failed&gt;"));
    }

    #[test]
    fn only_failing_outcomes_fail_the_run() {
        assert!(Outcome::Fail.is_failure());
        assert!(Outcome::MissingGolden.is_failure());
        assert!(Outcome::Error.is_failure());
        assert!(!Outcome::Pass.is_failure());
        assert!(!Outcome::Blessed.is_failure());
        assert!(!Outcome::Unchanged.is_failure());
    }
}
