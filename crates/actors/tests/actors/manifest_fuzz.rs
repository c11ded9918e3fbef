//! The manifest parser and checker never panic: arbitrary bytes, and valid manifests
//! with random edits, either parse or give diagnostics with a position inside the text.

use ambit_runtime::Manifest;
use proptest::prelude::*;

const VALID: &str = include_str!("../../../../manifests/pipeline-demo.toml");

fn check(text: &str) {
    match Manifest::parse("f.toml", text).and_then(|m| m.check(&ambit_actors::registry())) {
        Ok(_) => {}
        Err(d) => {
            assert!(!d.0.is_empty());
            let lines = text.lines().count().max(1) + 1;
            for x in &d.0 {
                assert!(
                    x.line >= 1 && x.line <= lines,
                    "line {} of {lines}: {x}",
                    x.line
                );
                assert!(x.column >= 1);
                assert!(!x.message.is_empty());
            }
        }
    }
}

proptest! {
    #![proptest_config(ambit_testkit::proptest_config(300))]

    #[test]
    fn arbitrary_text_never_panics(s in "\\PC{0,400}") {
        check(&s);
    }

    #[test]
    fn edited_valid_manifests_never_panic(pos in 0usize..VALID.len(), cut in 0usize..40, insert in "[a-z0-9=\\[\\]{}\"., \n-]{0,12}") {
        let mut t = VALID.to_string();
        let p = (0..=pos).rev().find(|&i| t.is_char_boundary(i)).unwrap_or(0);
        let end = (p + cut).min(t.len());
        let end = (end..=t.len()).find(|&i| t.is_char_boundary(i)).unwrap_or(t.len());
        t.replace_range(p..end, &insert);
        check(&t);
    }
}
