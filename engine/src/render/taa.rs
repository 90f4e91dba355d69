//! Temporal antialiasing (`--taa`; the resolve is shaders/taa.comp): the peer a game engine
//! ships (Karis 2014, Salvi 2016). Frame i of a sequence is drawn from the camera turned by a
//! sub-pixel Halton (2, 3) offset ([`jitter`], [`jittered`], centred on the cycle's mean); its image is then blended into
//! the history of the frames before it, reprojected by the depth and the camera's motion,
//! clamped into the variance box of the frame's own neighbourhood.
//!
//! The jitter turns the camera (its target moves; the eye stays) so that its centre ray is the
//! unjittered camera's ray through the centre plus the offset: every mode and pipeline, the
//! footprint's rays included, sees one ordinary camera, with no shader of theirs changed. The
//! offset is exact at the image centre; elsewhere a turn shifts the image by 1 / cos^2 of the
//! ray's angle to the axis times as much (up to 1.2 at the shipped scenes' 40 degrees of
//! vertical field, a corner of a 4:3 image), which changes how the samples spread within a
//! pixel, not where the history is looked up: the reprojection uses the unjittered cameras.
//!
//! The history lives in the renderer's own targets (two images each of radiance and of the
//! depth range and frame count, ping-ponged: frame i writes history i % 2 and reads the
//! other): the frames of one [`Renderer::render_frames`](super::Renderer::render_frames) or
//! `render_sequence` call accumulate, the first (the warm-up frame) starting the history, and
//! so do the frames of [`Renderer::record`](super::Renderer::record) (the viewer's), which
//! with TAA draws into targets of the renderer's own and blits the history into the caller's
//! image; its history starts again when the size, the technique or the options change, or at
//! [`Renderer::restart_history`](super::Renderer::restart_history). Where an object moved
//! since the frame before (a scene file's `spin_deg_per_frame`, or the object states of
//! `record_inputs`), the motion pass (render/motion.rs) gives each of its pixels its own
//! motion, and the resolve reprojects them by it: the renderer keeps the transforms of the
//! frame before as it keeps the camera.

use std::sync::Arc;

use ash::vk;
use glam::DMat4;

use super::draw::{
    runs_instances, visible_objects, DrawPipelines, DrawTarget, OwnFrame, RecordStats,
    HISTORY_KEPT,
};
use super::frames::FrameData;
use super::graph::FrameImages;
use super::inputs::FrameInputs;
use super::motion::{MotionPass, MotionTargets};
use super::passes::blit_into_target;
use super::record::record_stats;
use super::targets::{Targets, COLOR_FORMAT, DEPTH_FORMAT};
use super::{GpuScene, Renderer, Technique};
pub use super::interface::TaaPush;
use crate::error::{EngineError, Result};
use crate::options::Taa;
use crate::scene::Camera;
use crate::vk::access::{
    COLOR_WRITE,
    COMPUTE_READ, COMPUTE_WRITE, COMPUTE_WRITTEN, DEPTH_SAMPLED, EARLIER_FRAME,
};
use crate::vk::descriptors::DescriptorSet;
use crate::vk::device::Gpu;
use crate::vk::image::{Image, ImageDesc};
use crate::vk::pipeline::Pipeline;

/// The history's range of view depths over each pixel's 3 x 3 (min, max) and the frames it
/// holds, per pixel.
pub const HISTORY_DEPTH_FORMAT: vk::Format = vk::Format::R32G32B32A32_SFLOAT;

/// The frames after which the jitter repeats (Halton points 1..=16).
pub const JITTER_CYCLE: usize = 16;

/// How far (relative) outside the range of view depths that the previous frame stored
/// around a history tap (its 3 x 3 pixels) the reprojected point's own depth may lie for the
/// tap to be kept: beyond it the tap saw another surface (a disocclusion). The range already
/// spans a surface's slope over the neighbourhood, and a silhouette's two sides; the 2%
/// covers the sub-pixel jitter between the frames (chosen by measurement: BENCHMARKS.md,
/// "Temporal antialiasing").
pub const DEPTH_AGREEMENT: f64 = 0.02;

/// taa.comp's `DILATE_DEPTH`: a pixel reprojects its neighbourhood's nearest depth where its
/// own is more than this many times it (a silhouette, an occlusion contour); checked against the
/// GLSL by tests/tests/interface.rs.
pub const DILATE_DEPTH: f64 = 1.1;

/// The radical inverse of `index` in `base` (the Halton sequence's coordinate), in [0, 1).
pub fn halton(mut index: u32, base: u32) -> f64 {
    let (mut f, mut r) = (1.0, 0.0);
    while index > 0 {
        f /= base as f64;
        r += f * (index % base) as f64;
        index /= base;
    }
    r
}

/// Frame `i`'s sub-pixel offset in pixels, each coordinate in (-0.5, 0.5): Halton (2, 3)
/// point `i % 16 + 1`, less the mean of the cycle's 16 points (0.471, 0.463), so that a cycle
/// averages to the pixel's centre (less one half, the points would put the average of 16
/// frames 0.037 pixels off it in y).
pub fn jitter(i: usize) -> (f64, f64) {
    let point = |k: u32| (halton(k, 2), halton(k, 3));
    let n = JITTER_CYCLE as u32;
    let mean = (1..=n)
        .map(point)
        .fold((0.0, 0.0), |a, p| (a.0 + p.0, a.1 + p.1));
    let (mx, my) = (mean.0 / n as f64, mean.1 / n as f64);
    let (x, y) = point((i % JITTER_CYCLE) as u32 + 1);
    (x - mx, y - my)
}

/// `camera` turned (its target moved, the eye and `up` kept) so that the ray through its
/// image centre is the unjittered camera's ray through the screen point (w / 2 + jx, h / 2 +
/// jy) of a `w` x `h` image (pixels, y down): what the new camera's pixel p sees is what the
/// old one sees at p + (jx, jy) (exactly at the centre; elsewhere, the module's note).
pub fn jittered(camera: &Camera, (jx, jy): (f64, f64), (w, h): (u32, u32)) -> Camera {
    let to_target = camera.target - camera.eye;
    let dist = to_target.length();
    let f = to_target / dist;
    let s = f.cross(camera.up).normalize();
    let u = s.cross(f);
    let (sx, sy) = camera.ray_scale(w, h);
    // A view-space ray through NDC (x, y) is (x sx, -y sy, -1): screen y runs down.
    let d = f + s * (2.0 * jx / w as f64 * sx) - u * (2.0 * jy / h as f64 * sy);
    Camera {
        target: camera.eye + d.normalize() * dist,
        ..camera.clone()
    }
}

/// The camera frame `i` is drawn from: with TAA's jitter, `camera` turned by the frame's
/// offset ([`jitter`], [`jittered`]); otherwise `camera` itself.
pub fn drawn_camera(o: Option<&Taa>, camera: &Camera, i: usize, size: (u32, u32)) -> Camera {
    match o {
        Some(o) if o.jitter => jittered(camera, jitter(i), size),
        _ => camera.clone(),
    }
}

/// World to clip for a `w` x `h` image.
pub fn view_projection(camera: &Camera, (w, h): (u32, u32)) -> DMat4 {
    camera.projection(w, h) * camera.view()
}

impl TaaPush {
    /// The resolve of a frame seen from `camera` (unjittered) after one seen from
    /// `previous` (None: the first frame, which starts the history), `size` pixels, with a
    /// depth target `scale` times as large (SSAA).
    pub fn new(
        o: &Taa,
        (previous, camera): (Option<&Camera>, &Camera),
        size: (u32, u32),
        scale: u32,
    ) -> TaaPush {
        let now = view_projection(camera, size);
        let reproject = match previous {
            Some(p) => view_projection(p, size) * now.inverse(),
            None => DMat4::IDENTITY,
        };
        TaaPush {
            reproject: reproject.as_mat4(),
            alpha: o.alpha as f32,
            near: camera.near as f32,
            far: camera.far as f32,
            depth_agreement: DEPTH_AGREEMENT as f32,
            gamma: o.gamma as f32,
            history_valid: previous.is_some() as u32,
            depth_scale: scale,
            clip: o.clip as u32,
            motion: 0,
            pad: [0; 3],
        }
    }
}

/// The resolve's images: two histories of radiance and view depth at the output's size,
/// ping-ponged, and their sets: `sets[k]` reads this frame's radiance, the depth target and
/// history 1 - k, and writes history k.
pub struct TaaHistory {
    /// Accumulated radiance (RGBA32F; alpha the coverage).
    pub colour: [Image; 2],
    /// The range of view depths around each history pixel, and the frames it holds
    /// ([`HISTORY_DEPTH_FORMAT`]).
    pub depth: [Image; 2],
    /// The resolve's set of each parity.
    pub sets: [DescriptorSet; 2],
    /// The motion pass's images (render/motion.rs), read by both sets.
    pub motion: MotionTargets,
}

impl TaaHistory {
    /// Histories for a `w` x `h` output read from `current` (a storage image) with depth from
    /// `depth` (a sampled depth image).
    pub fn new(
        gpu: &Arc<Gpu>,
        (w, h): (u32, u32),
        current: vk::ImageView,
        depth: vk::ImageView,
    ) -> Result<TaaHistory> {
        let mut cd = ImageDesc::color_target(w, h, super::COLOR_FORMAT);
        cd.usage = vk::ImageUsageFlags::STORAGE | vk::ImageUsageFlags::TRANSFER_SRC;
        let mut dd = ImageDesc::color_target(w, h, HISTORY_DEPTH_FORMAT);
        dd.usage = vk::ImageUsageFlags::STORAGE;
        let colour = [
            Image::new(gpu, "taa history 0", cd)?,
            Image::new(gpu, "taa history 1", cd)?,
        ];
        let depth_history = [
            Image::new(gpu, "taa history depth 0", dd)?,
            Image::new(gpu, "taa history depth 1", dd)?,
        ];
        let motion = MotionTargets::new(gpu, (w, h))?;
        let storage = vk::DescriptorType::STORAGE_IMAGE;
        let general = vk::ImageLayout::GENERAL;
        let set = |k: usize| {
            DescriptorSet::images(
                gpu,
                &[
                    (storage, current, general),
                    (vk::DescriptorType::SAMPLED_IMAGE, depth, DEPTH_SAMPLED.2),
                    (storage, colour[1 - k].view, general),
                    (storage, depth_history[1 - k].view, general),
                    (storage, colour[k].view, general),
                    (storage, depth_history[k].view, general),
                    (storage, motion.image.view, general),
                ],
            )
        };
        let sets = [set(0)?, set(1)?];
        Ok(TaaHistory {
            colour,
            depth: depth_history,
            sets,
            motion,
        })
    }
}

/// One frame's resolve: which history it writes (`index % 2`), its push constants, and
/// where an object moved the motion pass before it (`push.motion` 1).
pub(super) struct TaaFrame<'a> {
    pub pipeline: &'a Pipeline,
    pub history: &'a TaaHistory,
    pub index: usize,
    pub push: TaaPush,
    pub motion: Option<MotionPass<'a>>,
}

/// Record `f`'s resolve over `w` x `h` pixels: the draw's radiance `output` and its depth
/// target (`depth`) read, the history of the frame before read, this frame's written (in
/// GENERAL by the compute writes).
pub(super) fn resolve(
    (gpu, cmd, images): (&Gpu, vk::CommandBuffer, &mut FrameImages),
    f: &TaaFrame,
    (output, depth): (vk::Image, vk::Image),
    (w, h): (u32, u32),
) -> Result<()> {
    super::motion::record((gpu, cmd, &mut *images), f.motion.as_ref(), &f.history.motion)?;
    gpu.begin_label(cmd, "taa resolve");
    let color = vk::ImageAspectFlags::COLOR;
    let (next, prev) = (f.index % 2, 1 - f.index % 2);
    // The previous frame's history (its writes, and its readback copy); the first frame of a
    // sequence reads none (the shader's `valid` is 0), its contents discarded.
    let prev_from = if f.push.history_valid != 0 {
        COMPUTE_WRITTEN
    } else {
        EARLIER_FRAME
    };
    let h_ = f.history;
    for image in [&h_.colour[prev], &h_.depth[prev]] {
        images.enter(image.raw, color, prev_from);
    }
    // The history this frame writes was read by the frame before: wait for that, discard it.
    for image in [&h_.colour[next], &h_.depth[next]] {
        images.enter(image.raw, color, EARLIER_FRAME);
    }
    images.pass(&[
        (output, COMPUTE_READ),
        (depth, DEPTH_SAMPLED),
        (h_.colour[prev].raw, COMPUTE_READ),
        (h_.depth[prev].raw, COMPUTE_READ),
        (h_.colour[next].raw, COMPUTE_WRITE),
        (h_.depth[next].raw, COMPUTE_WRITE),
        (h_.motion.image.raw, COMPUTE_READ),
    ])?;
    f.pipeline.dispatch(
        cmd,
        (&[h_.sets[next].set], &[]),
        f.push.bytes(),
        [w.div_ceil(8), h.div_ceil(8), 1],
    );
    gpu.end_label(cmd);
    Ok(())
}

/// `Renderer::record`'s TAA: the renderer's own targets (as its frame loop's, with the
/// histories), the frames recorded since the history started, and the last frame's camera
/// (unjittered) and options (a change of either size, technique or options starts the history
/// again; so does [`Renderer::restart_history`]).
pub(super) struct RecordTaa {
    pub targets: Targets,
    pub frame: usize,
    pub previous: Option<crate::scene::Camera>,
    /// Every object's transform (object to world) in the last frame: the motion pass's
    /// (render/motion.rs).
    pub transforms: Vec<DMat4>,
    pub options: crate::options::ShadingOptions,
}

impl Renderer {
    /// Start `Renderer::record`'s TAA history again at the next frame (a camera cut, a
    /// teleport): that frame is drawn alone.
    pub fn restart_history(&self) {
        if let Some(r) = self.lock().record_taa.as_mut() {
            (r.frame, r.previous) = (0, None);
            r.transforms.clear();
        }
    }

    /// `record`'s TAA targets for `key` and `options` (made anew, and the history started,
    /// where either changed): the frame index of the history and the last frame's camera.
    fn record_taa_targets(
        &self,
        st: &mut super::State,
        key: super::targets::TargetKey,
        options: &crate::options::ShadingOptions,
    ) -> Result<(usize, Option<Camera>)> {
        if !st
            .record_taa
            .as_ref()
            .is_some_and(|r| r.targets.key == key && r.options == *options)
        {
            // The old targets, which frames in flight may still use, are destroyed by the
            // device when those frames are done (deferred deletion).
            st.record_taa = Some(RecordTaa {
                targets: Targets::new(&self.gpu, key)?,
                frame: 0,
                previous: None,
                transforms: Vec::new(),
                options: options.clone(),
            });
        }
        match &st.record_taa {
            Some(r) => Ok((r.frame, r.previous.clone())),
            None => Err(EngineError::Internal("TAA's targets are missing".into())),
        }
    }

    /// `record` with `--taa`: the frame drawn into the renderer's own targets (as its frame
    /// loop draws them, SSAA, MSAA and deferred included) from the camera turned by this
    /// frame's offset, resolved into the history, and the history blitted into
    /// `target.color_image` (left in COLOR_ATTACHMENT_OPTIMAL). The history is shared by the
    /// frames in flight: the caller submits them in order on the renderer's queue (whose
    /// barriers order one frame's use of it after the last's). The caller's depth attachment
    /// is not written.
    pub(super) fn record_taa(
        &self,
        cmd: vk::CommandBuffer,
        (scene, t, o): (&GpuScene, &Technique, &crate::options::Taa),
        inputs: &FrameInputs,
        target: &DrawTarget,
        data: &mut FrameData,
    ) -> Result<RecordStats> {
        if target.samples != vk::SampleCountFlags::TYPE_1
            || target.resolve.is_some()
            || !(target.clear_color && target.clear_depth)
        {
            return Err(EngineError::option(
                "{taa} draws into images of its own and keeps a history there: give it a \
                 single-sampled target without a resolve, cleared",
            ));
        }
        let (w, h) = (target.extent.width, target.extent.height);
        let key = super::targets::TargetKey {
            width: w,
            height: h,
            scale: t.scale,
            samples: t.samples,
            deferred: t.deferred,
            visibility_samples: t.visibility_samples,
            wavefront: self.wavefront_size(t),
            taa: true,
        };
        let mut guard = self.lock();
        let st = &mut *guard;
        let (i, previous) = self.record_taa_targets(st, key, t.options())?;
        let camera = inputs.camera;
        let drawn = super::taa::drawn_camera(Some(o), camera, i, (w, h));
        let push = super::taa::TaaPush::new(o, (previous.as_ref(), camera), (w, h), t.scale);
        let jittered = FrameInputs {
            camera: &drawn,
            ..*inputs
        };
        let draws = visible_objects(scene, &jittered, (w, h));
        let order: Vec<usize> = draws.iter().map(|d| d.object).collect();
        data.write(scene.scene(), &jittered, (w * t.scale, h * t.scale), &order)?;
        let instanced = t.deferred || runs_instances(scene, &draws);
        let layouts = [data.set.layout, scene.set.layout];
        let formats = (COLOR_FORMAT, DEPTH_FORMAT);
        let (pipeline, instanced) = self.pipelines(
            st,
            t,
            (formats, t.samples),
            layouts,
            scene.shape(),
            instanced,
        )?;
        let samples = self.visibility_samples_pipeline(st, t, formats, layouts, scene.shape())?;
        let pass_layouts = st.record_taa.as_ref().map(|r| r.targets.pass_layouts());
        let (post, resolve_pipeline) = self.pass_pipelines(
            st,
            t,
            pass_layouts.unwrap_or_default(),
            layouts,
            scene.shape(),
        )?;
        let resolve_pipeline = resolve_pipeline
            .ok_or_else(|| EngineError::Internal("TAA's histories are missing".into()))?;
        // The objects' motion since the frame before (none on the history's first frame).
        let cameras = (previous.as_ref(), camera);
        let motion = self.record_motion(st, data, (scene, &draws), inputs, (cameras, (w, h)))?;
        let r = st
            .record_taa
            .as_mut()
            .ok_or_else(|| EngineError::Internal("TAA's targets are missing".into()))?;
        (r.frame, r.previous) = (i + 1, Some(camera.clone()));
        let history = r
            .targets
            .taa
            .as_ref()
            .ok_or_else(|| EngineError::Internal("TAA's histories are missing".into()))?;
        let frame = TaaFrame {
            pipeline: &resolve_pipeline,
            history,
            index: i,
            push: TaaPush {
                motion: motion.is_some() as u32,
                ..push
            },
            motion,
        };
        let own = OwnFrame {
            targets: &r.targets,
            data,
            queries: None,
            pass_timestamps: None,
        };
        let pipelines = DrawPipelines {
            single: &pipeline,
            instanced: instanced.as_deref(),
            every_run: t.deferred,
            samples: samples.as_deref(),
        };
        let gpu: &Gpu = &self.gpu;
        let mut images = FrameImages::new(gpu, cmd);
        let draw_calls = self.record_own(
            (cmd, &mut images),
            &own,
            (scene, &draws),
            t,
            (pipelines, post.as_ref()),
            Some(&frame),
        )?;
        let result = history.colour[i % 2].raw;
        let color = vk::ImageAspectFlags::COLOR;
        images.enter(target.color_image, color, COLOR_WRITE);
        blit_into_target((gpu, cmd, &mut images), result, target)?;
        // Back to GENERAL for the next frame's resolve, which reads it as its history.
        images.leave(result, HISTORY_KEPT)?;
        Ok(record_stats(scene, &draws, draw_calls))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::{DVec3, DVec4, Mat4};

    #[test]
    fn the_jitter_is_halton_2_3_within_half_a_pixel() {
        // Halton (2, 3): (1/2, 1/3), (1/4, 2/3), (3/4, 1/9), ..., each less the cycle's mean.
        let (x0, y0) = jitter(0);
        assert!(((jitter(1).0 - x0) - (0.25 - 0.5)).abs() < 1e-12);
        assert!(((jitter(2).1 - y0) - (1.0 / 9.0 - 1.0 / 3.0)).abs() < 1e-12);
        assert_eq!(jitter(16), jitter(0));
        let points: Vec<_> = (0..JITTER_CYCLE).map(jitter).collect();
        for (i, p) in points.iter().enumerate() {
            assert!(p.0.abs() < 0.5 && p.1.abs() < 0.5, "{p:?}");
            assert!(points[..i].iter().all(|q| q != p), "{i} repeats");
        }
        // A cycle averages to the pixel's centre.
        let mean = points
            .iter()
            .fold((0.0, 0.0), |a, p| (a.0 + p.0, a.1 + p.1));
        assert!(mean.0.abs() < 1e-12 && mean.1.abs() < 1e-12, "{mean:?}");
    }

    #[test]
    fn a_jittered_camera_sees_at_its_centre_what_the_camera_sees_at_the_offset() {
        let c = Camera {
            eye: DVec3::new(0.3, 1.0, 4.0),
            target: DVec3::new(0.0, 0.2, 0.0),
            up: DVec3::Y,
            fov_y_deg: 40.0,
            near: 0.1,
            far: 100.0,
        };
        let size = (320, 240);
        let (jx, jy) = (0.3, -0.4);
        let j = jittered(&c, (jx, jy), size);
        // A point on the jittered camera's axis projects, in the unjittered camera, to the
        // image centre plus the offset.
        let p = j.eye + (j.target - j.eye) * 1.7;
        let clip = view_projection(&c, size) * DVec4::new(p.x, p.y, p.z, 1.0);
        let (px, py) = (
            (clip.x / clip.w * 0.5 + 0.5) * size.0 as f64,
            (clip.y / clip.w * 0.5 + 0.5) * size.1 as f64,
        );
        assert!((px - (160.0 + jx)).abs() < 1e-9, "{px}");
        assert!((py - (120.0 + jy)).abs() < 1e-9, "{py}");
    }

    #[test]
    fn the_reprojection_of_a_still_camera_is_the_identity_and_of_a_turn_maps_points() {
        let c = Camera {
            eye: DVec3::new(0.0, 0.5, 3.0),
            target: DVec3::ZERO,
            up: DVec3::Y,
            fov_y_deg: 40.0,
            near: 0.1,
            far: 50.0,
        };
        let size = (200, 150);
        let o = Taa::default();
        let still = TaaPush::new(&o, (Some(&c), &c), size, 1);
        assert!(still.reproject.abs_diff_eq(Mat4::IDENTITY, 1e-5));
        let turned = c.orbited(2.0);
        let push = TaaPush::new(&o, (Some(&c), &turned), size, 1);
        // A world point seen by the turned camera maps to where the first camera sees it.
        let w = DVec4::new(0.2, 0.1, -0.3, 1.0);
        let now = view_projection(&turned, size) * w;
        let ndc = (now / now.w).as_vec4();
        // The inverse maps NDC to the world point divided by its view depth now (clip w):
        // times that depth, the previous frame's clip coordinates (as taa.comp does).
        let then = push.reproject * ndc * now.w as f32;
        let expect = view_projection(&c, size) * w;
        assert!(((then.x / then.w) as f64 - expect.x / expect.w).abs() < 1e-5);
        assert!(((then.y / then.w) as f64 - expect.y / expect.w).abs() < 1e-5);
        // Its w is the point's view depth in the first frame (what the history stores).
        assert!((then.w as f64 - expect.w).abs() < 1e-4 * expect.w);
    }
}
