//! The barriers of a frame, derived in one place (issue 39, item 2; kajiya's render graph and
//! Granite's render passes in miniature, not a general graph). A frame's passes run in the
//! order they are recorded; each states the access it needs of every image it reads or writes
//! ([`FrameImages::pass`]), and the barrier from that image's last access to the new one is
//! recorded here, so no pass names what came before it. An image enters the frame in the
//! state its owner's contract gives ([`FrameImages::enter`]: [`EARLIER_FRAME`] for a target
//! whose contents the frame discards, `COLOR_WRITE` for a caller's attachment, a history in
//! the state the frame before left it), and [`FrameImages::leave`] returns one to the state
//! the contract promises after the frame.
use ash::vk;

use crate::error::{EngineError, Result};
use crate::vk::access::Access;
#[cfg(doc)]
use crate::vk::access::EARLIER_FRAME;
use crate::vk::commands::image_barrier;
use crate::vk::device::Gpu;

/// Where one image's last use left it.
#[derive(Clone, Copy)]
struct Tracked {
    image: vk::Image,
    aspect: vk::ImageAspectFlags,
    last: Access,
}

/// The images one frame uses, and the barriers between their uses.
pub(crate) struct FrameImages<'g> {
    gpu: &'g Gpu,
    cmd: vk::CommandBuffer,
    images: Vec<Tracked>,
}

/// Whether `a` writes anything (a layout change is a write too).
fn writes(a: Access) -> bool {
    let write = vk::AccessFlags2::SHADER_STORAGE_WRITE
        | vk::AccessFlags2::COLOR_ATTACHMENT_WRITE
        | vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_WRITE
        | vk::AccessFlags2::TRANSFER_WRITE
        | vk::AccessFlags2::MEMORY_WRITE
        | vk::AccessFlags2::SHADER_WRITE;
    a.1.intersects(write)
}

/// Whether a use `to` after `from` needs a barrier: always, but for a read after the same
/// read in the same layout (two passes sampling one image).
pub(crate) fn needs_barrier(from: Access, to: Access) -> bool {
    from != to || writes(to)
}

impl<'g> FrameImages<'g> {
    /// The images of a frame recorded into `cmd`.
    pub(crate) fn new(gpu: &'g Gpu, cmd: vk::CommandBuffer) -> FrameImages<'g> {
        FrameImages {
            gpu,
            cmd,
            // The most a frame has: the draw's images, a pass's, TAA's four histories, a
            // caller's target (no reallocation on the frame's path).
            images: Vec::with_capacity(12),
        }
    }

    /// `image` (of `aspect`) enters the frame in the state `state`. An image that entered
    /// before is given its new state (a pass that the frame's owner records by itself).
    pub(crate) fn enter(&mut self, image: vk::Image, aspect: vk::ImageAspectFlags, state: Access) {
        match self.images.iter_mut().find(|t| t.image == image) {
            Some(t) => t.last = state,
            None => self.images.push(Tracked {
                image,
                aspect,
                last: state,
            }),
        }
    }

    /// A pass is recorded next that uses each image of `uses` as its access: the barriers
    /// from their last accesses, where needed. An image that did not enter the frame is an
    /// internal error (the renderer's passes, not the caller's input).
    pub(crate) fn pass(&mut self, uses: &[(vk::Image, Access)]) -> Result<()> {
        for &(image, access) in uses {
            self.transition(image, access)?;
        }
        Ok(())
    }

    /// After the frame's passes, `image` in the state `state` (its owner's contract).
    pub(crate) fn leave(&mut self, image: vk::Image, state: Access) -> Result<()> {
        self.transition(image, state)
    }

    fn transition(&mut self, image: vk::Image, access: Access) -> Result<()> {
        let Some(t) = self.images.iter_mut().find(|t| t.image == image) else {
            return Err(EngineError::Internal(
                "a pass uses an image that did not enter the frame".into(),
            ));
        };
        if needs_barrier(t.last, access) {
            image_barrier(self.gpu, self.cmd, t.image, t.aspect, t.last, access);
        }
        t.last = access;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vk::access::{COLOR_WRITE, COMPUTE_READ, COMPUTE_SAMPLED, COMPUTE_WRITE};

    #[test]
    fn a_read_after_the_same_read_needs_no_barrier_and_every_other_use_does() {
        assert!(!needs_barrier(COMPUTE_SAMPLED, COMPUTE_SAMPLED));
        assert!(!needs_barrier(COMPUTE_READ, COMPUTE_READ));
        // A write after the same write (two passes writing one image) waits for the first.
        assert!(needs_barrier(COMPUTE_WRITE, COMPUTE_WRITE));
        assert!(needs_barrier(COLOR_WRITE, COLOR_WRITE));
        assert!(needs_barrier(COLOR_WRITE, COMPUTE_READ));
        // Two reads in different stages or layouts: a barrier (a layout change).
        assert!(needs_barrier(COMPUTE_READ, COMPUTE_SAMPLED));
    }
}
