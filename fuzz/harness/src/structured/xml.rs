//! Structure-aware mutation of XML documents (URDF): the document is parsed with roxmltree into
//! elements, attributes and text, one to three of them are changed as such, and it is written
//! again. A number inside an attribute (`xyz="0 0 0.1"`, `value="0.5"`) becomes zero, its
//! negation, a limit, NaN or an infinity, or the list loses or gains a number. A name becomes
//! another name of the document, so a joint can name a missing or a repeated link. An attribute
//! is removed or copied from another element. An element is removed, repeated, renamed, or
//! moved under another element.
//!
//! A byte mutation of a URDF mostly breaks a tag or an attribute's quotes, so the reader stops
//! in the XML parser. These mutants are well-formed XML, so they reach the URDF reader's checks
//! of the link tree, the joints and the inertias.

use rand::Rng;
use rand_chacha::ChaCha8Rng;

use super::{interesting_float, interesting_int, pick_string};
use perceive::dynamics::urdf::escape_xml;

/// An element, with its attributes and children in document order.
#[derive(Debug, Clone, PartialEq)]
struct Element {
    name: String,
    attributes: Vec<(String, String)>,
    children: Vec<Child>,
}

#[derive(Debug, Clone, PartialEq)]
enum Child {
    Element(Element),
    Text(String),
}

impl Element {
    /// The element tree of a roxmltree element; comments and processing instructions are left
    /// out, and whitespace-only text too.
    fn from_node(node: roxmltree::Node) -> Element {
        Element {
            name: node.tag_name().name().to_string(),
            attributes: node
                .attributes()
                .map(|a| (a.name().to_string(), a.value().to_string()))
                .collect(),
            children: node
                .children()
                .filter_map(|c| {
                    if c.is_element() {
                        Some(Child::Element(Element::from_node(c)))
                    } else if c.is_text() {
                        c.text()
                            .filter(|t| !t.trim().is_empty())
                            .map(|t| Child::Text(t.to_string()))
                    } else {
                        None
                    }
                })
                .collect(),
        }
    }

    fn write(&self, depth: usize, out: &mut String) {
        out.push_str(&"  ".repeat(depth));
        out.push('<');
        out.push_str(&self.name);
        for (name, value) in &self.attributes {
            out.push(' ');
            out.push_str(name);
            out.push_str("=\"");
            escape_xml(value, out);
            out.push('"');
        }
        if self.children.is_empty() {
            out.push_str("/>\n");
            return;
        }
        out.push_str(">\n");
        for child in &self.children {
            match child {
                Child::Element(e) => e.write(depth + 1, out),
                Child::Text(t) => {
                    escape_xml(t, out);
                    out.push('\n');
                }
            }
        }
        out.push_str(&"  ".repeat(depth));
        out.push_str(&format!("</{}>\n", self.name));
    }

    /// The paths (child indices from the root) of every element, the root first.
    fn paths(&self) -> Vec<Vec<usize>> {
        fn walk(e: &Element, path: &mut Vec<usize>, out: &mut Vec<Vec<usize>>) {
            out.push(path.clone());
            for (i, child) in e.children.iter().enumerate() {
                if let Child::Element(c) = child {
                    path.push(i);
                    walk(c, path, out);
                    path.pop();
                }
            }
        }
        let mut out = Vec::new();
        walk(self, &mut Vec::new(), &mut out);
        out
    }

    fn at(&self, path: &[usize]) -> Option<&Element> {
        path.iter().try_fold(self, |e, &i| match e.children.get(i) {
            Some(Child::Element(c)) => Some(c),
            _ => None,
        })
    }

    fn at_mut(&mut self, path: &[usize]) -> Option<&mut Element> {
        path.iter()
            .try_fold(self, |e, &i| match e.children.get_mut(i) {
                Some(Child::Element(c)) => Some(c),
                _ => None,
            })
    }

    /// Every element name, attribute name and attribute value of the tree.
    fn strings(&self, out: &mut Vec<String>) {
        out.push(self.name.clone());
        for (name, value) in &self.attributes {
            out.push(name.clone());
            out.push(value.clone());
        }
        for child in &self.children {
            if let Child::Element(c) = child {
                c.strings(out);
            }
        }
    }
}

/// A name of the document fit to be an element's or an attribute's name (the values of the
/// document are names too: a link's, a joint's).
fn is_xml_name(s: &str) -> bool {
    let mut chars = s.chars();
    chars
        .next()
        .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || "_-.".contains(c))
}

/// An attribute value changed: one of its numbers, the count of its numbers, or the whole value.
fn mutate_value(value: &str, strings: &[String], rng: &mut ChaCha8Rng) -> String {
    let numbers: Option<Vec<f64>> = value
        .split_whitespace()
        .map(|w| w.parse::<f64>().ok())
        .collect();
    match numbers {
        Some(mut numbers) if !numbers.is_empty() && rng.random_range(0..4) != 0 => {
            match rng.random_range(0..6) {
                0 => {
                    numbers.remove(rng.random_range(0..numbers.len()));
                }
                1 => numbers.push(interesting_float(1.0, rng)),
                2 => {
                    let i = rng.random_range(0..numbers.len());
                    numbers[i] = interesting_int(numbers[i] as i64, rng) as f64;
                }
                _ => {
                    let i = rng.random_range(0..numbers.len());
                    numbers[i] = interesting_float(numbers[i], rng);
                }
            }
            let words: Vec<String> = numbers.iter().map(|x| format!("{x:?}")).collect();
            words.join(" ")
        }
        _ => match rng.random_range(0..4) {
            0 => String::new(),
            1 => format!("{value} {value}"),
            _ => pick_string(strings, rng),
        },
    }
}

/// One mutation at a random element of `root`; `strings` are the document's.
fn mutate_once(root: &mut Element, strings: &[String], rng: &mut ChaCha8Rng) {
    let paths = root.paths();
    let path = &paths[rng.random_range(0..paths.len())];
    let donor_path = &paths[rng.random_range(0..paths.len())];
    // The root stays the root: it gets the attribute and children mutations only.
    let first = if path.is_empty() { 3 } else { 0 };
    let operation = rng.random_range(first..10);
    // Only the operations that copy a donor clone it.
    let donor = matches!(operation, 0 | 5)
        .then(|| root.at(donor_path).cloned())
        .flatten();
    match operation {
        // The element removed, repeated, or renamed (its parent changes).
        0..=2 => {
            let (&index, parent_path) = path.split_last().unwrap_or((&0, &[]));
            let Some(parent) = root.at_mut(parent_path) else {
                return;
            };
            match operation {
                0 => {
                    // Another element of the document put in this one's place.
                    if let Some(donor) = donor {
                        parent.children[index] = Child::Element(donor);
                    }
                }
                1 => {
                    parent.children.remove(index);
                }
                _ => {
                    let copy = parent.children[index].clone();
                    parent.children.insert(index, copy);
                }
            }
        }
        _ => {
            let Some(element) = root.at_mut(path) else {
                return;
            };
            match operation {
                3 | 4 if !element.attributes.is_empty() => {
                    let i = rng.random_range(0..element.attributes.len());
                    if operation == 3 {
                        element.attributes.remove(i);
                    } else {
                        let name = pick_string(strings, rng);
                        if is_xml_name(&name) && !element.attributes.iter().any(|(n, _)| *n == name)
                        {
                            element.attributes[i].0 = name;
                        }
                    }
                }
                5 => {
                    // Another element moved under this one (a subtree of its own or elsewhere).
                    if let Some(donor) = donor {
                        let at = rng.random_range(0..=element.children.len());
                        element.children.insert(at, Child::Element(donor));
                    }
                }
                6 => {
                    let name = pick_string(strings, rng);
                    if is_xml_name(&name) {
                        element.name = name;
                    }
                }
                _ if !element.attributes.is_empty() => {
                    let i = rng.random_range(0..element.attributes.len());
                    element.attributes[i].1 = mutate_value(&element.attributes[i].1, strings, rng);
                }
                _ => element.children.clear(),
            }
        }
    }
}

/// One structure-aware mutant of the XML document `text`, or `None` when it does not parse.
pub(super) fn mutant(text: &str, rng: &mut ChaCha8Rng) -> Option<String> {
    let document = roxmltree::Document::parse(text).ok()?;
    let mut root = Element::from_node(document.root_element());
    let mut strings = Vec::new();
    root.strings(&mut strings);
    for _ in 0..rng.random_range(1..=3) {
        mutate_once(&mut root, &strings, rng);
    }
    let mut out = String::from("<?xml version=\"1.0\"?>\n");
    root.write(0, &mut out);
    Some(out)
}

#[cfg(test)]
mod tests {
    use rand::SeedableRng;

    use super::*;

    const URDF: &str = r#"<?xml version="1.0"?>
<!-- two links -->
<robot name="arm">
  <link name="base"><inertial><mass value="1.5"/><origin xyz="0 0 0.1"/></inertial></link>
  <link name="upper"/>
  <joint name="shoulder" type="revolute">
    <parent link="base"/><child link="upper"/>
    <limit lower="-1.57" upper="1.57" effort="10 &amp; more" velocity="1"/>
  </joint>
</robot>
"#;

    #[test]
    fn xml_mutants_are_well_formed_and_change_the_document() {
        let parsed = roxmltree::Document::parse(URDF).expect("the test document parses");
        let tree = Element::from_node(parsed.root_element());
        let mut unchanged = String::from("<?xml version=\"1.0\"?>\n");
        tree.write(0, &mut unchanged);
        // The document written without a mutation reads back as the same tree.
        let again = roxmltree::Document::parse(&unchanged).expect("written XML parses");
        assert_eq!(Element::from_node(again.root_element()), tree);
        assert!(
            unchanged.contains("effort=\"10 &amp; more\""),
            "{unchanged}"
        );
        let mut changed = 0;
        let mut non_finite = 0;
        let mut renamed_links = 0;
        for seed in 0..300 {
            let m = mutant(URDF, &mut ChaCha8Rng::seed_from_u64(seed)).expect("a mutant");
            roxmltree::Document::parse(&m).expect("a mutant is well-formed XML");
            changed += (m != unchanged) as usize;
            non_finite += (m.contains("NaN") || m.contains("inf")) as usize;
            renamed_links += ["shoulder", "arm", "revolute", "1.5"]
                .iter()
                .any(|name| m.contains(&format!("link=\"{name}\"")))
                as usize;
        }
        assert!(changed > 250, "only {changed} of 300 mutants differ");
        assert!(non_finite > 0, "no mutant carries NaN or infinity");
        assert!(
            renamed_links > 0,
            "no mutant makes a joint name another of the document's strings as a link"
        );
        let seeded = |seed| mutant(URDF, &mut ChaCha8Rng::seed_from_u64(seed));
        assert_eq!(seeded(5), seeded(5), "same seed, same mutant");
    }

    #[test]
    fn malformed_xml_gives_no_mutant() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        assert_eq!(mutant("<robot><link></robot>", &mut rng), None);
        assert_eq!(mutant("", &mut rng), None);
    }
}
