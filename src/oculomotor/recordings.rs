//! Measured saccades from eye-tracking recordings, to fit the infomax eye to in place of the
//! default targets. A CSV with a header naming `trial`, `time_s` and `position_deg` (other
//! columns are ignored), one row per sample, each trial's rows in time order; velocities are
//! central differences of the positions.

use std::collections::BTreeMap;
use std::path::Path;

/// One trial: its samples and the velocity derived from them.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Trial {
    /// The trial's name in the file.
    pub name: String,
    /// Times (s).
    pub time: Vec<f64>,
    /// Positions (deg).
    pub position: Vec<f64>,
    /// Velocities (deg/s), central differences (one-sided at the ends).
    pub velocity: Vec<f64>,
}

impl Trial {
    /// The movement's amplitude: last position less first.
    pub fn amplitude(&self) -> f64 {
        self.position.last().copied().unwrap_or(0.0) - self.position.first().copied().unwrap_or(0.0)
    }
}

/// Errors name the file and, where there is one, the line.
#[derive(Debug, thiserror::Error)]
#[error("{path}: {reason}")]
pub struct RecordingError {
    /// The file.
    pub path: String,
    /// What is wrong.
    pub reason: String,
}

/// Reads the trials of `path`, in the order they first appear.
pub fn read_trials(path: &Path) -> Result<Vec<Trial>, RecordingError> {
    let err = |reason: String| RecordingError {
        path: path.display().to_string(),
        reason,
    };
    let text = crate::io::read_text(path).map_err(|e| err(format!("reading: {e}")))?;
    let mut lines = text.lines().enumerate();
    let header: Vec<&str> = lines
        .next()
        .map(|(_, h)| h.split(',').map(str::trim).collect())
        .ok_or_else(|| err("empty file (want a header with trial,time_s,position_deg)".into()))?;
    let column = |name: &str| {
        header
            .iter()
            .position(|h| *h == name)
            .ok_or_else(|| err(format!("no column {name:?} in the header")))
    };
    let (ct, cs, cp) = (column("trial")?, column("time_s")?, column("position_deg")?);
    let mut order = Vec::new();
    let mut samples: BTreeMap<String, Vec<(f64, f64)>> = BTreeMap::new();
    for (number, line) in lines {
        if line.trim().is_empty() {
            continue;
        }
        let fields: Vec<&str> = line.split(',').map(str::trim).collect();
        let field = |c: usize| {
            fields.get(c).copied().ok_or_else(|| {
                err(format!(
                    "line {}: {} fields, want {}",
                    number + 1,
                    fields.len(),
                    header.len()
                ))
            })
        };
        let number_at = |c: usize| -> Result<f64, RecordingError> {
            let s = field(c)?;
            s.parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| err(format!("line {}: {s:?} is not a finite number", number + 1)))
        };
        let trial = field(ct)?.to_string();
        let (t, p) = (number_at(cs)?, number_at(cp)?);
        let list = samples.entry(trial.clone()).or_insert_with(|| {
            order.push(trial.clone());
            Vec::new()
        });
        if let Some(&(last, _)) = list.last() {
            if t <= last {
                return Err(err(format!(
                    "line {}: trial {trial:?} goes back in time ({t} s after {last} s)",
                    number + 1
                )));
            }
        }
        list.push((t, p));
    }
    if order.is_empty() {
        return Err(err("no samples after the header".into()));
    }
    order
        .into_iter()
        .map(|name| {
            let s = &samples[&name];
            if s.len() < 3 {
                return Err(err(format!(
                    "trial {name:?} has {} samples, want at least 3",
                    s.len()
                )));
            }
            let time: Vec<f64> = s.iter().map(|x| x.0).collect();
            let position: Vec<f64> = s.iter().map(|x| x.1).collect();
            let n = time.len();
            let velocity = (0..n)
                .map(|i| {
                    let (a, b) = (i.saturating_sub(1), (i + 1).min(n - 1));
                    (position[b] - position[a]) / (time[b] - time[a])
                })
                .collect();
            Ok(Trial {
                name,
                time,
                position,
                velocity,
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_trials_and_names_bad_rows() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("saccades.csv");
        let mut csv = String::from("subject,trial,time_s,position_deg\n");
        for k in 0..5 {
            csv.push_str(&format!("s1,a,{},{}\n", k as f64 * 0.001, k as f64 * 0.2));
        }
        for k in 0..4 {
            csv.push_str(&format!("s1,b,{},{}\n", k as f64 * 0.002, 10.0 - k as f64));
        }
        std::fs::write(&path, csv).unwrap();
        let trials = read_trials(&path).unwrap();
        assert_eq!(trials.len(), 2);
        assert_eq!(trials[0].name, "a");
        assert!(trials[0].velocity.iter().all(|v| (v - 200.0).abs() < 1e-9));
        assert!((trials[1].amplitude() + 3.0).abs() < 1e-12);

        for (text, want) in [
            ("trial,time_s\n", "position_deg"),
            ("trial,time_s,position_deg\n", "no samples"),
            ("trial,time_s,position_deg\na,0,1\na,0.001,x\n", "line 3"),
            (
                "trial,time_s,position_deg\na,0.002,1\na,0.001,2\n",
                "back in time",
            ),
            (
                "trial,time_s,position_deg\na,0,1\na,0.001,2\n",
                "at least 3",
            ),
        ] {
            std::fs::write(&path, text).unwrap();
            let e = read_trials(&path).unwrap_err().to_string();
            assert!(e.contains("saccades.csv") && e.contains(want), "{e}");
        }
    }
}
