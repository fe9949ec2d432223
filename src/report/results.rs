//! The results documents of `docs/results/`: for each chapter of the seed, the reports that
//! the runs of `make demo` wrote, gathered into one markdown file (`perceive results`), so that
//! a reader sees every figure beside the seed's without running anything. The files are
//! written from the runs, never by hand.

use std::path::{Path, PathBuf};

use super::ReportError;

/// One chapter's document: its file, its title and the reports it gathers (a title and the
/// path of a run's `report.md`, relative to the repository).
#[derive(Debug, Clone, Copy)]
pub struct Chapter {
    /// File name under the output folder.
    pub file: &'static str,
    /// Heading.
    pub title: &'static str,
    /// (section title, report path) in order.
    pub reports: &'static [(&'static str, &'static str)],
}

/// The chapters and the runs of `make demo` that give their results.
pub const CHAPTERS: &[Chapter] = &[
    Chapter {
        file: "chapter-2-saliency.md",
        title: "Chapter 2: expected motion information (EMI) saliency",
        reports: &[
            (
                "NUS scene fixations",
                "reports/saliency/nus_scene/report.md",
            ),
            (
                "MIT1003 fixation maps",
                "reports/saliency/mit1003/report.md",
            ),
            (
                "MIT1003 with the fitted EMI",
                "reports/saliency/mit1003_fitted_emi/report.md",
            ),
            (
                "The differentiable EMI layer's fit",
                "checkpoints/emi_nus_scene/report.md",
            ),
            (
                "Movies of an active camera (Figures 2.3, 2.4)",
                "reports/saliency/movies/report.md",
            ),
        ],
    },
    Chapter {
        file: "chapter-3-oculomotor.md",
        title: "Chapter 3: infomax oculomotor control",
        reports: &[
            (
                "Saccades (Figure 3.3)",
                "reports/oculomotor/saccades/report.md",
            ),
            (
                "Pursuit (Figure 3.5)",
                "reports/oculomotor/pursuit/report.md",
            ),
            (
                "Eye-hand coordination (Figure 3.6)",
                "reports/oculomotor/eye_hand/report.md",
            ),
            (
                "Fit to the main sequence",
                "reports/oculomotor/fit_main_sequence/report.md",
            ),
            (
                "Cross-validated comparison (Figure 3.4)",
                "reports/oculomotor/compare/report.md",
            ),
            (
                "Fit with a saturating drive",
                "reports/oculomotor/fit_burst_limit/report.md",
            ),
            (
                "Saccades with a saturating drive",
                "reports/oculomotor/saccades_burst_limit/report.md",
            ),
            (
                "Fit with each amplitude's segment",
                "reports/oculomotor/fit_segments/report.md",
            ),
            (
                "Saccades with the fitted segments",
                "reports/oculomotor/saccades_fitted/report.md",
            ),
            (
                "Gradient fit through the batched iLQG",
                "reports/oculomotor/gradient_fit/report.md",
            ),
        ],
    },
    Chapter {
        file: "chapter-4-affordances.md",
        title: "Chapter 4: inertial affordances",
        reports: &[
            (
                "Density identification (4.19)",
                "reports/identify/report.md",
            ),
            (
                "Simulations I-IV and the sensitivity",
                "reports/affordance/report.md",
            ),
        ],
    },
    Chapter {
        file: "chapter-5-pneumatic-arm.md",
        title: "Chapter 5: the pneumatic arm",
        reports: &[
            (
                "The gains of the grid search (5.2.3)",
                "reports/tuning/report.md",
            ),
            (
                "Mounoud & Bower, rod 3, PID",
                "reports/sim/mounoud_bower_rod_3/summary.md",
            ),
            (
                "Rod measurement (Table 5.3)",
                "reports/vision/table_5_3/report.md",
            ),
            (
                "PCL's real mug, colour-free",
                "reports/vision/mug/report.md",
            ),
            ("Expert of rod 3", "checkpoints/expert_obj3/report.md"),
            (
                "Held-out evaluation of the experts and the gate",
                "reports/training/held_out/report.md",
            ),
            (
                "Experiments 1-4, one pipeline (the checkpoints above)",
                "eval/reports/mounoud_bower_single/report.md",
            ),
            (
                "Experiments 1-4 over independent pipelines",
                "eval/reports/mounoud_bower/report.md",
            ),
        ],
    },
];

/// A report's text as a section of a chapter: its headings one level down, its figures (which
/// stay beside the report) left out.
fn section(title: &str, path: &str, text: &str) -> String {
    let mut out = format!("## {title}\n\nFrom `{path}`.\n\n");
    let without_figures = text.lines().filter(|line| !line.starts_with("!["));
    out.push_str(&super::nest_headings(without_figures, 2));
    out.push('\n');
    out
}

/// The document of `chapter` from the reports under `root`; a missing report is an error
/// naming it.
pub fn chapter_document(root: &Path, chapter: &Chapter) -> Result<String, ReportError> {
    let mut out = format!(
        "# {}\n\nWritten by `perceive results` at the end of `make demo` from the reports of its \
         runs; run `make demo` again rather than edit it.\n\n",
        chapter.title
    );
    for (title, path) in chapter.reports {
        let file = root.join(path);
        let text = crate::io::read_text(&file).map_err(|e| ReportError::Read {
            path: file.display().to_string(),
            reason: e.to_string(),
        })?;
        out.push_str(&section(title, path, &text));
    }
    Ok(out.trim_end().to_string() + "\n")
}

/// Writes each of `chapters` as `out/<file>` and an index `out/README.md`, from the reports
/// under `root`; returns the files written. Nothing is written unless every report is there.
pub fn write_results(
    root: &Path,
    out: &Path,
    chapters: &[Chapter],
) -> Result<Vec<PathBuf>, ReportError> {
    let documents = chapters
        .iter()
        .map(|c| Ok((c, chapter_document(root, c)?)))
        .collect::<Result<Vec<_>, ReportError>>()?;
    let mut index = String::from(
        "# Results\n\nWhat the runs of `make demo` give, chapter by chapter, with the seed's \
         figures beside ours where the reports have them. Written by `perceive results`.\n\n",
    );
    let mut written = Vec::new();
    for (chapter, text) in documents {
        let path = out.join(chapter.file);
        crate::io::write_atomic(&path, text.as_bytes())?;
        index.push_str(&format!("- [{}]({})\n", chapter.title, chapter.file));
        written.push(path);
    }
    let path = out.join("README.md");
    crate::io::write_atomic(&path, index.as_bytes())?;
    written.push(path);
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;

    const CHAPTER: Chapter = Chapter {
        file: "chapter-9.md",
        title: "Chapter 9",
        reports: &[("A run", "run/report.md")],
    };

    #[test]
    fn a_chapter_gathers_its_reports_without_their_figures() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::create_dir_all(dir.path().join("run")).unwrap();
        std::fs::write(
            dir.path().join("run/report.md"),
            "# Run\n\n| a | b |\n|---|---|\n| 1 | 2 |\n\n![plot](plot.svg)\n## Detail\n",
        )
        .unwrap();
        let out = dir.path().join("docs");
        let written = write_results(dir.path(), &out, &[CHAPTER]).unwrap();
        assert_eq!(written.len(), 2);
        let text = std::fs::read_to_string(out.join("chapter-9.md")).unwrap();
        assert!(text.starts_with("# Chapter 9\n"), "{text}");
        assert!(text.contains("## A run\n\nFrom `run/report.md`.\n\n### Run\n"));
        assert!(text.contains("| 1 | 2 |\n") && text.contains("#### Detail\n"));
        assert!(!text.contains("plot.svg"));
        let index = std::fs::read_to_string(out.join("README.md")).unwrap();
        assert!(index.contains("- [Chapter 9](chapter-9.md)\n"));
    }

    #[test]
    fn a_missing_report_is_an_error_naming_it_and_nothing_is_written() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("docs");
        let error = write_results(dir.path(), &out, &[CHAPTER])
            .unwrap_err()
            .to_string();
        assert!(error.contains("run/report.md"), "{error}");
        assert!(!out.exists());
    }
}
