//! A render that fails midway (an injected allocation failure) returns an error, frees every
//! Vulkan object and allocation it made (validation on at teardown reports nothing), and
//! leaves no output file; oversized requests fail before any GPU work.
use anisophong::output::write_atomic;
use anisophong::vk::fault::inject_allocation_failure;
use anisophong::{prepare, EngineError, FrameCount, Mode, Renderer, ShadingOptions};
use anisophong_tests::{scene, Harness};

const SCENE: &str = include_str!("../scenes/failure.toml");

#[test]
fn injected_allocation_failures_leak_nothing() {
    let h = Harness::new();
    let s = scene(SCENE);
    let gpu = h.renderer().gpu().clone();
    for (mode, name) in [
        (Mode::Phong, "vertices"),
        (Mode::Phong, "objects"),
        (Mode::Aniso, "radiance output"),
        (Mode::Phong, "depth target"),
        (Mode::Ssaa, "supersampled target"),
        (Mode::SampleShading, "multisampled target"),
        (Mode::Phong, "counters"),
        (Mode::Aniso, "readback"),
    ] {
        let o = ShadingOptions::new(mode);
        let p = prepare(&s, &o, Some((32, 32))).unwrap();
        let before = gpu.live_allocations();
        // A fresh renderer, so that the allocation is really made (a renderer keeps its
        // targets and per-frame buffers between renders).
        let renderer = Renderer::new(gpu.clone());
        inject_allocation_failure(Some(name));
        let r = renderer.render(&p, &o, FrameCount(1));
        inject_allocation_failure(None);
        match r {
            Err(EngineError::Allocation { name: n, .. }) => assert_eq!(n, name),
            Err(e) => panic!("{mode} {name}: unexpected error {e}"),
            Ok(_) => panic!("{mode} {name}: the injected failure did not fail the render"),
        }
        // The renderer still works afterwards; dropped, it leaves nothing behind.
        renderer.render(&p, &o, FrameCount(1)).unwrap();
        drop(renderer);
        assert_eq!(
            gpu.live_allocations(),
            before,
            "{mode} {name}: allocations leaked"
        );
    }
    drop(gpu);
    // Harness::drop destroys the device with validation on and asserts zero messages: a
    // leaked Vulkan object would be reported there.
}

#[test]
fn a_failed_write_leaves_no_file() {
    let dir = std::env::temp_dir().join(format!("anisophong-atomic-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let target = dir.join("image.png");
    let r = write_atomic(&target, |tmp| {
        std::fs::write(tmp, b"half an image").unwrap();
        Err(EngineError::Options("disk full (simulated)".into()))
    });
    assert!(r.is_err());
    assert_eq!(
        std::fs::read_dir(&dir).unwrap().count(),
        0,
        "a partial or temporary file was left"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn oversized_requests_fail_before_gpu_work() {
    let h = Harness::new();
    let s = scene(SCENE);
    let gpu = h.renderer().gpu().clone();
    let max = gpu.properties.limits.max_image_dimension2_d;
    // An image side over the device limit, reached through supersampling.
    let mut o = ShadingOptions::new(Mode::Ssaa);
    o.samples = 8;
    let side = (max / 8 + 1).min(anisophong::scene::MAX_IMAGE_SIDE);
    let p = prepare(&s, &o, Some((side, 8))).unwrap();
    let before = gpu.live_allocations();
    let e = h
        .renderer()
        .render(&p, &o, FrameCount(1))
        .unwrap_err()
        .to_string();
    assert!(e.contains("exceeds the device limit"), "{e}");
    assert_eq!(gpu.live_allocations(), before);
    // K over 64, before anything.
    let mut a = ShadingOptions::new(Mode::Aniso);
    a.samples = 65;
    assert!(prepare(&s, &a, Some((8, 8)))
        .unwrap_err()
        .to_string()
        .contains("1 to 64"));
    // A mesh over the memory budget: the check itself, with a small heap.
    let e = anisophong::render::check_memory(5 << 30, 4 << 30, "a 4 GiB device")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("a 4 GiB device") && e.contains("5120 MiB"),
        "{e}"
    );
    assert!(anisophong::render::check_memory(4 << 30, 4 << 30, "x").is_ok());
    drop(gpu);
}
