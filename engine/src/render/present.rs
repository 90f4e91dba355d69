//! Presenting to a window: a [`Presenter`] owns the surface's swapchain (made again on a
//! resize), the attachments a technique draws into at the swapchain's size, and its own frames
//! in flight (command buffer, fence, acquire semaphore, per-frame buffers and timestamps each),
//! and presents a GPU scene drawn by [`Renderer::record`]: straight into the swapchain image,
//! through an MSAA resolve, or (SSAA) by the renderer's own supersampled draw and average,
//! the image [`Renderer::render`] gives. Each frame's inputs are [`FrameInputs`] (moving objects
//! and lights included), recorded by [`Renderer::record_inputs`]. With an output transform
//! ([`Presenter::set_output`]: an exposure and a tone curve) the frame is drawn into the
//! presenter's own linear image, transformed by shaders/output_transform.comp and blitted into
//! the swapchain image, which encodes it (sRGB). A caller (the viewer) keeps only its window,
//! input and inputs.
use std::sync::Arc;

use ash::vk;

use super::graph::FrameImages;
use super::passes::blit_same_size;
use super::targets::COLOR_FORMAT;
use super::{DrawTarget, FrameData, FrameInputs, GpuScene, Renderer, Technique};
use crate::error::{EngineError, Result};
use crate::scene::Camera;
use crate::tonemap::OutputTransform;
use crate::vk::access::{
    BLIT_DST, BLIT_SRC, COLOR_WRITE, COMPUTE_READ, COMPUTE_WRITE, COPY_SRC, DEPTH_WRITE,
    EARLIER_DEPTH, NOTHING, PRESENT,
};
use crate::vk::descriptors::DescriptorSet;
use crate::vk::pipeline::Pipeline;
use crate::vk::buffer::Buffer;
use crate::vk::commands::Commands;
use crate::vk::device::Gpu;
use crate::vk::image::{Image, ImageDesc};
use crate::vk::query::Queries;
use crate::vk::swapchain::{Surface, Swapchain};

/// One frame in flight: its commands, acquire semaphore, per-frame buffers and timestamps.
struct Slot {
    commands: Commands,
    acquired: vk::Semaphore,
    data: FrameData,
    queries: Queries,
    pending: bool,
}

/// The attachments besides the swapchain image: depth, the multisampled colour image an
/// MSAA technique draws into, and with an output transform its images.
struct Attachments {
    key: (vk::Extent2D, vk::SampleCountFlags, vk::Format, bool),
    depth: Image,
    color: Option<Image>,
    tone: Option<ToneImages>,
}

/// An output transform's images at the swapchain's size: the linear radiance the frame is drawn
/// (or resolved) into, the display values the pass writes (blitted into the swapchain image),
/// the pass's set reading one and writing the other, and its pipeline.
struct ToneImages {
    radiance: Image,
    display: Image,
    set: DescriptorSet,
    pipeline: Arc<Pipeline>,
}

/// What presenting one frame gave.
#[derive(Debug)]
pub struct Presented {
    /// GPU milliseconds of the draw of the frame this slot ran before (timestamps), and of
    /// this frame where it was waited for (a screenshot).
    pub gpu_ms: Vec<f64>,
    /// The swapchain no longer fits the surface: call [`Presenter::resize`].
    pub stale: bool,
    /// With a screenshot asked for: the presented image, read back, as sRGB RGB8 rows from
    /// the top.
    pub screenshot: Option<image::RgbImage>,
}

/// A window's swapchain and the frames presented to it.
pub struct Presenter {
    // Drop order: what uses the swapchain first, the surface last.
    slots: Vec<Slot>,
    /// One "rendering done" semaphore per swapchain image (a present waits on it).
    done: Vec<vk::Semaphore>,
    attachments: Option<Attachments>,
    swapchain: Option<Swapchain>,
    surface: Surface,
    mode: vk::PresentModeKHR,
    frame: usize,
    output: OutputTransform,
    /// Swapchains made so far (the first and one per resize).
    pub swapchains: usize,
    gpu: Arc<Gpu>,
}

fn semaphore(gpu: &Gpu) -> Result<vk::Semaphore> {
    // SAFETY: plain semaphore creation on a live device.
    unsafe {
        gpu.device
            .create_semaphore(&vk::SemaphoreCreateInfo::default(), None)
    }
    .map_err(EngineError::vk("vkCreateSemaphore"))
}

impl Presenter {
    /// A presenter for `surface` with `mode` (refused where the surface does not offer it),
    /// its swapchain made at `size`, and `frames_in_flight` frames whose buffers fit `scene`
    /// (and every scene with as many objects).
    pub fn new(
        renderer: &Renderer,
        scene: &GpuScene,
        surface: Surface,
        mode: vk::PresentModeKHR,
        size: (u32, u32),
        frames_in_flight: usize,
    ) -> Result<Presenter> {
        let gpu = renderer.gpu().clone();
        let modes = surface.present_modes()?;
        if !modes.contains(&mode) {
            return Err(EngineError::options(format!(
                "'{}' cannot present with {mode:?} to this window; it offers {modes:?}",
                gpu.name
            )));
        }
        let mut p = Presenter {
            slots: Vec::new(),
            done: Vec::new(),
            attachments: None,
            swapchain: None,
            surface,
            mode,
            frame: 0,
            output: OutputTransform::default(),
            swapchains: 0,
            gpu: gpu.clone(),
        };
        // Built into `p`, whose drop frees what was made if a later step fails.
        for i in 0..frames_in_flight.max(1) {
            let data = renderer.frame_data(scene)?;
            let commands = Commands::new(&gpu, &format!("presented frame {i}"))?;
            let queries = Queries::new(&gpu, 2)?;
            let acquired = semaphore(&gpu)?;
            p.slots.push(Slot {
                commands,
                acquired,
                data,
                queries,
                pending: false,
            });
        }
        p.resize(size)?;
        Ok(p)
    }

    /// The swapchain's size, while there is one (not while minimised).
    pub fn extent(&self) -> Option<vk::Extent2D> {
        self.swapchain.as_ref().map(|s| s.extent)
    }

    /// Wait until no frame of this presenter runs on the GPU.
    pub fn wait_idle(&mut self) -> Result<()> {
        for slot in &mut self.slots {
            if slot.pending {
                slot.commands.wait()?;
                slot.pending = false;
            }
        }
        Ok(())
    }

    /// Make the swapchain (again) for a window of `size`; `false` while minimised (no
    /// swapchain: [`Presenter::present`] presents nothing).
    pub fn resize(&mut self, size: (u32, u32)) -> Result<bool> {
        self.wait_idle()?;
        let new = Swapchain::new(
            &self.gpu,
            &self.surface,
            size,
            self.mode,
            self.swapchain.as_ref(),
        )?;
        self.attachments = None;
        // The old swapchain is retired by the new one and destroyed here, after the wait.
        self.swapchain = new;
        for s in self.done.drain(..) {
            // SAFETY: no pending submit or present waits on it (our frames are done).
            unsafe { self.gpu.device.destroy_semaphore(s, None) };
        }
        if let Some(sc) = &self.swapchain {
            for _ in &sc.images {
                self.done.push(semaphore(&self.gpu)?);
            }
            self.swapchains += 1;
        }
        Ok(self.swapchain.is_some())
    }

    /// The output transform applied to every presented frame from the next on (an exposure
    /// and a tone curve; the default changes nothing and draws straight into the swapchain).
    pub fn set_output(&mut self, output: OutputTransform) {
        self.output = output;
    }

    /// The output transform presented frames get.
    pub fn output(&self) -> OutputTransform {
        self.output
    }

    /// Attachments for `t` at the swapchain's size (with the output transform's images and
    /// pipeline where it is not the identity).
    fn attachments(&mut self, renderer: &Renderer, t: &Technique) -> Result<()> {
        let Some((extent, format)) = self.swapchain.as_ref().map(|sc| (sc.extent, sc.format))
        else {
            return Ok(());
        };
        let samples = t.target_samples();
        let toned = !self.output.is_identity();
        let key = (extent, samples, format, toned);
        if self.attachments.as_ref().is_some_and(|a| a.key == key) {
            return Ok(());
        }
        self.wait_idle()?;
        let (w, h) = (extent.width, extent.height);
        let mut depth = ImageDesc::depth_target(w, h);
        depth.samples = samples;
        let depth = Image::new(&self.gpu, "presenter depth", depth)?;
        // With an output transform the frame is drawn in the renderer's own linear format.
        let draw_format = if toned { COLOR_FORMAT } else { format };
        let color = if samples != vk::SampleCountFlags::TYPE_1 {
            let mut d = ImageDesc::color_target(w, h, draw_format);
            d.samples = samples;
            d.usage = vk::ImageUsageFlags::COLOR_ATTACHMENT;
            Some(Image::new(&self.gpu, "presenter colour", d)?)
        } else {
            None
        };
        let tone = if toned {
            let mut d = ImageDesc::color_target(w, h, COLOR_FORMAT);
            d.usage = vk::ImageUsageFlags::COLOR_ATTACHMENT
                | vk::ImageUsageFlags::STORAGE
                | vk::ImageUsageFlags::TRANSFER_SRC
                | vk::ImageUsageFlags::TRANSFER_DST;
            let radiance = Image::new(&self.gpu, "presenter radiance", d)?;
            d.usage = vk::ImageUsageFlags::STORAGE | vk::ImageUsageFlags::TRANSFER_SRC;
            let display = Image::new(&self.gpu, "presenter display values", d)?;
            let set = DescriptorSet::storage_image_pair(&self.gpu, radiance.view, display.view)?;
            let pipeline = {
                let mut st = renderer.lock();
                renderer.output_transform_pipeline(&mut st, set.layout)?
            };
            Some(ToneImages {
                radiance,
                display,
                set,
                pipeline,
            })
        } else {
            None
        };
        self.attachments = Some(Attachments {
            key,
            depth,
            color,
            tone,
        });
        Ok(())
    }

    /// Draw `scene` with `t` seen from `camera` and present it. With `screenshot`, the
    /// presented image is read back. `None`: nothing was presented (no
    /// swapchain while minimised, or it went out of date at acquire and was made again).
    pub fn present(
        &mut self,
        renderer: &Renderer,
        scene: &GpuScene,
        t: &Technique,
        camera: &Camera,
        screenshot: bool,
    ) -> Result<Option<Presented>> {
        let inputs = FrameInputs::camera(camera);
        self.present_inputs(renderer, scene, t, &inputs, screenshot)
    }

    /// [`Presenter::present`] with every per-frame input (the camera, each object's
    /// transform and material, the lights, the ambient light), drawn by
    /// [`Renderer::record_inputs`] after [`FrameInputs::check`].
    pub fn present_inputs(
        &mut self,
        renderer: &Renderer,
        scene: &GpuScene,
        t: &Technique,
        inputs: &FrameInputs,
        screenshot: bool,
    ) -> Result<Option<Presented>> {
        let Some(size) = self.extent().map(|e| (e.width, e.height)) else {
            return Ok(None);
        };
        let mut gpu_ms = Vec::new();
        let k = self.frame % self.slots.len();
        if self.slots[k].pending {
            self.slots[k].commands.wait()?;
            self.slots[k].pending = false;
            if let Some(ms) = self.slots[k].queries.read_ms()? {
                gpu_ms.push(ms[1]);
            }
        }
        let acquired = self.slots[k].acquired;
        let Some(index) = self
            .swapchain
            .as_ref()
            .map(|sc| sc.acquire(acquired))
            .transpose()?
            .flatten()
        else {
            self.resize(size)?;
            return Ok(None);
        };
        self.attachments(renderer, t)?;
        let readback = match (&self.swapchain, screenshot) {
            (Some(sc), true) => Some(Buffer::new(
                &self.gpu,
                "screenshot",
                sc.extent.width as u64 * sc.extent.height as u64 * 4,
                vk::BufferUsageFlags::TRANSFER_DST,
                gpu_allocator::MemoryLocation::GpuToCpu,
            )?),
            _ => None,
        };
        self.record(k, index, (renderer, scene, t), inputs, readback.as_ref())?;
        let slot = &self.slots[k];
        let waits = [slot.acquired];
        let stages =
            [vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT | vk::PipelineStageFlags::TRANSFER];
        let cmds = [slot.commands.cmd];
        let signals = [self.done[index as usize]];
        let submit = [vk::SubmitInfo::default()
            .wait_semaphores(&waits)
            .wait_dst_stage_mask(&stages)
            .command_buffers(&cmds)
            .signal_semaphores(&signals)];
        let value = self.gpu.submit(&submit, slot.commands.fence)?;
        slot.commands.track(value);
        self.slots[k].pending = true;
        let stale = self
            .swapchain
            .as_ref()
            .map(|sc| sc.present(index, self.done[index as usize]))
            .transpose()?
            .unwrap_or(true);
        self.frame += 1;
        let screenshot = match readback {
            Some(buffer) => {
                self.slots[k].commands.wait()?;
                self.slots[k].pending = false;
                if let Some(ms) = self.slots[k].queries.read_ms()? {
                    gpu_ms.push(ms[1]);
                }
                self.swapchain
                    .as_ref()
                    .map(|sc| screenshot_image(&buffer, sc))
                    .transpose()?
            }
            None => None,
        };
        Ok(Some(Presented {
            gpu_ms,
            stale,
            screenshot,
        }))
    }

    /// Record frame `k` into swapchain image `index`: barriers, the draw (timed), the
    /// screenshot's copy, the transition to present.
    fn record(
        &mut self,
        k: usize,
        index: u32,
        (renderer, scene, t): (&Renderer, &GpuScene, &Technique),
        inputs: &FrameInputs,
        readback: Option<&Buffer>,
    ) -> Result<()> {
        let missing = |what: &str| EngineError::Internal(format!("the presenter has no {what}"));
        let sc = self
            .swapchain
            .as_ref()
            .ok_or_else(|| missing("swapchain"))?;
        let att = self
            .attachments
            .as_ref()
            .ok_or_else(|| missing("attachments"))?;
        let image = sc.images[index as usize];
        let view = sc.views[index as usize];
        let (extent, format) = (sc.extent, sc.format);
        let slot = &mut self.slots[k];
        let cmd = slot.commands.cmd;
        let d = &self.gpu;
        slot.commands.begin()?;
        slot.queries.reset(cmd);
        let (color, depth) = (vk::ImageAspectFlags::COLOR, vk::ImageAspectFlags::DEPTH);
        let mut images = FrameImages::new(d, cmd);
        // The swapchain image, and the presenter's own colour image if any, start undefined
        // (cleared by the draw); the previous frame's use of them is ordered by the barriers'
        // first scope (every earlier command on the queue).
        images.enter(image, color, NOTHING);
        images.pass(&[(image, COLOR_WRITE)])?;
        if let Some(c) = &att.color {
            images.enter(c.raw, color, NOTHING);
            images.pass(&[(c.raw, COLOR_WRITE)])?;
        }
        images.enter(att.depth.raw, depth, EARLIER_DEPTH);
        images.pass(&[(att.depth.raw, DEPTH_WRITE)])?;
        // The image the frame lands in: the swapchain's, or the output transform's radiance.
        let (draw_view, draw_image, draw_format) = match &att.tone {
            Some(x) => {
                images.enter(x.radiance.raw, color, NOTHING);
                images.pass(&[(x.radiance.raw, COLOR_WRITE)])?;
                images.enter(x.display.raw, color, NOTHING);
                (x.radiance.view, x.radiance.raw, COLOR_FORMAT)
            }
            None => (view, image, format),
        };
        let (target_view, target_image, resolve) = match &att.color {
            Some(c) => (c.view, c.raw, Some(draw_view)),
            None => (draw_view, draw_image, None),
        };
        let target = DrawTarget {
            color: target_view,
            color_image: target_image,
            color_format: draw_format,
            depth: att.depth.view,
            depth_format: att.depth.desc.format,
            extent,
            samples: t.target_samples(),
            resolve,
            clear_color: true,
            clear_depth: true,
        };
        slot.queries
            .timestamp(cmd, 0, vk::PipelineStageFlags2::TOP_OF_PIPE);
        // SAFETY: cmd is this slot's, begun, submitted on the renderer's queue below; the
        // swapchain image and view outlive the submission (the slot's fence guards reuse).
        unsafe { renderer.record_inputs(cmd, scene, t, inputs, &target, &mut slot.data)? };
        // `record` leaves the attachments as it found them (its contract). The output
        // transform: the radiance to display values, blitted into the swapchain image (which
        // encodes them; the blit converts the format).
        if let Some(x) = &att.tone {
            images.pass(&[(x.radiance.raw, COMPUTE_READ), (x.display.raw, COMPUTE_WRITE)])?;
            let scale = 2f64.powf(self.output.exposure_ev) as f32;
            let curve = self.output.tonemap.shader_code();
            let push = [scale.to_le_bytes(), curve.to_le_bytes()].concat();
            let groups = [extent.width.div_ceil(8), extent.height.div_ceil(8), 1];
            x.pipeline.dispatch(cmd, (&[x.set.set], &[]), &push, groups);
            images.pass(&[(x.display.raw, BLIT_SRC), (image, BLIT_DST)])?;
            blit_same_size(d, cmd, (x.display.raw, image), extent);
        }
        slot.queries
            .timestamp(cmd, 1, vk::PipelineStageFlags2::BOTTOM_OF_PIPE);
        if let Some(buffer) = readback {
            images.pass(&[(image, COPY_SRC)])?;
            crate::vk::commands::copy_image_to_buffer(d, cmd, image, buffer, extent);
        }
        images.leave(image, PRESENT)?;
        slot.commands.end()
    }
}

/// The swapchain image read back into `buffer`, as RGB8 rows from the top.
fn screenshot_image(buffer: &Buffer, sc: &Swapchain) -> Result<image::RgbImage> {
    let bytes = buffer
        .mapped()
        .ok_or_else(|| EngineError::Internal("the screenshot buffer is not mapped".into()))?;
    let (w, h) = (sc.extent.width, sc.extent.height);
    let bgra = matches!(
        sc.format,
        vk::Format::B8G8R8A8_SRGB | vk::Format::B8G8R8A8_UNORM
    );
    let mut rgb = Vec::with_capacity((w * h * 3) as usize);
    for px in bytes.chunks_exact(4).take((w * h) as usize) {
        if bgra {
            rgb.extend_from_slice(&[px[2], px[1], px[0]]);
        } else {
            rgb.extend_from_slice(&[px[0], px[1], px[2]]);
        }
    }
    image::RgbImage::from_raw(w, h, rgb)
        .ok_or_else(|| EngineError::Internal("a screenshot of the wrong size".into()))
}

impl Drop for Presenter {
    fn drop(&mut self) {
        // Whatever ended the run, nothing of the presenter's is left running on the GPU.
        if self.wait_idle().is_err() {
            log::error!("the presenter could not wait for its last frames");
        }
        for slot in &self.slots {
            // SAFETY: the slot's last submit was waited for above.
            unsafe { self.gpu.device.destroy_semaphore(slot.acquired, None) };
        }
        for &s in &self.done {
            // SAFETY: as above; presents wait only on semaphores of finished submits.
            unsafe { self.gpu.device.destroy_semaphore(s, None) };
        }
    }
}
