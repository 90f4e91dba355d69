//! Live objects (issue 42, item 2; render/live.rs): a live scene's objects added, removed,
//! moved, re-materialled and hidden between frames draw the image a fresh upload of the same
//! objects draws, bit for bit; a frame writes only the records of what changed since that
//! frame in flight last recorded (none where nothing changed); instances of one mesh stay one
//! instanced draw; a bad change is refused in one sentence and changes nothing. Validation on.
use std::sync::Arc;

use anisophong::ash::vk;
use anisophong::glam::{DMat4, DVec3};
use anisophong::render::offscreen::read_pixels;
use anisophong::render::{
    FramePlan, LiveFrame, LiveScene, OffscreenTarget, RecordStats, Technique,
};
use anisophong::scene::Material;
use anisophong::vk::buffer::Buffer;
use anisophong::vk::commands::Commands;
use anisophong::{prepare, Camera, FrameCount, Mode, Renderer, ShadingOptions};
use anisophong_tests::{load_shipped, Harness};

const SIZE: (u32, u32) = (96, 72);

/// One recorded frame of `live` into a fresh offscreen target, submitted and waited for: its
/// image and stats.
fn frame(
    r: &Renderer,
    live: &mut LiveScene,
    t: &Technique,
    camera: &Camera,
    f: &mut LiveFrame,
) -> (Vec<[f32; 4]>, RecordStats) {
    let gpu = r.gpu().clone();
    let images = OffscreenTarget::new(&gpu, t, SIZE).unwrap();
    let readback = Buffer::new(
        &gpu,
        "live readback",
        (SIZE.0 * SIZE.1 * 16) as u64,
        vk::BufferUsageFlags::TRANSFER_DST,
        anisophong::gpu_allocator::MemoryLocation::GpuToCpu,
    )
    .unwrap();
    let commands = Commands::new(&gpu, "live commands").unwrap();
    commands.begin().unwrap();
    images.begin(commands.cmd);
    let target = images.draw_target();
    // SAFETY: the commands and images are this device's; submitted and waited for below.
    let stats = unsafe { r.record_live(commands.cmd, live, t, camera, &target, f) }
        .unwrap_or_else(|e| panic!("{e}"));
    images.copy_to(commands.cmd, &readback);
    commands.end().unwrap();
    commands.submit_and_wait().unwrap();
    (read_pixels(&readback).unwrap(), stats)
}

/// The live scene's drawn objects rendered by a fresh upload of their snapshot.
fn fresh(r: &Renderer, live: &LiveScene, o: &ShadingOptions, camera: &Camera) -> Vec<[f32; 4]> {
    let p = live.snapshot(camera);
    let (f, _) = r
        .render(&p, o, FrameCount(1))
        .unwrap_or_else(|e| panic!("{e}"));
    f.radiance
}

fn moved(x: f64, z: f64) -> DMat4 {
    DMat4::from_translation(DVec3::new(x, 0.0, z)) * DMat4::from_scale(DVec3::splat(0.5))
}

#[test]
fn live_changes_draw_what_a_fresh_upload_draws_and_write_only_what_changed() {
    let h = Harness::new();
    let r = h.renderer();
    let scene = load_shipped("teapot");
    for o in [
        ShadingOptions::new(Mode::Phong),
        ShadingOptions::new(Mode::Aniso),
    ] {
        let label = o.summary();
        let prepared = Arc::new(prepare(&scene, &o, Some(SIZE)).unwrap());
        let mut live = LiveScene::new(r.upload(&prepared).unwrap());
        let t = Technique::new(&o).unwrap();
        let camera = prepared.camera.clone();
        let teapot = live.handles()[0];
        // Two frames in flight, each with its own buffers.
        let mut frames = [live.frame(r).unwrap(), live.frame(r).unwrap()];
        // Add three teapots (one mesh: one upload, instanced), move one, re-material one.
        let added: Vec<_> = (0..3)
            .map(|k| {
                let m = Material::grey(0.5, 0.3, 20.0 + k as f64);
                live.add(teapot, moved(k as f64 - 1.0, -1.5), m).unwrap()
            })
            .collect();
        let (img, stats) = frame(r, &mut live, &t, &camera, &mut frames[0]);
        assert_eq!(img, fresh(r, &live, &o, &camera), "{label}: added");
        assert_eq!((stats.objects, stats.drawn), (4, 4), "{label}");
        assert_eq!(
            frames[0].records_written(),
            4,
            "{label}: a first frame writes all"
        );
        // Instances of the teapot's mesh with one cull mode are one draw (two runs at most:
        // the added objects' material may differ in sidedness from the teapot's).
        assert!(
            stats.draw_calls <= 2,
            "{label}: {} draw calls",
            stats.draw_calls
        );
        let (_, _) = frame(r, &mut live, &t, &camera, &mut frames[1]);
        assert_eq!(frames[1].records_written(), 4, "{label}");
        // Nothing changed: no record written, the same image.
        let (again, _) = frame(r, &mut live, &t, &camera, &mut frames[0]);
        assert_eq!(frames[0].records_written(), 0, "{label}: unchanged");
        assert_eq!(again, img, "{label}");
        // One object moved: that frame writes its record alone, and so does the other frame
        // in flight when it next records.
        live.set_transform(added[1], moved(0.2, -1.2)).unwrap();
        let (img, _) = frame(r, &mut live, &t, &camera, &mut frames[1]);
        assert_eq!(frames[1].records_written(), 1, "{label}: one moved");
        assert_eq!(img, fresh(r, &live, &o, &camera), "{label}: moved");
        let (_, _) = frame(r, &mut live, &t, &camera, &mut frames[0]);
        assert_eq!(frames[0].records_written(), 1, "{label}: the other frame");
        // Moved out of the view: culled (the draws change, every record written), and back.
        live.set_transform(added[1], moved(100.0, -1.2)).unwrap();
        let (img, stats) = frame(r, &mut live, &t, &camera, &mut frames[1]);
        assert_eq!((stats.drawn, stats.culled), (3, 1), "{label}: moved out");
        assert_eq!(frames[1].records_written(), 3, "{label}");
        assert_eq!(img, fresh(r, &live, &o, &camera), "{label}: moved out");
        live.set_transform(added[1], moved(0.2, -1.2)).unwrap();
        let (_, stats) = frame(r, &mut live, &t, &camera, &mut frames[0]);
        assert_eq!(stats.drawn, 4, "{label}: moved back");
        // The other frame in flight last wrote the order without it: all of it again.
        let (_, _) = frame(r, &mut live, &t, &camera, &mut frames[1]);
        assert_eq!(
            frames[1].records_written(),
            4,
            "{label}: its order changed back"
        );
        live.set_material(added[2], Material::grey(0.2, 0.8, 60.0))
            .unwrap();
        let (img, _) = frame(r, &mut live, &t, &camera, &mut frames[1]);
        assert_eq!(
            frames[1].records_written(),
            1,
            "{label}: one re-materialled"
        );
        assert_eq!(img, fresh(r, &live, &o, &camera), "{label}: material");
        // Hidden, removed: not drawn, the draw order changed (every record written).
        live.set_visible(added[0], false).unwrap();
        live.remove(added[2]).unwrap();
        let (img, stats) = frame(r, &mut live, &t, &camera, &mut frames[0]);
        assert_eq!(
            (stats.objects, stats.drawn),
            (2, 2),
            "{label}: hidden and removed"
        );
        assert_eq!(frames[0].records_written(), 2, "{label}");
        assert_eq!(
            img,
            fresh(r, &live, &o, &camera),
            "{label}: hidden and removed"
        );
        // The renderer's own frames of the live scene draw the same.
        let (own, _) = r
            .render_frames(live.gpu_scene(), &t, &FramePlan::still(1))
            .unwrap();
        assert_eq!(
            own.radiance, img,
            "{label}: render_frames of the live scene"
        );
        // A removed object's handle is refused; its row serves the next add.
        let e = live
            .set_transform(added[2], DMat4::IDENTITY)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("names no object") && e.contains("removed"),
            "{e}"
        );
        let again = live
            .add(teapot, moved(1.0, -1.0), Material::grey(0.5, 0.3, 20.0))
            .unwrap();
        assert_eq!(again.index(), added[2].index());
        assert_ne!(again, added[2]);
        live.set_visible(added[0], true).unwrap();
        // Both frames in flight catch up on the add and the visibility (every record), then
        // new lights: the frame block, no record.
        let _ = frame(r, &mut live, &t, &camera, &mut frames[0]);
        let _ = frame(r, &mut live, &t, &camera, &mut frames[1]);
        let lights = [anisophong::scene::Light::directional(
            DVec3::new(-0.4, 1.0, 0.3).normalize(),
            DVec3::new(0.9, 0.8, 0.7),
        )];
        live.set_lights(&lights).unwrap();
        let (img, _) = frame(r, &mut live, &t, &camera, &mut frames[0]);
        assert_eq!(frames[0].records_written(), 0, "{label}: lights alone");
        assert_eq!(img, fresh(r, &live, &o, &camera), "{label}: lights");
        let e = live.set_lights(&[lights[0]; 17]).unwrap_err().to_string();
        assert!(e.contains("LiveScene") && e.contains("at most 16"), "{e}");
        // The camera moved: every record.
        let turned = camera.orbited(10.0);
        let (img, stats) = frame(r, &mut live, &t, &turned, &mut frames[1]);
        assert_eq!(
            frames[1].records_written(),
            stats.drawn,
            "{label}: the camera moved"
        );
        assert_eq!(img, fresh(r, &live, &o, &turned), "{label}: turned");
    }
}

#[test]
fn a_bad_live_change_is_one_sentence_and_changes_nothing() {
    let h = Harness::new();
    let r = h.renderer();
    let o = ShadingOptions::new(Mode::Phong);
    let prepared = Arc::new(prepare(&load_shipped("teapot"), &o, Some(SIZE)).unwrap());
    let mut live = LiveScene::new(r.upload(&prepared).unwrap());
    let teapot = live.handles()[0];
    let before = live.state(teapot).unwrap().transform;
    let version = live.version();
    let singular = DMat4::from_scale(DVec3::new(1.0, 0.0, 1.0));
    let e = live
        .set_transform(teapot, singular)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("LiveScene") && e.contains("transform is singular"),
        "{e}"
    );
    let huge = DMat4::from_translation(DVec3::splat(1e300));
    let e = live
        .add(teapot, huge, Material::grey(0.5, 0.3, 20.0))
        .unwrap_err()
        .to_string();
    assert!(e.contains("beyond f32"), "{e}");
    let e = live
        .set_material(teapot, Material::grey(-0.5, 0.3, 20.0))
        .unwrap_err()
        .to_string();
    assert!(e.contains("negative"), "{e}");
    assert_eq!(live.state(teapot).unwrap().transform, before);
    assert_eq!((live.version(), live.len()), (version, 1));
}

/// A frame in flight made for one live scene and recording another is written whole: two
/// scenes at the same version and draw order do not share records.
#[test]
fn a_live_frame_recording_another_scene_is_rewritten() {
    let h = Harness::new();
    let r = h.renderer();
    let o = ShadingOptions::new(Mode::Phong);
    let prepared = Arc::new(prepare(&load_shipped("teapot"), &o, Some(SIZE)).unwrap());
    let t = Technique::new(&o).unwrap();
    let camera = prepared.camera.clone();
    let mut a = LiveScene::new(r.upload(&prepared).unwrap());
    let mut b = LiveScene::new(r.upload(&prepared).unwrap());
    let m = Material::grey(0.5, 0.3, 20.0);
    let first = a.handles()[0];
    a.add(first, moved(-1.0, -1.5), m).unwrap();
    b.add(first, moved(1.0, -1.5), m).unwrap();
    assert_eq!(a.version(), b.version());
    let mut f = a.frame(r).unwrap();
    let _ = frame(r, &mut a, &t, &camera, &mut f);
    let (img, _) = frame(r, &mut b, &t, &camera, &mut f);
    assert_eq!(f.records_written(), 2);
    assert_eq!(img, fresh(r, &b, &o, &camera));
}
