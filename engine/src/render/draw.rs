//! The draw pass (the forward path's, and the deferred path's visibility pass) and the
//! renderer's own frames: a caller's attachments ([`DrawTarget`]), the draw itself
//! (`record_draw`: one instanced draw per run of one mesh), the renderer's own frame (the draw,
//! then the path's pass after it: SSAA's downsample in ssaa.rs, the deferred shading pass in
//! deferred.rs, TAA's resolve in taa.rs; timestamps; the readback), every pass's barriers
//! derived by graph.rs. [`Renderer::record`] into a caller's command buffer is in `record.rs`.
use ash::vk;
use glam::DMat4;

use super::deferred::{record_visibility_samples, shading_pass, shading_uses};
use super::frames::{FrameData, Slot};
use super::graph::FrameImages;
use super::inputs::FrameInputs;
use super::pipelines::PostPass;
use super::ssaa::downsample_into;
use super::taa::{resolve, TaaFrame};
use super::targets::{PathTargets, Targets, COLOR_FORMAT, DEPTH_FORMAT};
use super::{interface, GpuScene, Renderer, Technique};
use crate::error::Result;
use crate::scene::Camera;
use crate::vk::access::{COLOR_WRITE, COPY_SRC, DEPTH_WRITE, EARLIER_FRAME};
use crate::vk::commands::{copy_image_to_buffer, host_read_barrier, memory_barrier};
use crate::vk::device::Gpu;
use crate::vk::pipeline::Pipeline;

/// A caller's attachments for [`Renderer::record`]: views of images the caller owns, in
/// COLOR_ATTACHMENT_OPTIMAL and DEPTH_ATTACHMENT_OPTIMAL layouts when the recorded commands
/// run; `resolve` (with more than one sample) receives the average.
#[derive(Clone, Copy, Debug)]
pub struct DrawTarget {
    /// The colour attachment (the multisampled image with MSAA).
    pub color: vk::ImageView,
    /// The image of `color` (SSAA blits its average into it).
    pub color_image: vk::Image,
    /// Its format (part of the pipeline's key).
    pub color_format: vk::Format,
    /// The depth attachment, with as many samples as `color`.
    pub depth: vk::ImageView,
    /// Its format.
    pub depth_format: vk::Format,
    /// The size drawn.
    pub extent: vk::Extent2D,
    /// Rasterisation samples of `color` and `depth`.
    pub samples: vk::SampleCountFlags,
    /// Where an MSAA draw resolves to (single-sampled, COLOR_ATTACHMENT_OPTIMAL).
    pub resolve: Option<vk::ImageView>,
    /// Clear colour to 0 first; `false`: draw over what the attachment holds.
    pub clear_color: bool,
    /// Clear depth to 1 first; `false`: test against what it holds (a caller's depth
    /// pre-pass, earlier passes).
    pub clear_depth: bool,
}

/// What [`Renderer::record`] drew.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct RecordStats {
    /// The scene's objects.
    pub objects: usize,
    /// Of which drawn.
    pub drawn: usize,
    /// Of which culled: wholly outside the view frustum (the bounding sphere, widened by the
    /// footprint's reach of a few pixels).
    pub culled: usize,
    /// Of those drawn, with back faces culled (one-sided materials).
    pub one_sided: usize,
    /// The draw calls recorded: one per run of drawn objects that share a mesh and a cull
    /// mode (an instanced draw; SSAA and MSAA alike), so 2 for any number of instances of
    /// two one-sided meshes.
    pub draw_calls: usize,
}

/// The renderer's own images a frame draws into (its frame loop's, or TAA's in
/// `Renderer::record`), the frame's buffers, and its queries (None: untimed).
pub(super) struct OwnFrame<'a> {
    pub targets: &'a Targets,
    pub data: &'a FrameData,
    pub queries: Option<&'a crate::vk::query::Queries>,
    /// Where the timestamps the wavefront passes wrote after the frame's own are counted.
    pub pass_timestamps: Option<&'a std::cell::Cell<u32>>,
}

/// A history left in GENERAL after a transfer read it, for the next frame's resolve.
pub(super) const HISTORY_KEPT: crate::vk::access::Access = (
    vk::PipelineStageFlags2::from_raw(
        vk::PipelineStageFlags2::COPY.as_raw() | vk::PipelineStageFlags2::BLIT.as_raw(),
    ),
    vk::AccessFlags2::empty(),
    vk::ImageLayout::GENERAL,
);

/// One object's draw in a frame: its index, and whether its back faces are culled.
#[derive(Clone, Copy, Debug)]
pub(super) struct ObjectDraw {
    pub object: usize,
    pub cull_back: bool,
}

/// Every object of `scene`, drawn as its prepared material says (the renderer's own frames:
/// no frustum culling, so that its timings stay those of the whole scene).
pub(super) fn every_object(scene: &GpuScene) -> Vec<ObjectDraw> {
    let objects = &scene.scene().objects;
    objects
        .iter()
        .enumerate()
        .filter(|(object, _)| !scene.hidden[*object])
        .map(|(object, o)| ObjectDraw {
            object,
            cull_back: !o.material.double_sided,
        })
        .collect()
}

/// What frustum culling needs of a frame's camera: its view, its rays' scale and the
/// footprint's reach (the widening of each bounding sphere, per unit depth).
pub(super) struct Frustum<'a> {
    camera: &'a Camera,
    view: DMat4,
    scale: (f64, f64),
    reach: f64,
}

impl<'a> Frustum<'a> {
    pub(super) fn new(camera: &'a Camera, size: (u32, u32)) -> Frustum<'a> {
        let (sx, sy) = camera.ray_scale(size.0, size.1);
        Frustum {
            camera,
            view: camera.view(),
            scale: (sx, sy),
            // The footprint (and the geometry stage's enlarged triangle) reaches a few pixels
            // past a triangle: 4 pixels at the sphere's depth, per unit depth.
            reach: 4.0 * 2.0 * sy / size.1 as f64,
        }
    }

    /// Object `i` of `scene` with `transform` and `material`, drawn unless its bounding
    /// sphere lies wholly outside the frustum (or it is hidden).
    pub(super) fn object(
        &self,
        scene: &GpuScene,
        i: usize,
        (transform, material): (DMat4, crate::scene::Material),
    ) -> Option<ObjectDraw> {
        if scene.hidden[i] {
            return None;
        }
        let (sx, sy) = self.scale;
        let (centre, radius) = scene.bounds[i];
        let c = (self.view * transform).transform_point3(centre);
        let scale = transform
            .x_axis
            .truncate()
            .length()
            .max(transform.y_axis.truncate().length())
            .max(transform.z_axis.truncate().length());
        let depth = -c.z;
        let r = radius * scale + self.reach * depth.max(0.0);
        // The side planes u = +-k depth (u = x with k = sx, u = y with k = sy): the signed
        // distance of the centre beyond one, against the radius.
        let sides = [(c.x, sx), (-c.x, sx), (c.y, sy), (-c.y, sy)];
        let outside = depth + r < self.camera.near
            || depth - r > self.camera.far
            || sides
                .iter()
                .any(|&(u, k)| (u - k * depth) / (1.0 + k * k).sqrt() > r);
        (!outside).then_some(ObjectDraw {
            object: i,
            cull_back: !material.double_sided,
        })
    }
}

/// The objects of `scene` a frame with `inputs` on a `size` target draws: those whose
/// bounding sphere is not wholly outside the view frustum (a live scene's hidden ones left
/// out).
pub(super) fn visible_objects(
    scene: &GpuScene,
    inputs: &FrameInputs,
    size: (u32, u32),
) -> Vec<ObjectDraw> {
    let prepared = scene.scene();
    let frustum = Frustum::new(inputs.camera, size);
    let mut visible: Vec<ObjectDraw> = (0..prepared.objects.len())
        .filter_map(|i| frustum.object(scene, i, inputs.object(prepared, i)))
        .collect();
    // Instances of one mesh drawn one after another, so that the draw's push constants (the
    // mesh's first triangle) are set once per mesh. The order changes only which of two
    // surfaces at exactly equal depth wins (the depth test is LESS).
    sort_draws(scene, &mut visible);
    visible
}

/// The draw order: by mesh (its first triangle), then cull mode.
pub(super) fn sort_draws(scene: &GpuScene, draws: &mut [ObjectDraw]) {
    draws.sort_by_key(|d| (scene.draws[d.object].first_triangle, d.cull_back));
}

impl Renderer {
    /// Record one frame of the renderer's own, drawing `draws` (`every_object`'s, whose
    /// records the slot holds): barriers, the draw (timed), SSAA's downsample or the deferred
    /// shading pass, TAA's resolve, and where `read_back` says the copy into the readback
    /// buffer.
    pub(super) fn record_frame(
        &self,
        slot: &Slot,
        targets: &Targets,
        (scene, draws): (&GpuScene, &[ObjectDraw]),
        t: &Technique,
        (pipelines, post): (DrawPipelines, Option<&PostPass>),
        (taa, read_back): (Option<&TaaFrame>, bool),
    ) -> Result<()> {
        let cmd = slot.commands.cmd;
        slot.commands.begin()?;
        slot.queries.reset(cmd);
        slot.pass_timestamps.set(0);
        let own = OwnFrame {
            targets,
            data: &slot.data,
            queries: Some(&slot.queries),
            pass_timestamps: Some(&slot.pass_timestamps),
        };
        let mut images = FrameImages::new(&self.gpu, cmd);
        let passes = (pipelines, post);
        self.record_own((cmd, &mut images), &own, (scene, draws), t, passes, taa)?;
        if read_back {
            self.record_readback((cmd, &mut images), targets, taa)?;
        }
        slot.queries
            .timestamp(cmd, 3, vk::PipelineStageFlags2::ALL_COMMANDS);
        slot.commands.end()
    }

    /// The body of a frame into the renderer's own targets: the draw (`draws`), SSAA's
    /// downsample or the deferred shading pass, TAA's resolve, each pass's barriers derived
    /// by `images` from what it uses; timed where `queries` are given (timestamps 0 to 2). The
    /// image it leaves is the output, or with TAA the history the frame wrote (in GENERAL).
    /// Returns the draw calls recorded.
    pub(super) fn record_own(
        &self,
        (cmd, images): (vk::CommandBuffer, &mut FrameImages),
        own: &OwnFrame,
        (scene, draws): (&GpuScene, &[ObjectDraw]),
        t: &Technique,
        (pipelines, post): (DrawPipelines, Option<&PostPass>),
        taa: Option<&TaaFrame>,
    ) -> Result<usize> {
        let gpu: &Gpu = &self.gpu;
        let targets = own.targets;
        let timestamp = |i: u32, stage| {
            if let Some(q) = own.queries {
                q.timestamp(cmd, i, stage);
            }
        };
        let key = targets.key;
        let (w, h) = (key.width, key.height);
        let (rw, rh) = (w * key.scale, h * key.scale);
        let multisampled = key.samples != vk::SampleCountFlags::TYPE_1;
        let draw_image = targets.draw_image();
        let (color, depth) = (vk::ImageAspectFlags::COLOR, vk::ImageAspectFlags::DEPTH);
        // The targets are this frame's alone (the frame before has finished with them):
        // whatever it left in them is discarded.
        images.enter(draw_image.raw, color, EARLIER_FRAME);
        images.enter(targets.output.raw, color, EARLIER_FRAME);
        images.enter(targets.depth.raw, depth, EARLIER_FRAME);
        images.pass(&[(draw_image.raw, COLOR_WRITE)])?;
        if multisampled {
            // MSAA's resolve writes the output as an attachment.
            images.pass(&[(targets.output.raw, COLOR_WRITE)])?;
        }
        images.pass(&[(targets.depth.raw, DEPTH_WRITE)])?;
        timestamp(0, vk::PipelineStageFlags2::TOP_OF_PIPE);
        if let Some(q) = own.queries {
            q.begin_stats(cmd);
        }
        gpu.begin_label(cmd, &format!("draw ({})", t.mode()));
        let target = DrawTarget {
            color: draw_image.view,
            color_image: draw_image.raw,
            color_format: COLOR_FORMAT,
            depth: targets.depth.view,
            depth_format: DEPTH_FORMAT,
            extent: vk::Extent2D {
                width: rw,
                height: rh,
            },
            samples: key.samples,
            resolve: multisampled.then_some(targets.output.view),
            clear_color: true,
            clear_depth: true,
        };
        let mut draw_calls = record_draw(gpu, cmd, (scene, draws), t, pipelines, own.data, &target);
        let visibility_samples = match &targets.path {
            PathTargets::Deferred { samples, .. } => samples.as_ref(),
            _ => None,
        };
        if let (Some(x), Some(p)) = (visibility_samples, pipelines.samples) {
            let extent = target.extent;
            let frame = (gpu, cmd, &mut *images);
            draw_calls +=
                record_visibility_samples(frame, (scene, draws), t, p, own.data, (x, extent))?;
        }
        gpu.end_label(cmd);
        if let Some(q) = own.queries {
            q.end_stats(cmd);
        }
        timestamp(1, vk::PipelineStageFlags2::ALL_COMMANDS);
        let out = targets.output.raw;
        match (&targets.path, post) {
            (PathTargets::Ssaa { large, downsample }, Some(PostPass::Downsample(down))) => {
                let frame = (gpu, cmd, &mut *images);
                downsample_into(frame, down, downsample, (large.raw, out), (w, h, key.scale))?;
            }
            (
                PathTargets::Deferred {
                    visibility,
                    shading,
                    wavefront,
                    ..
                },
                Some(pass),
            ) => {
                gpu.begin_label(cmd, "shading pass");
                let samples = visibility_samples.map(|x| x.ids.raw);
                shading_uses(images, (visibility.raw, out), samples)?;
                let sets = [&own.data.set, &scene.set, shading];
                let frame = (gpu, cmd, own.queries);
                let written = shading_pass(frame, pass, sets, t, ((w, h), wavefront.as_ref()))?;
                if let Some(c) = own.pass_timestamps {
                    c.set(written);
                }
                gpu.end_label(cmd);
            }
            _ => {}
        }
        if let Some(f) = taa {
            resolve((gpu, cmd, images), f, (out, targets.depth.raw), (w, h))?;
        }
        timestamp(2, vk::PipelineStageFlags2::ALL_COMMANDS);
        Ok(draw_calls)
    }

    /// Copy the frame's image (the output, or TAA's history; see `record_own`) into the
    /// readback buffer, visible to the host once the frame's fence is waited on.
    fn record_readback(
        &self,
        (cmd, images): (vk::CommandBuffer, &mut FrameImages),
        targets: &Targets,
        taa: Option<&TaaFrame>,
    ) -> Result<()> {
        let gpu = &self.gpu;
        let result = match taa {
            Some(f) => f.history.colour[f.index % 2].raw,
            None => targets.output.raw,
        };
        images.pass(&[(result, COPY_SRC)])?;
        gpu.begin_label(cmd, "readback");
        let extent = vk::Extent2D {
            width: targets.key.width,
            height: targets.key.height,
        };
        // Only the frames read back write the readback buffer (w * h * 16 bytes).
        copy_image_to_buffer(gpu, cmd, result, &targets.readback, extent);
        if taa.is_some() {
            // Back to GENERAL for the next frame's resolve, which reads it as its history.
            images.leave(result, HISTORY_KEPT)?;
        }
        gpu.end_label(cmd);
        // Make the copy visible to the host.
        host_read_barrier(
            gpu,
            cmd,
            vk::PipelineStageFlags2::COPY,
            vk::AccessFlags2::TRANSFER_WRITE,
        );
        Ok(())
    }
}

/// The pipelines a draw pass binds: the technique's, and its instanced variant where some
/// mesh has consecutive draws (None: every draw by itself).
#[derive(Clone, Copy)]
pub(super) struct DrawPipelines<'a> {
    pub single: &'a Pipeline,
    pub instanced: Option<&'a Pipeline>,
    /// Every run instanced, lone draws too (the deferred visibility pass, whose fragments
    /// write the instance's record index).
    pub every_run: bool,
    /// The deferred candidate walk's multisampled visibility pass (`--msaa N`), drawn after
    /// the centres' (record_visibility_samples).
    pub samples: Option<&'a Pipeline>,
}

/// Consecutive draws of one mesh with one cull mode: `count` draws from `start`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Run {
    start: usize,
    count: usize,
}

/// `objects` split into runs of one mesh (its draw range) and one cull mode, each drawn as
/// one instanced draw; with `instancing` false, runs of one.
fn runs(draws: &[super::gpu_scene::Draw], objects: &[ObjectDraw], instancing: bool) -> Vec<Run> {
    let mut runs: Vec<Run> = Vec::new();
    for (k, o) in objects.iter().enumerate() {
        let same = |r: &Run| {
            let first = &objects[r.start];
            first.cull_back == o.cull_back && draws[first.object] == draws[o.object]
        };
        match runs.last_mut() {
            Some(r) if instancing && same(r) => r.count += 1,
            _ => runs.push(Run { start: k, count: 1 }),
        }
    }
    runs
}

/// Whether `objects` has consecutive draws of one mesh (an instanced pipeline is wanted).
pub(super) fn runs_instances(scene: &GpuScene, objects: &[ObjectDraw]) -> bool {
    runs(&scene.draws, objects, true)
        .iter()
        .any(|r| r.count > 1)
}

/// The draw pass: begin rendering (colour and depth cleared or loaded), bind, one indexed draw
/// per run of one mesh (instanced, or a lone draw with its object record at the frame set's
/// dynamic offset) with its push constants, end rendering. Returns the draw calls recorded.
pub(super) fn record_draw(
    gpu: &Gpu,
    cmd: vk::CommandBuffer,
    (scene, objects): (&GpuScene, &[ObjectDraw]),
    t: &Technique,
    pipelines: DrawPipelines,
    data: &FrameData,
    target: &DrawTarget,
) -> usize {
    let load = |clear: bool| {
        if clear {
            vk::AttachmentLoadOp::CLEAR
        } else {
            vk::AttachmentLoadOp::LOAD
        }
    };
    let mut color_att = vk::RenderingAttachmentInfo::default()
        .image_view(target.color)
        .image_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)
        .load_op(load(target.clear_color))
        .store_op(vk::AttachmentStoreOp::STORE)
        .clear_value(vk::ClearValue {
            color: vk::ClearColorValue { float32: [0.0; 4] },
        });
    if let Some(resolve) = target.resolve {
        // The samples are stored as well as resolved: a later pass may load them (another
        // GpuScene drawn over this one, `clear_color` false), and the resolve then averages
        // both passes' samples.
        color_att = color_att
            .resolve_mode(vk::ResolveModeFlags::AVERAGE)
            .resolve_image_view(resolve)
            .resolve_image_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL);
    }
    let color_att = [color_att];
    let depth_att = vk::RenderingAttachmentInfo::default()
        .image_view(target.depth)
        .image_layout(vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL)
        .load_op(load(target.clear_depth))
        // Kept: a later pass may test against it (another GpuScene drawn over this one,
        // `clear_depth` false), or read it.
        .store_op(vk::AttachmentStoreOp::STORE)
        .clear_value(vk::ClearValue {
            depth_stencil: vk::ClearDepthStencilValue {
                depth: 1.0,
                stencil: 0,
            },
        });
    let area = vk::Rect2D {
        offset: vk::Offset2D::default(),
        extent: target.extent,
    };
    let rendering = vk::RenderingInfo::default()
        .render_area(area)
        .layer_count(1)
        .color_attachments(&color_att)
        .depth_attachment(&depth_att);
    if !(target.clear_color && target.clear_depth) {
        after_earlier_pass(gpu, cmd);
    }
    let d = &gpu.device;
    // SAFETY: `cmd` is recording; the pipeline, the set and the scene's buffers outlive the
    // submission (the renderer waits for its frames; `record`'s caller promises it), and the
    // attachments are in the layouts named above.
    unsafe {
        d.cmd_begin_rendering(cmd, &rendering);
        set_viewport(gpu, cmd, area);
        d.cmd_bind_descriptor_sets(
            cmd,
            vk::PipelineBindPoint::GRAPHICS,
            pipelines.single.layout,
            1,
            &[scene.set.set],
            &[],
        );
        // The storage stage draws the stream whose vertices carry their triangle's index.
        let (vertices, indices, draws) = if t.pulls_triangle_index() {
            (
                &scene.storage_vertices,
                &scene.storage_indices,
                &scene.storage_draws,
            )
        } else {
            (&scene.vertices, &scene.indices, &scene.draws)
        };
        d.cmd_bind_vertex_buffers(cmd, 0, &[vertices.raw], &[0]);
        // A textured scene's interpolated pipelines read the UVs beside the vertices (the
        // same vertex offsets: one UV per vertex of `scene.vertices`).
        if let Some(uvs) = &scene.textures.vertex_uvs {
            if t.reads_vertex_uvs(true) {
                d.cmd_bind_vertex_buffers(cmd, 1, &[uvs.raw], &[0]);
            }
        }
        d.cmd_bind_index_buffer(cmd, indices.raw, 0, vk::IndexType::UINT32);
        // A front face winds counter-clockwise seen from outside, in view space (y up); the
        // projection's y flip meets Vulkan's framebuffer y, which points down, so it is
        // counter-clockwise there too (tests/tests/retained.rs checks a closed sphere).
        d.cmd_set_front_face(cmd, vk::FrontFace::COUNTER_CLOCKWISE);
        let calls = draw_runs(gpu, cmd, (draws, objects), t, pipelines, data);
        d.cmd_end_rendering(cmd);
        calls
    }
}

/// The viewport and scissor of a draw over `area` (depth 0 to 1), on `cmd`, recording.
pub(super) fn set_viewport(gpu: &Gpu, cmd: vk::CommandBuffer, area: vk::Rect2D) {
    let viewport = vk::Viewport {
        x: area.offset.x as f32,
        y: area.offset.y as f32,
        width: area.extent.width as f32,
        height: area.extent.height as f32,
        min_depth: 0.0,
        max_depth: 1.0,
    };
    // SAFETY: `cmd` is recording (the caller's); dynamic state needs nothing else.
    unsafe {
        gpu.device.cmd_set_viewport(cmd, 0, &[viewport]);
        gpu.device.cmd_set_scissor(cmd, 0, &[area]);
    }
}

/// Drawing over an earlier pass (the caller's, or another GpuScene's record): its attachment
/// writes made visible to this pass's loads, depth tests and writes.
fn after_earlier_pass(gpu: &Gpu, cmd: vk::CommandBuffer) {
    // Drawing over an earlier pass (the caller's, or another GpuScene's record): its
    // attachment writes made visible to this pass's loads, depth tests and writes.
    let attachments = (
        vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT
            | vk::PipelineStageFlags2::EARLY_FRAGMENT_TESTS
            | vk::PipelineStageFlags2::LATE_FRAGMENT_TESTS,
        vk::AccessFlags2::COLOR_ATTACHMENT_WRITE | vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_WRITE,
    );
    let loads = (
        attachments.0,
        attachments.1
            | vk::AccessFlags2::COLOR_ATTACHMENT_READ
            | vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_READ,
    );
    memory_barrier(gpu, cmd, attachments, loads);
}

/// The draws of `objects` (the scene's `draws`, by object) inside the draw pass: one indexed
/// draw per run of one mesh (instanced where `pipelines` has the variant), each with its cull
/// mode, push constants and object record. Returns the draw calls recorded.
fn draw_runs(
    gpu: &Gpu,
    cmd: vk::CommandBuffer,
    (draws, objects): (&[super::gpu_scene::Draw], &[ObjectDraw]),
    t: &Technique,
    pipelines: DrawPipelines,
    data: &FrameData,
) -> usize {
    let d = &gpu.device;
    // Consecutive draws of one mesh with one cull mode are one instanced draw (their
    // records are consecutive: the frame writes them in draw order), a lone draw binds
    // its record by dynamic offset. The cull mode and the push constants (whose per-draw
    // part is the mesh's first triangle; `object` is read by no shader) are set only when
    // they change: the calls per draw are what recording many objects costs.
    let mut state: Option<(bool, u32)> = None;
    let mut bound: Option<vk::Pipeline> = None;
    let runs = runs(draws, objects, pipelines.instanced.is_some());
    // SAFETY: `cmd` is recording inside the draw pass `record_draw` began, with the scene's
    // buffers and the frame set bound; the pipelines, the sets and the buffers outlive the
    // submission (the renderer waits for its frames; `record`'s caller promises it).
    unsafe {
        for &run in &runs {
            let draw = &draws[objects[run.start].object];
            let cull_back = objects[run.start].cull_back;
            let instanced = pipelines
                .instanced
                .filter(|_| run.count > 1 || pipelines.every_run);
            let p = instanced.unwrap_or(pipelines.single);
            if bound != Some(p.raw) {
                d.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::GRAPHICS, p.raw);
                bound = Some(p.raw);
                // Both pipelines' layouts are made from the same set layouts and push range,
                // so bound sets and pushed constants stay valid; pushed again to be plain.
                state = None;
            }
            if !state.is_some_and(|(cull, _)| cull == cull_back) {
                d.cmd_set_cull_mode(
                    cmd,
                    if cull_back {
                        vk::CullModeFlags::BACK
                    } else {
                        vk::CullModeFlags::NONE
                    },
                );
            }
            if !state.is_some_and(|(_, first)| first == draw.first_triangle) {
                let push = interface::PushConstants {
                    object: run.start as u32,
                    first_triangle: draw.first_triangle,
                    ..t.push
                };
                d.cmd_push_constants(
                    cmd,
                    p.layout,
                    vk::ShaderStageFlags::ALL_GRAPHICS,
                    0,
                    push.bytes(),
                );
            }
            state = Some((cull_back, draw.first_triangle));
            // An instanced draw's instances read records run.start.. by gl_InstanceIndex
            // (first_instance = run.start); a lone draw's record is bound at its offset.
            let (offset, first_instance) = match instanced {
                Some(_) => (0, run.start as u32),
                None => (run.start as u32 * data.object_stride, 0),
            };
            d.cmd_bind_descriptor_sets(
                cmd,
                vk::PipelineBindPoint::GRAPHICS,
                p.layout,
                0,
                &[data.set.set],
                &[offset],
            );
            d.cmd_draw_indexed(
                cmd,
                draw.index_count,
                run.count as u32,
                draw.first_index,
                draw.vertex_offset,
                first_instance,
            );
        }
    }
    runs.len()
}
