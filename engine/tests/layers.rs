//! The layers import downwards only (issue 39, item 5; docs/architecture.md): `vk/` knows
//! nothing of the renderer, the method, the scene or the evaluation, and `render/` nothing of
//! the evaluation (the CPU twin and the truth read the renderer's types, not the other way).
use std::path::Path;

/// Every `.rs` file under `dir`, with its text.
fn sources(dir: &Path) -> Vec<(String, String)> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            out.extend(sources(&p));
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push((
                p.display().to_string(),
                std::fs::read_to_string(&p).unwrap(),
            ));
        }
    }
    out
}

#[test]
fn layers_import_downwards_only() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    for (dir, above) in [
        ("vk", &["render", "eval", "method", "scene", "options"][..]),
        ("render", &["eval"][..]),
    ] {
        let files = sources(&src.join(dir));
        assert!(!files.is_empty());
        for (file, text) in files {
            for layer in above {
                for needle in [format!("crate::{layer}"), format!("super::super::{layer}")] {
                    assert!(
                        !text.contains(&needle),
                        "{file} imports {needle}: {dir}/ must know nothing of {layer}"
                    );
                }
            }
        }
    }
}
