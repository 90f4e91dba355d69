//! The deferred pipeline's criteria (issue 26's "done when") read off one run's rows, so that
//! one command on any device says which of them hold there: `make deferred-check` (the
//! selection below on the four real meshes, then this), or `bench --verdict --out-dir DIR`
//! on a run already made. Written to DIR/deferred-verdict.md and printed.
//!
//! What it checks, per scene and from the same run (so the time ratios are taken on one
//! device, in one sitting):
//! 1. deferred walking at K = 16 below SSAA 3 x 3's whole-image RMSE, its interior RMSE lower
//!    on average, at no more than 0.35x forward walking's GPU time;
//! 2. some deferred `--samples auto` walk below SSAA 2 x 2 on every scene in no more than
//!    SSAA 3 x 3's time;
//! 3. deferred Phong at most 1.5x forward Phong's time, with the same interior RMSE; deferred
//!    hybrid with forward hybrid's errors;
//! 4. and issue 40's, on the same four meshes: the deferred auto walk at T = 0.04 up to 16
//!    within 1.5x SSAA 3 x 3's time, deferred walking at K = 16 within 1.5x SSAA 4 x 4's, and
//!    the auto walk's time following its samples (its time over K = 16's at most its mean
//!    samples per pixel over 16, plus 0.3). (Its first criterion, on a shipped 16-light
//!    scene, has no scene yet: docs/benchmarks/deferred.md, "Wavefront passes".)
//!
//! Pixel-for-pixel equality, the twin, the stability bounds and validation are the tests'
//! (tests/tests/deferred.rs, `make test`), not a table's: this says so and checks the rest.
use std::fmt::Write as _;

use crate::Row;

/// The `--only` selection that measures every row the verdict reads.
pub const SELECTION: &str =
    "deferred,ssaa 2x2,ssaa 3x3,ssaa 4x4,aniso walk K=16 extrapolate,phong linear,aniso hybrid K=16";
/// The scenes the criteria are stated on.
pub const SCENES: [&str; 4] = ["teapot", "bunny", "spot", "suzanne"];
/// Deferred walking's time against forward walking's, at most.
const WALK_TIME_RATIO: f64 = 0.35;
/// Deferred Phong's time against forward Phong's, at most.
const PHONG_TIME_RATIO: f64 = 1.5;
/// Errors taken as equal (the 1e-4 for deferred against forward hybrid).
const EQUAL: f64 = 1e-4;
/// Issue 40's time ratios: the auto walk against SSAA 3 x 3, walking K = 16 against SSAA
/// 4 x 4, at most; and the slack of the auto walk's time over its samples' share of K = 16's.
const WAVEFRONT_TIME_RATIO: f64 = 1.5;
const SAMPLES_SLACK: f64 = 0.3;
/// The auto walk the issue names.
const AUTO: &str = "deferred walk auto T=0.04 max 16";

/// One criterion: its statement, whether it holds, and the table that shows it.
pub struct Criterion {
    pub statement: String,
    pub holds: bool,
    pub table: String,
}

/// The criteria on `rows`, or why they cannot be read (a row they need is missing).
pub fn criteria(rows: &[Row]) -> Result<Vec<Criterion>, String> {
    let missing: Vec<&str> = SCENES
        .iter()
        .copied()
        .filter(|s| !rows.iter().any(|r| r.scene == *s))
        .collect();
    if !missing.is_empty() {
        return Err(format!(
            "the run lacks the scene(s) {} that the criteria are stated on (bench --scenes {})",
            missing.join(", "),
            SCENES.join(",")
        ));
    }
    let run = Run { rows };
    let mut out = Vec::new();
    out.extend(walking_criteria(&run)?);
    out.extend(auto_criteria(&run)?);
    out.extend(forward_criteria(&run)?);
    out.extend(time_criteria(&run)?);
    Ok(out)
}

/// A run's rows, found by scene and method.
struct Run<'a> {
    rows: &'a [Row],
}

impl Run<'_> {
    /// The row of `method` on `scene`; a missing one is named with the bench command that
    /// makes it.
    fn find(&self, scene: &str, method: &str) -> Result<&Row, String> {
        self.rows
            .iter()
            .find(|r| r.scene == scene && r.method == method)
            .ok_or_else(|| {
                format!("the run has no row \"{method}\" on {scene} (bench --only \"{SELECTION}\")")
            })
    }

    /// SSAA n x n on `scene`: the lower error of either normal field, where the run has both.
    fn ssaa(&self, scene: &str, n: u32) -> Result<&Row, String> {
        self.rows
            .iter()
            .filter(|r| r.scene == scene && r.family == "ssaa" && r.param == n * n)
            .min_by(|a, b| a.metrics.rmse.total_cmp(&b.metrics.rmse))
            .ok_or_else(|| format!("the run has no SSAA {n}x{n} row on {scene}"))
    }
}

/// Criterion 1: deferred walking at K = 16 (and with visibility samples, where the run has them) against SSAA 3 x 3's error and forward walking's time.
fn walking_criteria(run: &Run) -> Result<Vec<Criterion>, String> {
    let scenes = SCENES;
    let mut out = Vec::new();
    // 1. Deferred walking at K = 16 (and, where the run has it, with visibility samples).
    for method in ["deferred walk K=16", "deferred walk K=16 msaa4"] {
        if method.ends_with("msaa4") && !run.rows.iter().any(|r| r.method == method) {
            continue;
        }
        let mut table = String::from(
            "| scene | RMSE | SSAA 3x3 RMSE | interior | SSAA 3x3 interior | GPU ms | forward walking ms | ratio |\n|---|---|---|---|---|---|---|---|\n",
        );
        let (mut error, mut time) = (true, true);
        let (mut interior, mut interior_ssaa) = (0.0, 0.0);
        for s in &scenes {
            let d = run.find(s, method)?;
            let f = run.find(s, "aniso walk K=16 extrapolate")?;
            let q = run.ssaa(s, 3)?;
            let ratio = d.gpu_ms_median / f.gpu_ms_median;
            error &= d.metrics.rmse < q.metrics.rmse;
            time &= ratio <= WALK_TIME_RATIO;
            interior += d.metrics.interior_rmse / scenes.len() as f64;
            interior_ssaa += q.metrics.interior_rmse / scenes.len() as f64;
            writeln!(
                table,
                "| {s} | {:.5} | {:.5} | {:.5} | {:.5} | {:.1} | {:.1} | {ratio:.2}x |",
                d.metrics.rmse,
                q.metrics.rmse,
                d.metrics.interior_rmse,
                q.metrics.interior_rmse,
                d.gpu_ms_median,
                f.gpu_ms_median
            )
            .unwrap();
        }
        writeln!(
            table,
            "\nMean interior RMSE {interior:.6} against SSAA 3x3's {interior_ssaa:.6}."
        )
        .unwrap();
        out.push(Criterion {
            statement: format!("{method}: lower whole-image RMSE than SSAA 3x3 on each scene"),
            holds: error,
            table,
        });
        out.push(Criterion {
            statement: format!("{method}: lower mean interior RMSE than SSAA 3x3"),
            holds: interior < interior_ssaa,
            table: String::new(),
        });
        out.push(Criterion {
            statement: format!(
                "{method}: at most {WALK_TIME_RATIO}x forward walking's GPU time on each scene"
            ),
            holds: time,
            table: String::new(),
        });
    }

    Ok(out)
}

/// Criterion 2: some deferred `--samples auto` walk below SSAA 2 x 2 in no more than SSAA 3 x 3's time.
fn auto_criteria(run: &Run) -> Result<Vec<Criterion>, String> {
    let scenes = SCENES;
    let mut out = Vec::new();
    // 2. Some deferred --samples auto walk: below SSAA 2 x 2 in no more than SSAA 3 x 3's time.
    let mut autos: Vec<&str> = run
        .rows
        .iter()
        .filter(|r| r.family == "deferred" && r.option.starts_with("walk auto"))
        .map(|r| r.method.as_str())
        .collect();
    autos.sort();
    autos.dedup();
    if autos.is_empty() {
        return Err(format!(
            "the run has no deferred walk auto row (bench --only \"{SELECTION}\")"
        ));
    }
    let mut table = String::from(
        "| method | scene | RMSE | SSAA 2x2 RMSE | GPU ms | SSAA 3x3 ms | ratio | both |\n|---|---|---|---|---|---|---|---|\n",
    );
    let mut passing = Vec::new();
    for method in &autos {
        let mut all = true;
        for s in &scenes {
            let a = run.find(s, method)?;
            let (two, three) = (run.ssaa(s, 2)?, run.ssaa(s, 3)?);
            let ratio = a.gpu_ms_median / three.gpu_ms_median;
            let both = a.metrics.rmse < two.metrics.rmse && ratio <= 1.0;
            all &= both;
            writeln!(
                table,
                "| {method} | {s} | {:.5} | {:.5} | {:.1} | {:.1} | {ratio:.2}x | {} |",
                a.metrics.rmse,
                two.metrics.rmse,
                a.gpu_ms_median,
                three.gpu_ms_median,
                if both { "yes" } else { "no" }
            )
            .unwrap();
        }
        if all {
            passing.push(*method);
        }
    }
    out.push(Criterion {
        statement: match passing.first() {
            Some(m) => format!(
                "a deferred auto walk ({m}) below SSAA 2x2 on each scene in no more than SSAA 3x3's time"
            ),
            None => "a deferred auto walk below SSAA 2x2 on each scene in no more than SSAA 3x3's time".into(),
        },
        holds: !passing.is_empty(),
        table,
    });

    Ok(out)
}

/// Criterion 3: deferred Phong and hybrid against forward.
fn forward_criteria(run: &Run) -> Result<Vec<Criterion>, String> {
    let scenes = SCENES;
    let mut out = Vec::new();
    // 3. Deferred Phong and hybrid against forward.
    let mut table = String::from(
        "| scene | deferred Phong ms | Phong ms | ratio | interior RMSE (deferred / forward) | hybrid K=16 RMSE (deferred / forward) |\n|---|---|---|---|---|---|\n",
    );
    let (mut phong_time, mut phong_equal, mut hybrid_equal) = (true, true, true);
    for s in &scenes {
        let (dp, fp) = (run.find(s, "deferred phong")?, run.find(s, "phong linear")?);
        let (dh, fh) = (
            run.find(s, "deferred hybrid K=16")?,
            run.find(s, "aniso hybrid K=16")?,
        );
        let ratio = dp.gpu_ms_median / fp.gpu_ms_median;
        phong_time &= ratio <= PHONG_TIME_RATIO;
        phong_equal &= (dp.metrics.interior_rmse - fp.metrics.interior_rmse).abs() <= EQUAL;
        hybrid_equal &= (dh.metrics.interior_rmse - fh.metrics.interior_rmse).abs() <= EQUAL
            && (dh.metrics.rmse - fh.metrics.rmse).abs() <= EQUAL;
        writeln!(
            table,
            "| {s} | {:.1} | {:.1} | {ratio:.2}x | {:.5} / {:.5} | {:.5} / {:.5} |",
            dp.gpu_ms_median,
            fp.gpu_ms_median,
            dp.metrics.interior_rmse,
            fp.metrics.interior_rmse,
            dh.metrics.rmse,
            fh.metrics.rmse
        )
        .unwrap();
    }
    out.push(Criterion {
        statement: format!(
            "deferred Phong at most {PHONG_TIME_RATIO}x forward Phong's GPU time on each scene"
        ),
        holds: phong_time,
        table,
    });
    out.push(Criterion {
        statement: format!(
            "deferred Phong's interior RMSE within {EQUAL:e} of forward Phong's (pixels: tests/tests/deferred.rs)"
        ),
        holds: phong_equal,
        table: String::new(),
    });
    out.push(Criterion {
        statement: format!(
            "deferred hybrid K=16's RMSE within {EQUAL:e} of forward hybrid's (pixels: tests/tests/deferred.rs)"
        ),
        holds: hybrid_equal,
        table: String::new(),
    });
    Ok(out)
}

/// Criterion 4 (issue 40): the auto walk and walking at K = 16 against SSAA's time, and the
/// auto walk's time against its samples. Where the run has the other structure's rows
/// (`deferred walk K=16 wavefront`, `... fused`), the table shows them beside the default's.
fn time_criteria(run: &Run) -> Result<Vec<Criterion>, String> {
    let mut table = String::from(
        "| scene | auto ms | SSAA 3x3 ms | ratio | K=16 ms | SSAA 4x4 ms | ratio | auto / K=16 | mean samples / 16 + 0.3 | other structure: auto, K=16 ms |\n|---|---|---|---|---|---|---|---|---|---|\n",
    );
    let (mut auto_fast, mut walk_fast, mut follows) = (true, true, true);
    let other = |scene: &str, method: &str| {
        run.rows
            .iter()
            .find(|r| r.scene == scene && r.method == method)
            .map_or("-".to_string(), |r| format!("{:.1}", r.gpu_ms_median))
    };
    for s in &SCENES {
        let (a, k) = (run.find(s, AUTO)?, run.find(s, "deferred walk K=16")?);
        let (three, four) = (run.ssaa(s, 3)?, run.ssaa(s, 4)?);
        let (ra, rk) = (
            a.gpu_ms_median / three.gpu_ms_median,
            k.gpu_ms_median / four.gpu_ms_median,
        );
        let share = a.gpu_ms_median / k.gpu_ms_median;
        let allowed = a.shading_evaluations_per_covered_pixel / 16.0 + SAMPLES_SLACK;
        auto_fast &= ra <= WAVEFRONT_TIME_RATIO;
        walk_fast &= rk <= WAVEFRONT_TIME_RATIO;
        follows &= share <= allowed;
        writeln!(
            table,
            "| {s} | {:.1} | {:.1} | {ra:.2}x | {:.1} | {:.1} | {rk:.2}x | {share:.2} | {allowed:.2} | {}, {} |",
            a.gpu_ms_median,
            three.gpu_ms_median,
            k.gpu_ms_median,
            four.gpu_ms_median,
            other(s, &format!("{AUTO} fused")),
            other(s, "deferred walk K=16 wavefront"),
        )
        .unwrap();
    }
    Ok(vec![
        Criterion {
            statement: format!(
                "{AUTO}: at most {WAVEFRONT_TIME_RATIO}x SSAA 3x3's GPU time on each scene"
            ),
            holds: auto_fast,
            table,
        },
        Criterion {
            statement: format!(
                "deferred walk K=16: at most {WAVEFRONT_TIME_RATIO}x SSAA 4x4's GPU time on each scene"
            ),
            holds: walk_fast,
            table: String::new(),
        },
        Criterion {
            statement: format!(
                "{AUTO}: its time over K=16's at most its mean samples per pixel / 16 + {SAMPLES_SLACK} on each scene"
            ),
            holds: follows,
            table: String::new(),
        },
    ])
}

/// The verdict as Markdown: the device, each criterion with "holds" or "does not hold" and
/// its table, and what the tests check instead.
pub fn report(rows: &[Row], device: &str, source: &str) -> Result<String, String> {
    let criteria = criteria(rows)?;
    let held = criteria.iter().filter(|c| c.holds).count();
    let mut s = format!(
        "# The deferred pipeline's criteria on {device}\n\nFrom {source}: GPU ms are the run's medians, errors against the bench's truth; every ratio within this one run. {held} of {} hold.\n\n",
        criteria.len()
    );
    for c in &criteria {
        writeln!(
            s,
            "- **{}**: {}",
            if c.holds { "holds" } else { "does not hold" },
            c.statement
        )
        .unwrap();
        if !c.table.is_empty() {
            writeln!(s, "\n{}", c.table).unwrap();
        }
    }
    s.push_str(
        "\nNot read from a table: the twin agrees with the GPU, the stability bounds, deferred hybrid equal to forward hybrid pixel by pixel where the centre is covered, validation 0 (`make test`).\n",
    );
    Ok(s)
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use anisophong::eval::metrics::Metrics;

    pub(crate) fn row(scene: &str, family: &str, option: &str, method: &str, param: u32) -> Row {
        Row {
            scene: scene.into(),
            family: family.into(),
            option: option.into(),
            method: method.into(),
            param,
            truth: "quadratic".into(),
            filter: "box".into(),
            truth_mesh: "loaded".into(),
            width: 8,
            height: 8,
            triangles: 1,
            gpu_ms_median: 1.0,
            gpu_ms_min: 1.0,
            gpu_ms_max: 1.0,
            frames: 1,
            rounds: 1,
            fragment_invocations_per_covered_pixel: 1.0,
            shading_evaluations_per_covered_pixel: 1.0,
            metrics: Metrics::default(),
            flip_mean: 0.0,
            disk_rmse: 0.0,
            disk_interior_rmse: 0.0,
            loaded_rmse: 0.0,
            loaded_interior_rmse: 0.0,
            excess_flicker: None,
            shading_passes_ms: Vec::new(),
        }
    }

    /// A run on the four scenes where every criterion holds but for the two times given:
    /// per method (family, option, label, K, GPU ms, RMSE), the interior RMSE a third of it.
    fn run(deferred_walk_ms: f64, auto_ms: f64) -> Vec<Row> {
        #[rustfmt::skip]
        let methods = [
            ("phong", "linear", "phong linear", 1, 2.0, 0.016),
            ("ssaa", "quadratic", "ssaa 2x2 (quadratic)", 4, 7.0, 0.006),
            ("ssaa", "quadratic", "ssaa 3x3 (quadratic)", 9, 13.0, 0.004),
            ("ssaa", "quadratic", "ssaa 4x4 (quadratic)", 16, 20.0, 0.003),
            ("aniso", "hybrid", "aniso hybrid K=16", 16, 20.0, 0.015),
            ("aniso", "walk extrapolate", "aniso walk K=16 extrapolate", 16, 70.0, 0.014),
            ("deferred", "phong", "deferred phong", 1, 2.5, 0.016),
            ("deferred", "hybrid", "deferred hybrid K=16", 16, 8.0, 0.015),
            ("deferred", "walk", "deferred walk K=16", 16, deferred_walk_ms, 0.002),
            ("deferred", "walk auto", "deferred walk auto T=0.04 max 16", 16, auto_ms, 0.0025),
        ];
        let mut rows = Vec::new();
        for s in SCENES {
            for (family, option, method, param, ms, rmse) in methods {
                let mut r = row(s, family, option, method, param);
                r.gpu_ms_median = ms;
                r.metrics.rmse = rmse;
                r.metrics.interior_rmse = rmse / 3.0;
                // The auto walk's mean samples: 4 (its time may be 12 ms / 24 ms = 0.5 of
                // K = 16's, within 4 / 16 + 0.3 = 0.55).
                r.shading_evaluations_per_covered_pixel =
                    if method.contains("auto") { 4.0 } else { 16.0 };
                rows.push(r);
            }
        }
        rows
    }

    fn holds(criteria: &[Criterion], starting: &str) -> bool {
        criteria
            .iter()
            .find(|c| c.statement.contains(starting))
            .unwrap_or_else(|| panic!("no criterion \"{starting}\""))
            .holds
    }

    /// The criteria of the good run with `edit` applied to its row `method` on `scene`.
    fn edited(scene: &str, method: &str, edit: impl FnOnce(&mut Row)) -> Vec<Criterion> {
        let mut rows = run(24.0, 12.0);
        edit(
            rows.iter_mut()
                .find(|r| r.scene == scene && r.method == method)
                .unwrap(),
        );
        criteria(&rows).unwrap()
    }

    #[test]
    fn each_criterion_holds_where_its_numbers_do_and_fails_where_they_do_not() {
        let good = criteria(&run(24.0, 12.0)).unwrap();
        assert!(good.iter().all(|c| c.holds));
        // 0.35x forward walking (70 ms) is 24.5 ms: 25 ms fails that one criterion.
        let slow = criteria(&run(25.0, 12.0)).unwrap();
        assert!(!holds(&slow, "at most 0.35x"));
        assert_eq!(slow.iter().filter(|c| !c.holds).count(), 1);
        // An auto walk slower than SSAA 3 x 3 (13 ms) on one scene fails the auto criterion.
        let auto = "deferred walk auto T=0.04 max 16";
        let c = edited("spot", auto, |r| r.gpu_ms_median = 14.0);
        assert!(!holds(&c, "auto walk"));
        // Deferred walking worse than SSAA 3 x 3 on one scene.
        let c = edited("bunny", "deferred walk K=16", |r| r.metrics.rmse = 0.005);
        assert!(!holds(&c, "lower whole-image RMSE"));
        assert!(holds(&c, "at most 0.35x"));
        // Issue 40's: the auto walk past 1.5x SSAA 3 x 3 (19.5 ms), walking past 1.5x SSAA
        // 4 x 4 (30 ms), the auto walk's time past its samples' share.
        let c = edited("suzanne", auto, |r| r.gpu_ms_median = 19.6);
        assert!(!holds(&c, "at most 1.5x SSAA 3x3"));
        let c = edited("suzanne", auto, |r| {
            r.shading_evaluations_per_covered_pixel = 3.0
        });
        assert!(!holds(&c, "mean samples per pixel"));
        assert!(holds(&c, "at most 1.5x SSAA 3x3"));
        let k16 = edited("teapot", "deferred walk K=16", |r| r.gpu_ms_median = 31.0);
        assert!(!holds(&k16, "at most 1.5x SSAA 4x4"));
        // Deferred hybrid off forward hybrid by more than 1e-4.
        let c = edited("teapot", "deferred hybrid K=16", |r| {
            r.metrics.rmse = 0.0152
        });
        assert!(!holds(&c, "deferred hybrid"));
    }

    #[test]
    fn a_run_without_a_needed_row_names_it() {
        let rows: Vec<Row> = run(24.0, 12.0)
            .into_iter()
            .filter(|r| !(r.scene == "spot" && r.method == "phong linear"))
            .collect();
        let e = criteria(&rows).err().unwrap();
        assert!(e.contains("\"phong linear\" on spot"), "{e}");
        let e = criteria(&[row("wavy-grazing", "phong", "linear", "phong linear", 1)])
            .err()
            .unwrap();
        assert!(
            e.contains("lacks the scene(s) teapot, bunny, spot, suzanne"),
            "{e}"
        );
    }
}
