//! The layers of ARCHITECTURE.md, checked: no module of the core library names a module of a
//! higher layer, in any spelling (`crate::x`, `perceive::x`, `super::…::x`, grouped
//! `crate::{x, …}`), in code or in its tests. The layers are read from ARCHITECTURE.md's
//! `layers` block, so the document and the check cannot drift apart; every top-level module of
//! `src/` must be in one.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use super::common::repo_path;

/// Layer of each top-level module (0 = lowest) and its group, from the ```layers block of
/// ARCHITECTURE.md: one line per layer, top first, `name: module module …`; a line may hold
/// groups side by side, `a: x | b: y`, which may not name each other either.
fn layers(architecture: &str) -> BTreeMap<String, (usize, String)> {
    let block = architecture
        .split("```layers\n")
        .nth(1)
        .and_then(|rest| rest.split("```").next())
        .expect("ARCHITECTURE.md has a ```layers block");
    let lines: Vec<&str> = block.lines().filter(|l| !l.trim().is_empty()).collect();
    let mut out = BTreeMap::new();
    for (i, line) in lines.iter().enumerate() {
        let rank = lines.len() - 1 - i;
        for group in line.split('|') {
            let (name, modules) = group.split_once(':').expect("`layer: modules`");
            for module in modules.split_whitespace() {
                out.insert(module.to_string(), (rank, name.trim().to_string()));
            }
        }
    }
    out
}

/// The module path of a source file below `src/`: `a/b.rs` and `a/b/mod.rs` are `[a, b]`.
fn module_path(relative: &Path) -> Vec<String> {
    let mut parts: Vec<String> = relative
        .iter()
        .map(|p| p.to_string_lossy().into_owned())
        .collect();
    if let Some(last) = parts.pop() {
        let stem = last.trim_end_matches(".rs").to_string();
        if stem != "mod" && stem != "lib" {
            parts.push(stem);
        }
    }
    parts
}

/// Code without its comments (line, doc and block comments) and with the insides of its
/// string literals (plain and raw) blanked, so that only code names modules.
fn without_comments(source: &str) -> String {
    let chars: Vec<char> = source.chars().collect();
    let mut out = String::with_capacity(source.len());
    let mut i = 0;
    while i < chars.len() {
        let c = chars[i];
        let next = chars.get(i + 1).copied();
        if c == '/' && next == Some('/') {
            while i < chars.len() && chars[i] != '\n' {
                i += 1;
            }
            continue;
        }
        if c == '/' && next == Some('*') {
            let mut depth = 0;
            while i < chars.len() {
                if chars[i] == '/' && chars.get(i + 1) == Some(&'*') {
                    depth += 1;
                    i += 2;
                } else if chars[i] == '*' && chars.get(i + 1) == Some(&'/') {
                    depth -= 1;
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    i += 1;
                }
            }
            continue;
        }
        // A raw string r"…", r#"…"#: blanked up to the quote and as many hashes.
        let word_start = i == 0 || !(chars[i - 1].is_alphanumeric() || chars[i - 1] == '_');
        if c == 'r' && word_start && matches!(next, Some('"') | Some('#')) {
            let mut at = i + 1;
            let mut hashes = 0;
            while chars.get(at) == Some(&'#') {
                hashes += 1;
                at += 1;
            }
            if chars.get(at) == Some(&'"') {
                at += 1;
                while at < chars.len() {
                    if chars[at] == '"' && (0..hashes).all(|h| chars.get(at + 1 + h) == Some(&'#'))
                    {
                        at += 1 + hashes;
                        break;
                    }
                    at += 1;
                }
                out.push_str("\"\"");
                i = at;
                continue;
            }
        }
        // A character literal: '"', '\'', '\n', … (a lifetime has no closing quote).
        if c == '\'' {
            if next == Some('\\') {
                let mut at = i + 2;
                while at < chars.len() && chars[at] != '\'' && at < i + 12 {
                    at += 1;
                }
                out.push_str("' '");
                i = at + 1;
                continue;
            }
            if chars.get(i + 2) == Some(&'\'') {
                out.push_str("' '");
                i += 3;
                continue;
            }
        }
        if c == '"' {
            let mut at = i + 1;
            while at < chars.len() && chars[at] != '"' {
                if chars[at] == '\\' {
                    at += 1;
                }
                at += 1;
            }
            out.push_str("\"\"");
            i = at + 1;
            continue;
        }
        out.push(c);
        i += 1;
    }
    out
}

/// The top-level modules that `source`, the file of module `path`, names.
fn named_modules(source: &str, path: &[String]) -> Vec<String> {
    let code = without_comments(source);
    let bytes = code.as_bytes();
    let ident = |at: usize| -> String {
        code[at..]
            .chars()
            .take_while(|c| c.is_alphanumeric() || *c == '_')
            .collect()
    };
    let mut named = Vec::new();
    let mut i = 0;
    while i < code.len() {
        let starts_word = i == 0 || !(bytes[i - 1].is_ascii_alphanumeric() || bytes[i - 1] == b'_');
        let rest = &code[i..];
        if starts_word {
            for root in ["crate::", "perceive::"] {
                if let Some(after) = rest.strip_prefix(root) {
                    let at = i + root.len();
                    if after.starts_with('{') {
                        named.extend(group_heads(&code[at + 1..]));
                    } else {
                        named.push(ident(at));
                    }
                }
            }
            if rest.starts_with("super::") {
                let mut at = i;
                let mut up = 0;
                while code[at..].starts_with("super::") {
                    at += "super::".len();
                    up += 1;
                }
                let depth = path.len().saturating_sub(up);
                if depth == 0 {
                    if code[at..].starts_with('{') {
                        named.extend(group_heads(&code[at + 1..]));
                    } else {
                        named.push(ident(at));
                    }
                } else {
                    named.push(path[0].clone());
                }
            }
        }
        i += rest.chars().next().map_or(1, char::len_utf8);
    }
    named.retain(|m| !m.is_empty() && m != "self" && m != "super");
    named
}

/// The first segment of each path of a `{…}` group (nested groups skipped).
fn group_heads(after_brace: &str) -> Vec<String> {
    let mut depth = 0usize;
    let mut heads = Vec::new();
    let mut at_start = true;
    let mut current = String::new();
    for c in after_brace.chars() {
        match c {
            '{' => depth += 1,
            '}' if depth == 0 => break,
            '}' => depth -= 1,
            ',' if depth == 0 => at_start = true,
            c if depth == 0 && at_start && (c.is_alphanumeric() || c == '_') => current.push(c),
            _ if depth == 0 && at_start && !current.is_empty() => {
                heads.push(std::mem::take(&mut current));
                at_start = false;
            }
            _ => {}
        }
    }
    if !current.is_empty() {
        heads.push(current);
    }
    heads
}

/// Every upward reference in the files `sources` (path below `src/`, text): one line each.
fn upward_references(
    layers: &BTreeMap<String, (usize, String)>,
    sources: &[(PathBuf, String)],
) -> Vec<String> {
    let mut found = Vec::new();
    for (relative, text) in sources {
        let path = module_path(relative);
        let Some(top) = path.first() else { continue };
        let Some((rank, layer)) = layers.get(top) else {
            found.push(format!(
                "src/{}: module {top:?} is in no layer of ARCHITECTURE.md",
                relative.display()
            ));
            continue;
        };
        for named in named_modules(text, &path) {
            if let Some((other, other_layer)) = layers.get(&named) {
                if other > rank {
                    found.push(format!(
                        "src/{}: {top} ({layer}) names {named} ({other_layer}), a higher layer",
                        relative.display()
                    ));
                } else if other == rank && other_layer != layer {
                    found.push(format!(
                        "src/{}: {top} ({layer}) names {named} ({other_layer}), a layer beside it",
                        relative.display()
                    ));
                }
            }
        }
    }
    found.sort();
    found.dedup();
    found
}

fn sources_under(dir: &Path) -> Vec<(PathBuf, String)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for entry in std::fs::read_dir(&d).expect("src/") {
            let path = entry.expect("entry").path();
            if path.is_dir() {
                stack.push(path);
            } else if path.extension().is_some_and(|e| e == "rs") {
                let text = std::fs::read_to_string(&path).expect("a source file");
                out.push((
                    path.strip_prefix(dir).expect("below src").to_path_buf(),
                    text,
                ));
            }
        }
    }
    out.sort();
    out
}

#[test]
fn no_module_names_a_higher_layer() {
    let architecture =
        std::fs::read_to_string(repo_path("ARCHITECTURE.md")).expect("ARCHITECTURE.md");
    let layers = layers(&architecture);
    let sources = sources_under(&repo_path("src"));
    assert!(sources.len() > 50, "{} sources", sources.len());
    let found = upward_references(&layers, &sources);
    assert!(found.is_empty(), "{}", found.join("\n"));
}

#[test]
fn an_upward_reference_is_found_in_every_spelling() {
    let layers = layers(
        "```layers\nexperiment: experiment\ncontrol: control | sim: sim\nmodels: dataset vision\nrobot: robot\n```",
    );
    let at = |file: &str, text: &str| vec![(PathBuf::from(file), text.to_string())];
    for (file, text) in [
        ("control/run.rs", "use crate::sim::PneumaticArm;"),
        (
            "control/run.rs",
            "use crate::{robot::Robot, sim::PneumaticArm};",
        ),
        ("sim/arm.rs", "use crate::control::CascadedPid;"),
        ("dataset/writer.rs", "use crate::sim::scenario::Step;"),
        ("robot/mod.rs", "pub use crate::dataset::Windows;"),
        (
            "control/run.rs",
            "fn f() { let _ = crate::sim::rod(\"1\"); }",
        ),
        ("control/run.rs", "use perceive::experiment::Trace;"),
        ("control/run.rs", "use super::super::sim::SimError;"),
        ("control.rs", "use super::sim::SimError;"),
        ("control/mod.rs", "use super::{sim, robot};"),
        (
            "control/run.rs",
            "#[cfg(test)] mod tests { use crate::experiment::run; }",
        ),
    ] {
        let found = upward_references(&layers, &at(file, text));
        assert_eq!(found.len(), 1, "{file}: {text:?} gave {found:?}");
    }
    for (file, text) in [
        (
            "control/run.rs",
            "use crate::robot::Robot; use super::pid::CascadedPid;",
        ),
        (
            "control/run.rs",
            "// crate::sim::PneumaticArm in a comment\n/// and [`crate::experiment`]",
        ),
        (
            "control/run.rs",
            "let s = \"crate::sim\"; let sim = 1; sim_crate::sim::x();",
        ),
        (
            "experiment/mod.rs",
            "use crate::sim::PneumaticArm; use super::control::x;",
        ),
        (
            "vision/image.rs",
            "use crate::dataset::messages::Image; use crate::robot::Robot;",
        ),
    ] {
        let found = upward_references(&layers, &at(file, text));
        assert!(found.is_empty(), "{file}: {text:?} gave {found:?}");
    }
    let unknown = upward_references(&layers, &at("newmodule.rs", "fn f() {}"));
    assert!(unknown[0].contains("in no layer"), "{unknown:?}");
}
