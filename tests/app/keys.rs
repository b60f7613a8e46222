//! `intertrack keys`: the reference of every scenario key.

use crate::common::cli::intertrack;

/// The command prints a line for every known key (and a header), exit 0.
#[test]
fn keys_lists_every_known_key() {
    let o = intertrack(&["keys"]);
    assert_eq!(o.status.code(), Some(0));
    let text = String::from_utf8(o.stdout).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let keys = intertrack::scenario::known_keys();
    assert_eq!(lines.len(), keys.len() + 1, "{text}");
    assert!(lines[0].starts_with("key "), "{}", lines[0]);
    for (line, key) in lines[1..].iter().zip(keys) {
        assert_eq!(line.split_whitespace().next(), Some(*key), "{line}");
    }
    for (alias, _) in intertrack::scenario::ALIASES {
        assert!(
            lines
                .iter()
                .any(|l| l.split_whitespace().nth(1) == Some(alias)),
            "{alias}"
        );
    }
}

/// docs/keys.md is the output of `intertrack keys --markdown`, so the
/// reference never drifts from the table.
#[test]
fn keys_markdown_equals_docs_keys_md() {
    let o = intertrack(&["keys", "--markdown"]);
    assert_eq!(o.status.code(), Some(0));
    let text = String::from_utf8(o.stdout).unwrap();
    let committed = include_str!("../../docs/keys.md");
    assert_eq!(
        text, committed,
        "docs/keys.md is stale: run `intertrack keys --markdown > docs/keys.md`"
    );
    for key in intertrack::scenario::known_keys() {
        assert!(committed.contains(&format!("| `{key}` |")), "{key}");
    }
}
