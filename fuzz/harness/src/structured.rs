//! Structure-aware mutation of the text formats perceive reads (TOML configurations, JSON
//! parts; URDF's XML in [`xml`]): an input is parsed, one to three of its values are changed as values (a number to
//! zero, its negation, a limit, NaN or infinity; a string to another of the document's; a key
//! removed or copied; an array shortened or grown; a value of another type put in its place),
//! and the document is written out again.
//!
//! A byte-level mutation of a configuration almost always breaks its syntax, so a byte fuzzer
//! spends most of its executions in the TOML or JSON parser's error paths and few in the
//! readers' own checks of the values. These mutants always parse, so they reach the checks.
//! [`crate::smoke`] mixes them with byte mutants, and the cargo-fuzz binaries of the text
//! targets use them as libFuzzer's custom mutator (`fuzz/src/lib.rs`), beside its own.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

mod xml;

/// How a target's input is built, for structure-aware mutation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Structure {
    /// Bytes only (binary formats, CSV): byte-level mutation.
    Bytes,
    /// `prefix` bytes (kept, and now and then changed) followed by a TOML document.
    Toml {
        /// Leading bytes before the document (a reader selector).
        prefix: usize,
    },
    /// `prefix` bytes followed by a JSON document.
    Json {
        /// Leading bytes before the document.
        prefix: usize,
    },
    /// An XML document (URDF): elements and attributes mutated ([`xml`]).
    Xml,
}

/// A parsed document, as one tree for both syntaxes.
#[derive(Debug, Clone, PartialEq)]
enum Node {
    Null,
    Bool(bool),
    Int(i64),
    Float(f64),
    Text(String),
    List(Vec<Node>),
    Map(Vec<(String, Node)>),
}

impl Node {
    fn from_toml(value: toml::Value) -> Node {
        match value {
            toml::Value::Boolean(b) => Node::Bool(b),
            toml::Value::Integer(i) => Node::Int(i),
            toml::Value::Float(f) => Node::Float(f),
            toml::Value::String(s) => Node::Text(s),
            toml::Value::Datetime(d) => Node::Text(d.to_string()),
            toml::Value::Array(a) => Node::List(a.into_iter().map(Node::from_toml).collect()),
            toml::Value::Table(t) => Node::Map(
                t.into_iter()
                    .map(|(k, v)| (k, Node::from_toml(v)))
                    .collect(),
            ),
        }
    }

    /// TOML has no null: a null value is left out of its table or array.
    fn to_toml(&self) -> Option<toml::Value> {
        Some(match self {
            Node::Null => return None,
            Node::Bool(b) => toml::Value::Boolean(*b),
            Node::Int(i) => toml::Value::Integer(*i),
            Node::Float(f) => toml::Value::Float(*f),
            Node::Text(s) => toml::Value::String(s.clone()),
            Node::List(a) => toml::Value::Array(a.iter().filter_map(Node::to_toml).collect()),
            Node::Map(m) => toml::Value::Table(
                m.iter()
                    .filter_map(|(k, v)| Some((k.clone(), v.to_toml()?)))
                    .collect(),
            ),
        })
    }

    fn from_json(value: serde_json::Value) -> Node {
        match value {
            serde_json::Value::Null => Node::Null,
            serde_json::Value::Bool(b) => Node::Bool(b),
            serde_json::Value::Number(n) => match n.as_i64() {
                Some(i) => Node::Int(i),
                None => Node::Float(n.as_f64().unwrap_or(f64::NAN)),
            },
            serde_json::Value::String(s) => Node::Text(s),
            serde_json::Value::Array(a) => Node::List(a.into_iter().map(Node::from_json).collect()),
            serde_json::Value::Object(o) => Node::Map(
                o.into_iter()
                    .map(|(k, v)| (k, Node::from_json(v)))
                    .collect(),
            ),
        }
    }

    /// JSON has no NaN or infinity: they are written as null, as perceive's parts write them.
    fn to_json(&self) -> serde_json::Value {
        match self {
            Node::Null => serde_json::Value::Null,
            Node::Bool(b) => serde_json::Value::Bool(*b),
            Node::Int(i) => serde_json::Value::from(*i),
            Node::Float(f) => serde_json::Number::from_f64(*f)
                .map(serde_json::Value::Number)
                .unwrap_or(serde_json::Value::Null),
            Node::Text(s) => serde_json::Value::String(s.clone()),
            Node::List(a) => serde_json::Value::Array(a.iter().map(Node::to_json).collect()),
            Node::Map(m) => {
                serde_json::Value::Object(m.iter().map(|(k, v)| (k.clone(), v.to_json())).collect())
            }
        }
    }

    /// The paths (child indices from the root) of every node, the root first.
    fn paths(&self) -> Vec<Vec<usize>> {
        fn walk(node: &Node, path: &mut Vec<usize>, out: &mut Vec<Vec<usize>>) {
            out.push(path.clone());
            let children: Vec<&Node> = match node {
                Node::List(a) => a.iter().collect(),
                Node::Map(m) => m.iter().map(|(_, v)| v).collect(),
                _ => return,
            };
            for (i, child) in children.into_iter().enumerate() {
                path.push(i);
                walk(child, path, out);
                path.pop();
            }
        }
        let mut out = Vec::new();
        walk(self, &mut Vec::new(), &mut out);
        out
    }

    fn at(&self, path: &[usize]) -> Option<&Node> {
        path.iter().try_fold(self, |node, &i| match node {
            Node::List(a) => a.get(i),
            Node::Map(m) => m.get(i).map(|(_, v)| v),
            _ => None,
        })
    }

    fn at_mut(&mut self, path: &[usize]) -> Option<&mut Node> {
        path.iter().try_fold(self, |node, &i| match node {
            Node::List(a) => a.get_mut(i),
            Node::Map(m) => m.get_mut(i).map(|(_, v)| v),
            _ => None,
        })
    }

    fn strings(&self, out: &mut Vec<String>) {
        match self {
            Node::Text(s) => out.push(s.clone()),
            Node::List(a) => a.iter().for_each(|n| n.strings(out)),
            Node::Map(m) => m.iter().for_each(|(k, v)| {
                out.push(k.clone());
                v.strings(out)
            }),
            _ => {}
        }
    }
}

/// Integers at the edges of what readers check: counts, indices, sizes, seeds.
fn interesting_int(n: i64, rng: &mut ChaCha8Rng) -> i64 {
    match rng.random_range(0..14) {
        0 => 0,
        1 => 1,
        2 => -1,
        3 => 2,
        4 => n.saturating_add(1),
        5 => n.saturating_sub(1),
        6 => n.saturating_neg(),
        7 => n.saturating_mul(2),
        8 => i64::MAX,
        9 => i64::MIN,
        10 => 1 << 31,
        11 => 1 << 32,
        12 => 65_536,
        _ => rng.random_range(-10..100),
    }
}

/// Floats at the edges of what readers check: signs, zero, limits, NaN and infinities.
fn interesting_float(x: f64, rng: &mut ChaCha8Rng) -> f64 {
    match rng.random_range(0..14) {
        0 => 0.0,
        1 => -0.0,
        2 => -x,
        3 => x * 2.0,
        4 => x / 2.0,
        5 => x + 1.0,
        6 => 1e308,
        7 => -1e308,
        8 => 1e-320,
        9 => f64::NAN,
        10 => f64::INFINITY,
        11 => f64::NEG_INFINITY,
        12 => 1.0,
        _ => x * 1e6,
    }
}

/// One of the document's `strings`, or the empty string when it has none.
fn pick_string(strings: &[String], rng: &mut ChaCha8Rng) -> String {
    match strings.len() {
        0 => String::new(),
        n => strings[rng.random_range(0..n)].clone(),
    }
}

/// One mutation of the node at a random path of `root`; `strings` are the document's.
fn mutate_once(root: &mut Node, strings: &[String], rng: &mut ChaCha8Rng) {
    let paths = root.paths();
    let path = &paths[rng.random_range(0..paths.len())];
    let donor_path = &paths[rng.random_range(0..paths.len())];
    // The root stays a table (a TOML document is one): it gets the value mutations only.
    let first = if path.is_empty() { 2 } else { 0 };
    let operation = rng.random_range(first..10);
    // Only the first operation copies a donor; the others leave the tree as it is.
    let donor = (operation == 0)
        .then(|| root.at(donor_path).cloned())
        .flatten();
    let Some(node) = root.at_mut(path) else {
        return;
    };
    match operation {
        // A value of the document put in place of another (its subtree, or an ancestor's).
        0 => {
            if let Some(donor) = donor {
                *node = donor;
            }
        }
        // A value of another type.
        1 => {
            *node = match (rng.random_range(0..5), &*node) {
                (0, Node::Int(i)) => Node::Float(*i as f64),
                (0, Node::Float(f)) => Node::Int(*f as i64),
                (0, _) | (1, _) => Node::Int(interesting_int(0, rng)),
                (2, _) => Node::Text(pick_string(strings, rng)),
                (3, other) => Node::List(vec![other.clone()]),
                _ => Node::Map(Vec::new()),
            }
        }
        _ => match node {
            Node::Null => *node = Node::Float(interesting_float(1.0, rng)),
            Node::Bool(b) => *b = !*b,
            Node::Int(i) => *i = interesting_int(*i, rng),
            Node::Float(f) => *f = interesting_float(*f, rng),
            Node::Text(s) => {
                *s = match rng.random_range(0..5) {
                    0 => String::new(),
                    1 => format!("{s}{s}"),
                    2 => s.chars().skip(1).collect(),
                    3 => "nan".into(),
                    _ => pick_string(strings, rng),
                }
            }
            Node::List(a) => match rng.random_range(0..4) {
                0 if !a.is_empty() => {
                    a.remove(rng.random_range(0..a.len()));
                }
                1 if !a.is_empty() => {
                    let copy = a[rng.random_range(0..a.len())].clone();
                    a.insert(rng.random_range(0..=a.len()), copy);
                }
                2 => a.clear(),
                _ => a.truncate(1),
            },
            Node::Map(m) => match rng.random_range(0..3) {
                0 if !m.is_empty() => {
                    m.remove(rng.random_range(0..m.len()));
                }
                1 if !m.is_empty() => {
                    // A key renamed to another name of the document (a misspelt or moved key).
                    let i = rng.random_range(0..m.len());
                    m[i].0 = pick_string(strings, rng);
                }
                _ => {
                    if let Some(donor) = renamed_copy(m, rng) {
                        m.push(donor);
                    }
                }
            },
        },
    }
}

/// A copy of one of the map's own entries under a new name, so that a duplicated entry does
/// not make the document invalid.
fn renamed_copy(m: &[(String, Node)], rng: &mut ChaCha8Rng) -> Option<(String, Node)> {
    if m.is_empty() {
        return None;
    }
    let (k, v) = &m[rng.random_range(0..m.len())];
    Some((format!("{k}_{}", rng.random_range(0..100)), v.clone()))
}

/// One structure-aware mutant of `data` for a target of `structure`, from `seed`; `None` when
/// the target reads bytes only, or `data` does not parse as its syntax (the caller mutates its
/// bytes instead). Same `data` and seed, same mutant.
pub fn structured_mutant(structure: Structure, data: &[u8], seed: u64) -> Option<Vec<u8>> {
    let (prefix, json) = match structure {
        Structure::Bytes => return None,
        Structure::Xml => {
            let text = std::str::from_utf8(data).ok()?;
            return xml::mutant(text, &mut ChaCha8Rng::seed_from_u64(seed)).map(String::into_bytes);
        }
        Structure::Toml { prefix } => (prefix, false),
        Structure::Json { prefix } => (prefix, true),
    };
    if data.len() < prefix {
        return None;
    }
    let text = std::str::from_utf8(&data[prefix..]).ok()?;
    let mut root = if json {
        Node::from_json(serde_json::from_str(text).ok()?)
    } else {
        Node::from_toml(toml::Value::Table(toml::from_str(text).ok()?))
    };
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut strings = Vec::new();
    root.strings(&mut strings);
    for _ in 0..rng.random_range(1..=3) {
        mutate_once(&mut root, &strings, &mut rng);
    }
    let mut head = data[..prefix].to_vec();
    if !head.is_empty() && rng.random_range(0..8) == 0 {
        let i = rng.random_range(0..head.len());
        head[i] = rng.random();
    }
    let body = if json {
        serde_json::to_string(&root.to_json()).ok()?
    } else {
        match root.to_toml()? {
            toml::Value::Table(table) => toml::to_string(&table).ok()?,
            _ => return None, // the root was replaced by a scalar: no TOML document
        }
    };
    head.extend_from_slice(body.as_bytes());
    Some(head)
}

#[cfg(test)]
mod tests {
    use super::*;

    const CONFIG: &str = "seed = 7\nname = \"arm\"\n[training]\nepochs = 40\nrate = 1e-3\n\
                          layers = [10, 5]\nclip = true\n";

    fn mutants(structure: Structure, data: &[u8], seeds: std::ops::Range<u64>) -> Vec<Vec<u8>> {
        seeds
            .filter_map(|seed| structured_mutant(structure, data, seed))
            .collect()
    }

    #[test]
    fn toml_mutants_parse_keep_their_prefix_and_change_values() {
        let mut data = vec![3u8];
        data.extend_from_slice(CONFIG.as_bytes());
        let all = mutants(Structure::Toml { prefix: 1 }, &data, 0..300);
        assert_eq!(
            all.len(),
            300,
            "every seed gives a mutant of a valid document"
        );
        let mut changed = 0;
        let mut non_finite = 0;
        for m in &all {
            let text = std::str::from_utf8(&m[1..]).expect("UTF-8");
            let table: toml::Table = toml::from_str(text).expect("a mutant parses");
            if m[1..] != data[1..] {
                changed += 1;
            }
            non_finite += text.contains("nan") as usize + text.contains("inf") as usize;
            let _ = table;
        }
        assert!(changed > 250, "only {changed} of 300 mutants differ");
        assert!(non_finite > 0, "no mutant carries NaN or infinity");
        assert!(all.iter().filter(|m| m[0] == 3).count() > 200);
        assert!(
            all.iter().any(|m| m[0] != 3),
            "the prefix is changed now and then"
        );
    }

    #[test]
    fn json_mutants_parse_and_are_seeded() {
        let data = br#"{"format": "part", "runs": [{"seed": 1, "error": 0.5}, {"seed": 2, "error": null}]}"#;
        let structure = Structure::Json { prefix: 0 };
        let all = mutants(structure, data, 0..200);
        assert_eq!(all.len(), 200);
        for m in &all {
            serde_json::from_slice::<serde_json::Value>(m).expect("a mutant parses");
        }
        assert_eq!(
            all,
            mutants(structure, data, 0..200),
            "same seed, same mutant"
        );
        assert_ne!(
            structured_mutant(structure, data, 1),
            structured_mutant(structure, data, 2)
        );
    }

    #[test]
    fn bytes_and_unparsable_inputs_give_no_mutant() {
        assert_eq!(structured_mutant(Structure::Bytes, b"a = 1", 0), None);
        let toml = Structure::Toml { prefix: 1 };
        assert_eq!(structured_mutant(toml, b"", 0), None);
        assert_eq!(structured_mutant(toml, b"xa = [", 0), None);
        assert_eq!(structured_mutant(toml, b"x\xff = 1", 0), None);
        assert_eq!(
            structured_mutant(Structure::Json { prefix: 0 }, b"{", 0),
            None
        );
    }
}
