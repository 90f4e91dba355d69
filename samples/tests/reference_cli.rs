//! `anisophong reference --spp N`: N samples per pixel for any N from 1 to 65536, recorded in
//! the stats; an N out of range is one sentence and no output.
use std::path::{Path, PathBuf};
use std::process::Command;

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("anisophong-ref-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn reference(spp: &str, out: &Path) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_anisophong"))
        .args([
            "reference",
            "far-sphere",
            "--width",
            "24",
            "--height",
            "24",
            "--spp",
            spp,
        ])
        .arg("--exr")
        .arg(out.join("t.exr"))
        .arg("--stats")
        .arg(out.join("t.json"))
        .output()
        .unwrap()
}

#[test]
fn any_sample_count_renders_and_is_recorded() {
    let mut images = Vec::new();
    for spp in [256u32, 200, 1, 7] {
        let d = dir(&format!("ok{spp}"));
        let r = reference(&spp.to_string(), &d);
        assert!(
            r.status.success(),
            "--spp {spp}: {}",
            String::from_utf8_lossy(&r.stderr)
        );
        let stdout = String::from_utf8_lossy(&r.stdout);
        assert!(stdout.contains(&format!("{spp} spp")), "{stdout}");
        let stats: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(d.join("t.json")).unwrap()).unwrap();
        assert_eq!(stats["samples_per_pixel"], spp, "{stats}");
        assert_eq!(stats["truth"]["spp"], spp, "{stats}");
        let img = anisophong::output::read_exr(&d.join("t.exr")).unwrap();
        assert_eq!((img.width, img.height), (24, 24));
        images.push(img);
        let _ = std::fs::remove_dir_all(&d);
    }
    // 200 and 256 samples estimate the same pixel integrals: close, not equal.
    let (a, b) = (&images[0], &images[1]);
    let diff = a
        .radiance
        .iter()
        .zip(&b.radiance)
        .map(|(p, q)| (0..4).map(|c| (p[c] - q[c]).abs() as f64).sum::<f64>() / 4.0)
        .sum::<f64>()
        / a.radiance.len() as f64;
    println!("mean |256 spp - 200 spp| = {diff:.2e}");
    assert!(diff > 0.0 && diff < 5e-3, "{diff}");
    assert!(
        a.radiance.iter().any(|p| p[3] > 0.0),
        "the sphere is in view"
    );
}

#[test]
fn a_sample_count_out_of_range_is_one_sentence() {
    for spp in ["0", "65537"] {
        let d = dir(&format!("bad{spp}"));
        let r = reference(spp, &d);
        let stderr = String::from_utf8_lossy(&r.stderr);
        let lines: Vec<&str> = stderr.lines().filter(|l| l.starts_with("error")).collect();
        assert!(!r.status.success());
        assert_eq!(lines.len(), 1, "{stderr}");
        assert!(
            lines[0].contains(&format!("--spp {spp}")) && lines[0].contains("65536"),
            "{}",
            lines[0]
        );
        assert_eq!(std::fs::read_dir(&d).unwrap().count(), 0, "output left");
        let _ = std::fs::remove_dir_all(&d);
    }
}
