//! Fixation datasets on disk. Two layouts, which may be combined:
//!
//! ```text
//! DIR/stimuli/NAME.jpg|png           the images (required)
//! DIR/fixation_maps/NAME.jpg|png     continuous human fixation maps, the size of their image
//!                                    (MIT1003 / the MIT benchmark)
//! DIR/fixations.csv                  fixation points: header with image, x, y (x = column,
//!  or DIR/derived/fixations.csv      y = row), optional subject, onset_s, duration_s (NUS)
//! DIR/dataset.toml                   optional: [fixations] origin = 0 | 1 (the CSV's first
//!                                    pixel; MATLAB exports are 1-based)
//! ```
//!
//! Points are returned 0-based in their image's pixels; points outside their image (eye
//! trackers report a few) are dropped and counted. Every stimulus needs a map or points.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use super::metrics::Fixation;
use super::SaliencyError;

/// One stimulus with its fixation data.
#[derive(Debug, Clone)]
pub struct DatasetItem {
    /// File stem of the stimulus.
    pub name: String,
    /// The stimulus file.
    pub image: PathBuf,
    /// Its size in pixels.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// The continuous fixation map, if the dataset has one.
    pub fixation_map: Option<PathBuf>,
    /// Fixation points, 0-based in the image's pixels (empty if the dataset has none).
    pub fixations: Vec<Fixation>,
    /// Points dropped for lying outside the image.
    pub dropped: usize,
}

/// A fixation dataset: its stimuli in name order.
#[derive(Debug, Clone)]
pub struct FixationDataset {
    /// The directory.
    pub root: PathBuf,
    /// The stimuli.
    pub items: Vec<DatasetItem>,
    /// Where the points came from, if any.
    pub fixations_csv: Option<PathBuf>,
}

/// A fixation dataset's `dataset.toml`: its settings (the origin of the fixations' pixel
/// coordinates).
#[derive(Debug, Default, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DatasetToml {
    #[serde(default)]
    fixations: FixationsToml,
}

#[derive(Debug, Default, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct FixationsToml {
    origin: Option<f64>,
}

impl DatasetToml {
    /// Reads a dataset's `dataset.toml`.
    pub fn read(path: &Path) -> Result<Self, SaliencyError> {
        let text = crate::io::read_text(path).map_err(io_err(path))?;
        let config: Self = toml::from_str(&text).map_err(|e| format_err(path, e.to_string()))?;
        if let Some(origin) = config.fixations.origin {
            if !origin.is_finite() {
                return Err(format_err(
                    path,
                    format!("fixations.origin {origin} is not finite"),
                ));
            }
        }
        Ok(config)
    }
}

fn is_image(path: &Path) -> bool {
    matches!(
        path.extension()
            .and_then(|e| e.to_str())
            .map(|e| e.to_ascii_lowercase())
            .as_deref(),
        Some("jpg" | "jpeg" | "png")
    )
}

fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> SaliencyError + '_ {
    move |source| SaliencyError::Io {
        path: path.to_path_buf(),
        source,
    }
}

fn format_err(path: &Path, reason: impl Into<String>) -> SaliencyError {
    SaliencyError::Format {
        path: path.to_path_buf(),
        reason: reason.into(),
    }
}

/// The `.jpg`, `.jpeg` and `.png` files in `dir`, in name order; an error when there are none.
pub fn list_images(dir: &Path) -> Result<Vec<PathBuf>, SaliencyError> {
    let mut images: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(io_err(dir))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| is_image(p))
        .collect();
    images.sort();
    if images.is_empty() {
        return Err(format_err(dir, "no .jpg or .png images"));
    }
    Ok(images)
}

/// The images at `paths`, each read and scaled to a longest side of `max_side`.
pub fn read_images_within(
    paths: &[PathBuf],
    max_side: usize,
) -> Result<Vec<super::RgbImage>, SaliencyError> {
    paths
        .iter()
        .map(|p| Ok(super::RgbImage::read(p)?.fit_within(max_side)))
        .collect()
}

/// The size of an image file from its header.
pub fn image_size(path: &Path) -> Result<(usize, usize), SaliencyError> {
    let (w, h) = image::image_dimensions(path)
        .map_err(|e| format_err(path, format!("not a readable image: {e}")))?;
    if w == 0 || h == 0 {
        return Err(format_err(path, "an image of zero size"));
    }
    Ok((w as usize, h as usize))
}

impl FixationDataset {
    /// Loads the dataset at `dir`; `origin` overrides `dataset.toml`'s coordinate origin.
    pub fn load(dir: &Path, origin: Option<f64>) -> Result<Self, SaliencyError> {
        let stimuli_dir = dir.join("stimuli");
        let images = list_images(&stimuli_dir)?;
        let toml_path = dir.join("dataset.toml");
        let config = if toml_path.exists() {
            DatasetToml::read(&toml_path)?
        } else {
            DatasetToml::default()
        };
        let origin = origin.or(config.fixations.origin).unwrap_or(0.0);
        let csv = [dir.join("fixations.csv"), dir.join("derived/fixations.csv")]
            .into_iter()
            .find(|p| p.is_file());
        let names: Vec<String> = images
            .iter()
            .map(|p| {
                p.file_stem()
                    .map(|s| s.to_string_lossy().into_owned())
                    .unwrap_or_default()
            })
            .collect();
        let mut points = match &csv {
            Some(path) => read_fixations_csv(path, origin, &names)?,
            None => BTreeMap::new(),
        };
        let maps_dir = dir.join("fixation_maps");
        let mut items = Vec::with_capacity(images.len());
        for (image, name) in images.into_iter().zip(names) {
            let (width, height) = image_size(&image)?;
            let fixation_map = ["jpg", "jpeg", "png"]
                .iter()
                .map(|ext| maps_dir.join(format!("{name}.{ext}")))
                .find(|p| p.is_file());
            if let Some(map) = &fixation_map {
                let (mw, mh) = image_size(map)?;
                if (mw, mh) != (width, height) {
                    return Err(format_err(
                        map,
                        format!(
                            "a {mw}×{mh} fixation map for the {width}×{height} stimulus {}",
                            image.display()
                        ),
                    ));
                }
            }
            let raw = points.remove(&name).unwrap_or_default();
            if raw.is_empty() && fixation_map.is_none() {
                let source = csv
                    .as_ref()
                    .map(|c| format!("no rows in {}", c.display()))
                    .unwrap_or_else(|| format!("no file in {}", maps_dir.display()));
                return Err(format_err(
                    &image,
                    format!("no fixations for this stimulus ({source})"),
                ));
            }
            let before = raw.len();
            let fixations: Vec<Fixation> = raw
                .into_iter()
                .filter(|f| {
                    let (x, y) = (f.x.round(), f.y.round());
                    x >= 0.0 && y >= 0.0 && (x as usize) < width && (y as usize) < height
                })
                .collect();
            let dropped = before - fixations.len();
            if before > 0 && fixations.is_empty() && fixation_map.is_none() {
                return Err(format_err(
                    &image,
                    format!("all {before} fixations lie outside the {width}×{height} image"),
                ));
            }
            items.push(DatasetItem {
                name,
                image,
                width,
                height,
                fixation_map,
                fixations,
                dropped,
            });
        }
        Ok(Self {
            root: dir.to_path_buf(),
            items,
            fixations_csv: csv,
        })
    }
}

/// Reads `image,…,x,y,…` rows (pixels), keeping the images in `names`, grouped by image;
/// 0-based with `origin` removed. Errors name the file and the line.
pub fn read_fixations_csv(
    path: &Path,
    origin: f64,
    names: &[String],
) -> Result<BTreeMap<String, Vec<Fixation>>, SaliencyError> {
    let text = crate::io::read_text(path).map_err(io_err(path))?;
    let mut lines = text.lines().enumerate();
    let header: Vec<&str> = match lines.next() {
        Some((_, h)) => h.split(',').map(str::trim).collect(),
        None => {
            return Err(format_err(
                path,
                "empty file (want a header with image,x,y)",
            ))
        }
    };
    let column = |name: &str| {
        header
            .iter()
            .position(|h| *h == name)
            .ok_or_else(|| format_err(path, format!("no column {name:?} in the header")))
    };
    let (ci, cx, cy) = (column("image")?, column("x")?, column("y")?);
    let mut out: BTreeMap<String, Vec<Fixation>> = BTreeMap::new();
    let mut rows = 0usize;
    for (number, line) in lines {
        if line.trim().is_empty() {
            continue;
        }
        rows += 1;
        let fields: Vec<&str> = line.split(',').map(str::trim).collect();
        let at = |c: usize| {
            fields.get(c).copied().ok_or_else(|| {
                format_err(
                    path,
                    format!(
                        "line {}: {} fields, want {}",
                        number + 1,
                        fields.len(),
                        header.len()
                    ),
                )
            })
        };
        let number_at = |c: usize| -> Result<f64, SaliencyError> {
            let s = at(c)?;
            match s.parse::<f64>() {
                Ok(v) if v.is_finite() => Ok(v),
                _ => Err(format_err(
                    path,
                    format!("line {}: {:?} is not a finite number", number + 1, s),
                )),
            }
        };
        let image = at(ci)?;
        let (x, y) = (number_at(cx)?, number_at(cy)?);
        if names.iter().any(|n| n == image) {
            out.entry(image.to_string()).or_default().push(Fixation {
                x: x - origin,
                y: y - origin,
            });
        }
    }
    if rows == 0 {
        return Err(format_err(path, "no fixation rows after the header"));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write_png(path: &Path, w: u32, h: u32) {
        let img = image::RgbImage::from_pixel(w, h, image::Rgb([10, 20, 30]));
        img.save(path).unwrap();
    }

    #[test]
    fn loads_points_and_maps_and_names_bad_files() {
        let dir = tempfile::tempdir().unwrap();
        let root = dir.path();
        std::fs::create_dir_all(root.join("stimuli")).unwrap();
        std::fs::create_dir_all(root.join("fixation_maps")).unwrap();
        write_png(&root.join("stimuli/a.png"), 8, 6);
        write_png(&root.join("stimuli/b.png"), 4, 4);
        write_png(&root.join("fixation_maps/a.png"), 8, 6);
        std::fs::write(
            root.join("fixations.csv"),
            "image,subject,x,y\nb,1,1.0,2.0\nb,2,9.0,1.0\nzzz,1,1,1\n",
        )
        .unwrap();
        std::fs::write(root.join("dataset.toml"), "[fixations]\norigin = 1\n").unwrap();
        let d = FixationDataset::load(root, None).unwrap();
        assert_eq!(d.items.len(), 2);
        assert!(d.items[0].fixation_map.is_some() && d.items[0].fixations.is_empty());
        assert_eq!(d.items[1].fixations, vec![Fixation { x: 0.0, y: 1.0 }]);
        assert_eq!(d.items[1].dropped, 1);

        // a map of another size
        write_png(&root.join("fixation_maps/a.png"), 5, 6);
        let e = FixationDataset::load(root, None).unwrap_err().to_string();
        assert!(
            e.contains("fixation_maps/a.png") && e.contains("5×6"),
            "{e}"
        );
        write_png(&root.join("fixation_maps/a.png"), 8, 6);

        // a bad number names the file and the line
        std::fs::write(root.join("fixations.csv"), "image,x,y\nb,1,nan\n").unwrap();
        let e = FixationDataset::load(root, None).unwrap_err().to_string();
        assert!(e.contains("fixations.csv") && e.contains("line 2"), "{e}");

        // an empty fixation set
        std::fs::write(root.join("fixations.csv"), "image,x,y\n").unwrap();
        let e = FixationDataset::load(root, None).unwrap_err().to_string();
        assert!(e.contains("no fixation rows"), "{e}");

        // a stimulus without fixations
        std::fs::write(root.join("fixations.csv"), "image,x,y\nzzz,1,1\n").unwrap();
        let e = FixationDataset::load(root, None).unwrap_err().to_string();
        assert!(e.contains("b.png") && e.contains("no fixations"), "{e}");

        // an unreadable image
        std::fs::write(root.join("stimuli/b.png"), b"not a png").unwrap();
        let e = FixationDataset::load(root, None).unwrap_err().to_string();
        assert!(
            e.contains("b.png") && e.contains("not a readable image"),
            "{e}"
        );
    }
}
