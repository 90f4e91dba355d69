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
        Err(EngineError::options("disk full (simulated)"))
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

/// Inputs a library caller can get wrong after the scene's own checks are refused in one
/// sentence before any GPU work: a technique drawing a scene not prepared for it (aniso reads
/// the subdivided mesh, Phong's preparation has none), more lights than the shaders hold
/// (added to a prepared scene in code), and per-frame inputs that do not fit the scene.
#[test]
fn a_scene_not_prepared_for_its_technique_or_past_the_light_limit_is_refused() {
    use anisophong::render::{FrameInputs, ObjectState};
    let h = Harness::new();
    let s = scene(SCENE);
    let (phong, aniso) = (
        ShadingOptions::new(Mode::Phong),
        ShadingOptions::new(Mode::Aniso),
    );
    assert!(aniso.subdivides() && !phong.subdivides());
    let p = prepare(&s, &phong, Some((16, 16))).unwrap();
    let refused = |p: &anisophong::PreparedScene, o: &ShadingOptions| {
        let r = h.renderer().render(p, o, FrameCount(1));
        r.map(|_| ()).unwrap_err().to_string()
    };
    let e = refused(&p, &aniso);
    assert!(
        e.contains("prepared without the subdivision pre-pass"),
        "{e}"
    );
    let e = anisophong::eval::reference::render(&p, &aniso)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("prepared without the subdivision pre-pass"),
        "{e}"
    );
    let mut many = (*p).clone();
    many.lights = vec![p.lights[0]; anisophong::scene::MAX_LIGHTS + 1];
    let e = refused(&many, &phong);
    assert_eq!(
        e,
        "the scene has 17 lights; the shaders hold at most 16 (scene::MAX_LIGHTS)"
    );
    // Per-frame inputs.
    let camera = p.camera.clone();
    let state = ObjectState {
        transform: p.objects[0].transform,
        material: p.objects[0].material,
    };
    let mut inputs = FrameInputs::camera(&camera);
    assert!(inputs.check(&p).is_ok());
    let none: [ObjectState; 0] = [];
    inputs.objects = Some(&none);
    let e = inputs.check(&p).unwrap_err().to_string();
    assert!(e.contains("objects has 0 entries; the scene has"), "{e}");
    let mut flat = vec![state; p.objects.len()];
    flat[0].transform =
        anisophong::glam::DMat4::from_scale(anisophong::glam::DVec3::new(1.0, 0.0, 1.0));
    inputs.objects = Some(&flat);
    let e = inputs.check(&p).unwrap_err().to_string();
    assert_eq!(e, "FrameInputs: objects[0].transform is singular");
    let lights = vec![p.lights[0]; 17];
    let inputs = FrameInputs {
        lights: Some(&lights),
        ..FrameInputs::camera(&camera)
    };
    let e = inputs.check(&p).unwrap_err().to_string();
    assert_eq!(
        e,
        "FrameInputs: lights has 17 entries; the shaders hold at most 16"
    );
    use anisophong::scene::{Falloff, Light, Spot};
    let spot = |inner_cone_deg, outer_cone_deg, direction| {
        let cone = Spot {
            position: anisophong::glam::DVec3::Y,
            direction,
            inner_cone_deg,
            outer_cone_deg,
        };
        Light::spot(cone, anisophong::glam::DVec3::ONE, Falloff::None)
    };
    let sun = Light::directional(anisophong::glam::DVec3::Y, anisophong::glam::DVec3::ONE);
    let lamp = Light::point(
        anisophong::glam::DVec3::Y,
        anisophong::glam::DVec3::ONE,
        Falloff::InverseSquare { range: Some(0.0) },
    );
    for (light, want) in [
        (
            Light {
                falloff: Falloff::InverseSquare { range: None },
                ..sun
            },
            "FrameInputs: lights[0] is directional and has a falloff (only point and spot lights \
             fall off)",
        ),
        (
            lamp,
            "FrameInputs: lights[0].falloff has range 0; it must be positive and finite as f32",
        ),
        (
            spot(30.0, 30.0, anisophong::glam::DVec3::NEG_Y),
            "FrameInputs: lights[0].inner_cone_deg must be at least 0 and below \
             outer_cone_deg (30 degrees), got 30",
        ),
        (
            spot(10.0, 120.0, anisophong::glam::DVec3::NEG_Y),
            "FrameInputs: lights[0].outer_cone_deg must be in (0, 90] degrees, got 120",
        ),
        (
            spot(10.0, 30.0, anisophong::glam::DVec3::ZERO),
            "FrameInputs: lights[0] has a zero direction",
        ),
    ] {
        let lights = [light];
        let inputs = FrameInputs {
            lights: Some(&lights),
            ..FrameInputs::camera(&camera)
        };
        assert_eq!(inputs.check(&p).unwrap_err().to_string(), want);
    }
}
