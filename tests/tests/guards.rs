//! Every clamp and guard in the shaders has a check that holds with it and fails without it
//! (tests/guards.rs): the shaders are compiled with and without `NO_GUARD_<NAME>`.
use anisophong_tests::guards::{guards_in_shaders, run_without, GUARDS};
use anisophong_tests::Harness;

#[test]
fn every_shader_guard_has_checks() {
    let mut registered: Vec<String> = GUARDS.iter().map(|g| g.name.to_string()).collect();
    registered.sort();
    assert_eq!(
        guards_in_shaders(),
        registered,
        "the NO_GUARD_ names in shaders/ and the guards of tests/guards.rs differ"
    );
    assert!(GUARDS.iter().all(|g| !g.checks.is_empty()));
}

#[test]
fn every_guard_holds_and_is_needed() {
    let h = Harness::new();
    let r = h.renderer();
    let mut failures = Vec::new();
    for g in GUARDS {
        for c in g.checks {
            let with = run_without(r, &[], c);
            let without = run_without(r, &[g.name], c);
            println!(
                "{:<18} {:<55}\n    with:    {} {}\n    without: {} {}",
                g.name, c.what, with.holds, with.detail, without.holds, without.detail
            );
            if !with.holds {
                failures.push(format!(
                    "{} / {}: fails with the guard: {}",
                    g.name, c.what, with.detail
                ));
            }
            if without.holds {
                failures.push(format!(
                    "{} / {}: still holds without the guard: {}",
                    g.name, c.what, without.detail
                ));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
