//! The MCAP conformance suite (foxglove/mcap, tests/fixtures/mcap-conformance/SOURCE.md): our
//! reader yields exactly the expected messages of every valid file, and refuses every file cut
//! short.

use perceive::dataset::reader::read_messages;
use serde_json::Value;

use super::common::repo_path;

fn field<'a>(record: &'a Value, name: &str) -> &'a Value {
    record["fields"]
        .as_array()
        .and_then(|f| f.iter().find(|kv| kv[0] == name))
        .map(|kv| &kv[1])
        .unwrap_or(&Value::Null)
}

#[test]
fn valid_conformance_files_read_exactly_and_cut_ones_are_refused() {
    let root = repo_path("tests/fixtures/mcap-conformance/conformance");
    let dir = tempfile::tempdir().unwrap();
    let mut files = 0;
    let mut messages = 0;
    for group in std::fs::read_dir(&root).unwrap() {
        for entry in std::fs::read_dir(group.unwrap().path()).unwrap() {
            let path = entry.unwrap().path();
            if path.extension().and_then(|e| e.to_str()) != Some("mcap") {
                continue;
            }
            files += 1;
            let expected: Value = serde_json::from_str(
                &std::fs::read_to_string(path.with_extension("json")).unwrap(),
            )
            .unwrap();
            let records = expected["records"].as_array().unwrap();
            let topics: std::collections::BTreeMap<String, String> = records
                .iter()
                .filter(|r| r["type"] == "Channel")
                .map(|r| {
                    (
                        field(r, "id").as_str().unwrap().to_string(),
                        field(r, "topic").as_str().unwrap().to_string(),
                    )
                })
                .collect();
            let want: Vec<(String, u64, Vec<u8>)> = records
                .iter()
                .filter(|r| r["type"] == "Message")
                .map(|r| {
                    let data = field(r, "data")
                        .as_array()
                        .unwrap()
                        .iter()
                        .map(|b| b.as_str().unwrap().parse::<u8>().unwrap())
                        .collect();
                    (
                        topics[field(r, "channel_id").as_str().unwrap()].clone(),
                        field(r, "log_time").as_str().unwrap().parse().unwrap(),
                        data,
                    )
                })
                .collect();
            let got = read_messages(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            let got: Vec<(String, u64, Vec<u8>)> = got
                .into_iter()
                .map(|m| (m.topic, m.log_time, m.data))
                .collect();
            assert_eq!(got, want, "{}", path.display());
            messages += want.len();
            // The same file without its last byte (no closing magic) is refused.
            let bytes = std::fs::read(&path).unwrap();
            let cut = dir.path().join("cut.mcap");
            std::fs::write(&cut, &bytes[..bytes.len() - 1]).unwrap();
            let e = read_messages(&cut);
            assert!(e.is_err(), "{} cut short was accepted", path.display());
        }
    }
    assert_eq!(files, 171);
    assert_eq!(messages, 847);
}
