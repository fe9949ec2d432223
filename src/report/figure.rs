//! Report figures: charts drawn with plotters on a white SVG canvas, landing whole.
//!
//! Every figure the commands, training and evaluation write goes through here: a canvas of a
//! given size, the caller's charts, and the file written under its final name only once it is
//! complete ([`crate::io::write_atomic`]). The legend box and its line swatches look the same
//! in every report. A drawing returns its caller's error type, which takes [`ReportError`].

use std::path::Path;

use plotters::coord::{CoordTranslate, Shift};
use plotters::prelude::*;

use super::ReportError;

/// The drawing area a figure is drawn on (the whole canvas; split it for panels).
pub type Canvas<'a> = DrawingArea<SVGBackend<'a>, Shift>;

/// Draws a figure of `size` pixels (width, height) on a white canvas and returns its SVG text.
pub fn render_svg<E: From<ReportError>>(
    size: (u32, u32),
    draw: impl FnOnce(&Canvas<'_>) -> Result<(), E>,
) -> Result<String, E> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        root.fill(&WHITE).map_err(ReportError::from)?;
        draw(&root)?;
        root.present().map_err(ReportError::from)?;
    }
    Ok(svg)
}

/// [`render_svg`], then the figure written to `path` atomically: a failed drawing leaves no file.
pub fn write_svg<E: From<ReportError>>(
    path: &Path,
    size: (u32, u32),
    draw: impl FnOnce(&Canvas<'_>) -> Result<(), E>,
) -> Result<(), E> {
    let svg = render_svg(size, draw)?;
    crate::io::write_atomic(path, svg.as_bytes()).map_err(ReportError::from)?;
    Ok(())
}

/// The least and greatest of `values`, for a chart's axis. An error naming `what` when there
/// are none, when one is not finite, or when they span more than an f64 holds (−10³⁰⁸ to
/// 10³⁰⁸): plotters, given an axis that is not finite, never finishes drawing it.
pub fn extent(
    what: &str,
    values: impl IntoIterator<Item = f64>,
) -> Result<(f64, f64), ReportError> {
    let axis = |reason: String| ReportError::Axis {
        what: what.to_string(),
        reason,
    };
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values {
        if !v.is_finite() {
            return Err(axis(format!("a value is {v}, which cannot be drawn")));
        }
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if lo > hi {
        return Err(axis("nothing to draw".into()));
    }
    if !(hi - lo).is_finite() {
        return Err(axis(format!(
            "the values span {lo:e} to {hi:e}, wider than a chart's axis can be"
        )));
    }
    Ok((lo, hi))
}

/// The axis of a chart of `values`: their [`extent`] widened on each side by `pad_fraction` of
/// its span, or of `min_span` where the span is less. Errors as [`extent`] does, and where the
/// padding takes an end past what an f64 holds.
pub fn padded_range(
    what: &str,
    values: impl IntoIterator<Item = f64>,
    pad_fraction: f64,
    min_span: f64,
) -> Result<std::ops::Range<f64>, ReportError> {
    let (lo, hi) = extent(what, values)?;
    let pad = pad_fraction * (hi - lo).max(min_span);
    let range = (lo - pad)..(hi + pad);
    if !(range.end - range.start).is_finite() {
        return Err(ReportError::Axis {
            what: what.to_string(),
            reason: format!("the values span {lo:e} to {hi:e}, wider than a chart's axis can be"),
        });
    }
    Ok(range)
}

/// The legend of a chart's labelled series at `position`: a white, translucent box with a
/// black border. plotters places it at [`SeriesLabelPosition::MiddleRight`] unless told.
pub fn draw_legend<'chart, 'svg: 'chart, CT: CoordTranslate>(
    chart: &mut ChartContext<'chart, SVGBackend<'svg>, CT>,
    position: SeriesLabelPosition,
) -> Result<(), ReportError> {
    chart
        .configure_series_labels()
        .position(position)
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()?;
    Ok(())
}

/// The legend's swatch of a line series: a 16-px stroke in the series' `style`.
pub fn line_swatch(style: impl Into<ShapeStyle>) -> impl Fn((i32, i32)) -> PathElement<(i32, i32)> {
    let style = style.into();
    move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], style)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn two_lines(root: &Canvas<'_>) -> Result<(), ReportError> {
        let mut chart = ChartBuilder::on(root)
            .margin(10)
            .x_label_area_size(30)
            .y_label_area_size(30)
            .build_cartesian_2d(0.0f64..1.0, 0.0f64..1.0)?;
        chart.configure_mesh().draw()?;
        for (label, colour, y) in [("low", BLUE, 0.25), ("high", RED, 0.75)] {
            chart
                .draw_series(LineSeries::new([(0.0, y), (1.0, y)], colour))?
                .label(label)
                .legend(line_swatch(colour.stroke_width(2)));
        }
        draw_legend(&mut chart, SeriesLabelPosition::UpperRight)
    }

    #[test]
    fn a_figure_is_a_whole_svg_of_its_size_with_its_legend_and_the_same_every_time() {
        let svg = render_svg((320, 200), two_lines).expect("draws");
        assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
        assert!(svg.contains(r#"width="320""#) && svg.contains(r#"height="200""#));
        assert!(
            svg.contains(">\nlow\n</text>") && svg.contains(">\nhigh\n</text>"),
            "legend labels"
        );
        assert_eq!(svg, render_svg((320, 200), two_lines).expect("draws"));
    }

    #[test]
    fn a_failed_drawing_writes_no_file() {
        let dir = tempfile::tempdir().expect("temp dir");
        let path = dir.path().join("figure.svg");
        let failed = write_svg(&path, (100, 100), |_| {
            Err(ReportError::Axis {
                what: "test".into(),
                reason: "no data to draw".into(),
            })
        });
        assert!(failed.is_err());
        assert!(!path.exists());
        assert_eq!(std::fs::read_dir(dir.path()).expect("lists").count(), 0);
        write_svg(&path, (320, 200), two_lines).expect("writes");
        let written = std::fs::read_to_string(&path).expect("reads");
        assert_eq!(written, render_svg((320, 200), two_lines).expect("draws"));
    }

    #[test]
    fn axes_of_values_that_cannot_be_drawn_are_errors_that_name_them() {
        assert_eq!(extent("x", [2.0, -1.0, 0.5]).expect("finite"), (-1.0, 2.0));
        let r = padded_range("x", [1.0, 1.0], 0.05, 0.1).expect("one value");
        assert!((r.start - 0.995).abs() < 1e-12 && (r.end - 1.005).abs() < 1e-12);
        let wide = format!(
            "{:#}",
            extent("keyframes", [-1e308, 1e308]).expect_err("overflows")
        );
        assert!(
            wide.contains("keyframes") && wide.contains("wider"),
            "{wide}"
        );
        let padded = padded_range("readings", [-8.9e307, 8.9e307], 0.05, 0.1);
        assert!(padded.is_err(), "the padding overflows: {padded:?}");
        let nan = format!(
            "{:#}",
            extent("readings", [1.0, f64::NAN]).expect_err("NaN")
        );
        assert!(nan.contains("NaN"), "{nan}");
        assert!(extent("nothing", std::iter::empty()).is_err());
    }
}
