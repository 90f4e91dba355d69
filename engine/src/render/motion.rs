//! TAA's motion vectors (issue 42, item 3): where an object's transform changed since the
//! frame before, the frame's objects are drawn once more (shaders/motion.vert, motion.frag)
//! from the unjittered camera into a motion image of the output's size, which holds per pixel
//! where the surface its centre sees was the frame before; taa.comp reprojects the pixels of
//! a moved object by it, and every other pixel by the camera's motion. A frame where
//! nothing but the camera moved draws no motion pass (the resolve's push constant `motion` is
//! 0), so such a sequence renders as it did without one.
//!
//! The previous transforms are the renderer's to keep, as the previous camera is: the frames
//! of one `render_frames` call take each object's transform of the frame before from the
//! scene (`spin_deg_per_frame`), and `Renderer::record` remembers the transforms it last drew
//! (`Renderer::restart_history` forgets them with the history: a teleport is a cut).
use std::sync::Arc;

use ash::vk;
use glam::{DMat4, Vec4};
use gpu_allocator::MemoryLocation;

use super::draw::ObjectDraw;
use super::graph::FrameImages;
use super::interface::GpuMotion;
use super::prepare::PreparedScene;
use super::{GpuScene, Renderer, State};
use crate::error::{EngineError, Result};
use crate::scene::Camera;
use crate::vk::access::{COLOR_WRITE, COMPUTE_READ, DEPTH_WRITE, EARLIER_FRAME};
use crate::vk::buffer::Buffer;
use crate::vk::descriptors::DescriptorSet;
use crate::vk::device::Gpu;
use crate::vk::image::{Image, ImageDesc};
use crate::vk::pipeline::Pipeline;

/// The motion image's format: previous NDC x, y, previous view depth, view depth now (signed:
/// positive where the object moved).
pub const MOTION_FORMAT: vk::Format = vk::Format::R32G32B32A32_SFLOAT;

/// The motion pass's images, beside TAA's histories: the motion image (read by the resolve as
/// a storage image) and a depth target of its own.
pub struct MotionTargets {
    /// Per pixel, where its surface was the frame before ([`MOTION_FORMAT`]).
    pub image: Image,
    /// The motion pass's depth.
    pub depth: Image,
}

impl MotionTargets {
    /// Targets for a `w` x `h` output.
    pub fn new(gpu: &Arc<Gpu>, (w, h): (u32, u32)) -> Result<MotionTargets> {
        let mut desc = ImageDesc::color_target(w, h, MOTION_FORMAT);
        desc.usage = vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::STORAGE;
        Ok(MotionTargets {
            image: Image::new(gpu, "taa motion", desc)?,
            depth: Image::new(gpu, "taa motion depth", ImageDesc::depth_target(w, h))?,
        })
    }
}

/// A frame's motion records (one per drawn object, in draw order) and the set that binds
/// them: kept in the frame's [`FrameData`](super::FrameData), made on first use and again
/// when a frame draws more objects than it holds.
pub struct MotionBuffer {
    buffer: Buffer,
    pub(crate) set: DescriptorSet,
    capacity: usize,
}

impl MotionBuffer {
    /// Records for up to `objects` objects.
    pub(crate) fn new(gpu: &Arc<Gpu>, objects: usize) -> Result<MotionBuffer> {
        let capacity = objects.max(1);
        let bytes = (capacity * std::mem::size_of::<GpuMotion>()) as u64;
        let buffer = Buffer::new(
            gpu,
            "motion records",
            bytes,
            vk::BufferUsageFlags::STORAGE_BUFFER,
            MemoryLocation::CpuToGpu,
        )?;
        let set = DescriptorSet::buffers(
            gpu,
            0,
            &[(vk::DescriptorType::STORAGE_BUFFER, &buffer, vk::WHOLE_SIZE)],
            vk::ShaderStageFlags::VERTEX,
        )?;
        Ok(MotionBuffer {
            buffer,
            set,
            capacity,
        })
    }

    /// Where `m` says an object moved, its motion records of the objects `order` names
    /// written into `slot`'s buffer (made or grown first), which no pending frame reads (the
    /// caller's): the set that binds them and its layout. None where nothing moved.
    pub(crate) fn write(
        gpu: &Arc<Gpu>,
        slot: &mut Option<MotionBuffer>,
        m: Option<&Motion>,
        order: &[usize],
    ) -> Result<Option<(vk::DescriptorSet, vk::DescriptorSetLayout)>> {
        let Some(records) = m.and_then(|m| records(m, order)) else {
            return Ok(None);
        };
        if !slot.as_ref().is_some_and(|b| b.capacity >= records.len()) {
            *slot = Some(MotionBuffer::new(gpu, records.len())?);
        }
        match slot {
            Some(b) => {
                b.buffer.write(&records)?;
                Ok(Some((b.set.set, b.set.layout)))
            }
            None => Err(EngineError::Internal("the motion records are missing".into())),
        }
    }
}

/// Every object's transform at frame `f` of a sequence (`spin_deg_per_frame`).
pub(crate) fn transforms_at(scene: &PreparedScene, f: usize) -> Vec<DMat4> {
    scene.objects.iter().map(|o| o.transform_at(f)).collect()
}

impl Renderer {
    /// The motion pass of frame `i` of one of the renderer's own sequences (drawing `draws`,
    /// `every_object`'s), recorded in slot `k`, seen by `cameras` (the
    /// frame before's, None where the frame starts TAA's history, and this one's) at `size`:
    /// where an object spins, its records written into the slot's frame data. None where no
    /// object moved.
    pub(super) fn sequence_motion<'a>(
        &self,
        st: &mut State,
        k: usize,
        (scene, draws): (&'a GpuScene, &'a [ObjectDraw]),
        (i, cameras, size): (usize, (Option<&Camera>, &Camera), (u32, u32)),
    ) -> Result<Option<MotionPass<'a>>> {
        let prepared = scene.scene();
        let spins = prepared.objects.iter().any(|o| o.spin.is_some());
        let (Some(before), true) = (cameras.0, i > 0 && spins) else {
            return Ok(None);
        };
        let (then, now) = (transforms_at(prepared, i - 1), transforms_at(prepared, i));
        let m = Motion {
            cameras: (before, cameras.1),
            size,
            then: &then,
            now: &now,
        };
        let order: Vec<usize> = draws.iter().map(|d| d.object).collect();
        let data = &mut st.slots[k].data;
        let written = MotionBuffer::write(&self.gpu, &mut data.motion, Some(&m), &order)?;
        self.motion_pass(st, written, (scene, draws))
    }

    /// `Renderer::record`'s motion pass (TAA): `inputs`' object transforms remembered for
    /// the next frame (in `st`'s record TAA state), and where one changed since the frame
    /// before (seen by `cameras`: that frame's, None where this one starts the history, and
    /// this one's, at `size`) the pass over `draws` of `scene`, its records written into
    /// `data`.
    pub(super) fn record_motion<'a>(
        &self,
        st: &mut State,
        data: &mut super::FrameData,
        (scene, draws): (&'a GpuScene, &'a [ObjectDraw]),
        inputs: &super::FrameInputs,
        (cameras, size): ((Option<&Camera>, &Camera), (u32, u32)),
    ) -> Result<Option<MotionPass<'a>>> {
        let prepared = scene.scene();
        let now: Vec<DMat4> = (0..prepared.objects.len())
            .map(|k| inputs.object(prepared, k).0)
            .collect();
        let Some(r) = st.record_taa.as_mut() else {
            return Err(EngineError::Internal("TAA's targets are missing".into()));
        };
        let then = std::mem::replace(&mut r.transforms, now);
        let moved = cameras.0.map(|before| Motion {
            cameras: (before, cameras.1),
            size,
            then: &then,
            now: &r.transforms,
        });
        let order: Vec<usize> = draws.iter().map(|d| d.object).collect();
        let written = MotionBuffer::write(&self.gpu, &mut data.motion, moved.as_ref(), &order)?;
        self.motion_pass(st, written, (scene, draws))
    }

    /// The motion pass of a frame drawing `draws` of `scene`, whose records `written` (from
    /// [`MotionBuffer::write`]) binds; its pipeline built on first use. None where nothing
    /// moved.
    pub(super) fn motion_pass<'a>(
        &self,
        st: &mut State,
        written: Option<(vk::DescriptorSet, vk::DescriptorSetLayout)>,
        (scene, draws): (&'a GpuScene, &'a [ObjectDraw]),
    ) -> Result<Option<MotionPass<'a>>> {
        let Some((set, layout)) = written else {
            return Ok(None);
        };
        Ok(Some(MotionPass {
            pipeline: self.motion_pipeline(st, layout)?,
            set,
            scene,
            draws,
        }))
    }
}

/// The cameras and object transforms of a frame and the frame before.
pub(crate) struct Motion<'a> {
    /// The unjittered cameras (before, now) and the output's size.
    pub cameras: (&'a Camera, &'a Camera),
    pub size: (u32, u32),
    /// Every object's transform (object to world) the frame before and now, in the scene's
    /// order.
    pub then: &'a [DMat4],
    pub now: &'a [DMat4],
}

/// The motion records of the objects `order` names, in its order; None where no object's
/// transform changed (the camera's reprojection covers every pixel) or the transforms do not
/// match the scene's objects (another scene: no motion to tell).
pub(crate) fn records(m: &Motion, order: &[usize]) -> Option<Vec<GpuMotion>> {
    if m.then.len() != m.now.len() || m.then == m.now {
        return None;
    }
    let then_vp = super::taa::view_projection(m.cameras.0, m.size);
    let now_vp = super::taa::view_projection(m.cameras.1, m.size);
    Some(
        order
            .iter()
            .filter_map(|&i| {
                let (then, now) = (m.then.get(i)?, m.now.get(i)?);
                Some(GpuMotion {
                    now: (now_vp * *now).as_mat4(),
                    then: (then_vp * *then).as_mat4(),
                    flags: Vec4::new((then != now) as u32 as f32, 0.0, 0.0, 0.0),
                })
            })
            .collect(),
    )
}

/// A frame's motion pass: its pipeline, the set of its records, the scene and the objects
/// drawn (the records' order).
pub(super) struct MotionPass<'a> {
    pub pipeline: Arc<Pipeline>,
    pub set: vk::DescriptorSet,
    pub scene: &'a GpuScene,
    pub draws: &'a [ObjectDraw],
}

/// Record the motion pass into `targets` (`pass`), or where there is none bring the motion
/// image into the state the resolve binds it in (its contents unread: `motion` is 0).
pub(super) fn record(
    (gpu, cmd, images): (&Gpu, vk::CommandBuffer, &mut FrameImages),
    pass: Option<&MotionPass>,
    targets: &MotionTargets,
) -> Result<()> {
    let (color, depth) = (vk::ImageAspectFlags::COLOR, vk::ImageAspectFlags::DEPTH);
    // The images are this frame's alone: an earlier frame's motion is discarded.
    images.enter(targets.image.raw, color, EARLIER_FRAME);
    let Some(pass) = pass else {
        return images.pass(&[(targets.image.raw, COMPUTE_READ)]);
    };
    images.enter(targets.depth.raw, depth, EARLIER_FRAME);
    images.pass(&[
        (targets.image.raw, COLOR_WRITE),
        (targets.depth.raw, DEPTH_WRITE),
    ])?;
    gpu.begin_label(cmd, "taa motion pass");
    let extent = vk::Extent2D {
        width: targets.image.desc.width,
        height: targets.image.desc.height,
    };
    let color_att = [vk::RenderingAttachmentInfo::default()
        .image_view(targets.image.view)
        .image_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)
        .load_op(vk::AttachmentLoadOp::CLEAR)
        .store_op(vk::AttachmentStoreOp::STORE)
        .clear_value(vk::ClearValue {
            color: vk::ClearColorValue { float32: [0.0; 4] },
        })];
    let depth_att = vk::RenderingAttachmentInfo::default()
        .image_view(targets.depth.view)
        .image_layout(vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL)
        .load_op(vk::AttachmentLoadOp::CLEAR)
        .store_op(vk::AttachmentStoreOp::DONT_CARE)
        .clear_value(vk::ClearValue {
            depth_stencil: vk::ClearDepthStencilValue {
                depth: 1.0,
                stencil: 0,
            },
        });
    let area = vk::Rect2D {
        offset: vk::Offset2D::default(),
        extent,
    };
    let rendering = vk::RenderingInfo::default()
        .render_area(area)
        .layer_count(1)
        .color_attachments(&color_att)
        .depth_attachment(&depth_att);
    let scene = pass.scene;
    let d = &gpu.device;
    // SAFETY: `cmd` is recording outside a render pass; the pipeline, the records' set and
    // the scene's buffers outlive the submission (the renderer waits for its frames;
    // `record`'s caller promises it); the attachments are in the layouts named above (the
    // barriers just recorded).
    unsafe {
        d.cmd_begin_rendering(cmd, &rendering);
        super::draw::set_viewport(gpu, cmd, area);
        d.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::GRAPHICS, pass.pipeline.raw);
        d.cmd_bind_descriptor_sets(
            cmd,
            vk::PipelineBindPoint::GRAPHICS,
            pass.pipeline.layout,
            0,
            &[pass.set],
            &[],
        );
        d.cmd_bind_vertex_buffers(cmd, 0, &[scene.vertices.raw], &[0]);
        d.cmd_bind_index_buffer(cmd, scene.indices.raw, 0, vk::IndexType::UINT32);
        // The frame's draws wind and cull as the draw pass does (render/draw.rs), so each
        // pixel's surface is the one the frame shows.
        d.cmd_set_front_face(cmd, vk::FrontFace::COUNTER_CLOCKWISE);
        let mut cull = None;
        for (k, o) in pass.draws.iter().enumerate() {
            if cull != Some(o.cull_back) {
                let mode = match o.cull_back {
                    true => vk::CullModeFlags::BACK,
                    false => vk::CullModeFlags::NONE,
                };
                d.cmd_set_cull_mode(cmd, mode);
                cull = Some(o.cull_back);
            }
            let draw = &scene.draws[o.object];
            // The object's record is the k-th: gl_InstanceIndex counts from first_instance.
            d.cmd_draw_indexed(
                cmd,
                draw.index_count,
                1,
                draw.first_index,
                draw.vertex_offset,
                k as u32,
            );
        }
        d.cmd_end_rendering(cmd);
    }
    gpu.end_label(cmd);
    images.pass(&[(targets.image.raw, COMPUTE_READ)])
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;

    #[test]
    fn the_motion_record_is_std430s_two_matrices_and_a_vector() {
        assert_eq!(std::mem::size_of::<GpuMotion>(), 144);
    }

    fn camera() -> Camera {
        Camera {
            eye: DVec3::new(0.0, 0.5, 3.0),
            target: DVec3::ZERO,
            up: DVec3::Y,
            fov_y_deg: 40.0,
            near: 0.1,
            far: 50.0,
        }
    }

    #[test]
    fn records_exist_only_where_an_object_moved_and_flag_it() {
        let c = camera();
        let still = [DMat4::IDENTITY, DMat4::from_translation(DVec3::X)];
        let moved = [DMat4::IDENTITY, DMat4::from_translation(DVec3::new(1.1, 0.0, 0.0))];
        let m = |then, now| Motion {
            cameras: (&c, &c),
            size: (64, 48),
            then,
            now,
        };
        // Nothing moved (the camera may have): no pass.
        assert!(records(&m(&still[..], &still[..]), &[0, 1]).is_none());
        // Another scene's transforms: no pass.
        assert!(records(&m(&still[..1], &still[..]), &[0, 1]).is_none());
        let r = records(&m(&still[..], &moved[..]), &[1, 0]).unwrap();
        // In draw order: object 1 (moved) first.
        assert_eq!(r.len(), 2);
        assert_eq!((r[0].flags.x, r[1].flags.x), (1.0, 0.0));
        // A point of object 1 projects now where its moved transform puts it, and then where
        // the old one did.
        let p = glam::Vec4::new(0.0, 0.0, 0.0, 1.0);
        let vp = super::super::taa::view_projection(&c, (64, 48));
        let (now, then) = (r[0].now * p, r[0].then * p);
        let want_now = vp * glam::DVec4::new(1.1, 0.0, 0.0, 1.0);
        let want_then = vp * glam::DVec4::new(1.0, 0.0, 0.0, 1.0);
        assert!((now.x as f64 / now.w as f64 - want_now.x / want_now.w).abs() < 1e-6);
        assert!((then.x as f64 / then.w as f64 - want_then.x / want_then.w).abs() < 1e-6);
    }
}
