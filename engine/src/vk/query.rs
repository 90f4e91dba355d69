//! GPU timestamps and pipeline-statistics queries, read back after the fence and scaled by
//! timestampPeriod. Where the queue has no valid timestamp bits, no timing is reported.
use std::sync::Arc;

use ash::vk;

use super::device::Gpu;
use crate::error::{EngineError, Result};

/// Pipeline statistics gathered around one pass.
#[derive(Clone, Copy, Debug, Default, serde::Serialize)]
pub struct PipelineStats {
    /// Primitives the input assembler read.
    pub input_assembly_primitives: u64,
    /// Primitives that reached clipping.
    pub clipping_primitives: u64,
    /// Fragment shader invocations (lanes, helpers included).
    pub fragment_shader_invocations: u64,
}

/// Timestamp queries and, where the device has them, one pipeline-statistics query.
pub struct Queries {
    timestamps: vk::QueryPool,
    stats: Option<vk::QueryPool>,
    count: u32,
    gpu: Arc<Gpu>,
}

impl Queries {
    /// `count` timestamps and one pipeline-statistics query (when the device has them).
    pub fn new(gpu: &Arc<Gpu>, count: u32) -> Result<Queries> {
        let info = vk::QueryPoolCreateInfo::default()
            .query_type(vk::QueryType::TIMESTAMP)
            .query_count(count);
        // SAFETY: valid create info.
        let timestamps = unsafe { gpu.device.create_query_pool(&info, None) }
            .map_err(EngineError::vk("vkCreateQueryPool"))?;
        let mut q = Queries {
            timestamps,
            stats: None,
            count,
            gpu: gpu.clone(),
        };
        if gpu.features.pipeline_statistics {
            let info = vk::QueryPoolCreateInfo::default()
                .query_type(vk::QueryType::PIPELINE_STATISTICS)
                .query_count(1)
                .pipeline_statistics(Self::stat_flags());
            // SAFETY: pipelineStatisticsQuery was enabled at device creation.
            q.stats = Some(
                unsafe { gpu.device.create_query_pool(&info, None) }
                    .map_err(EngineError::vk("vkCreateQueryPool"))?,
            );
        }
        Ok(q)
    }

    fn stat_flags() -> vk::QueryPipelineStatisticFlags {
        vk::QueryPipelineStatisticFlags::INPUT_ASSEMBLY_PRIMITIVES
            | vk::QueryPipelineStatisticFlags::CLIPPING_PRIMITIVES
            | vk::QueryPipelineStatisticFlags::FRAGMENT_SHADER_INVOCATIONS
    }

    /// Reset every query; record before the first `timestamp` in a command buffer.
    pub fn reset(&self, cmd: vk::CommandBuffer) {
        // SAFETY: `cmd` is recording, outside a rendering block.
        unsafe {
            self.gpu
                .device
                .cmd_reset_query_pool(cmd, self.timestamps, 0, self.count);
            if let Some(s) = self.stats {
                self.gpu.device.cmd_reset_query_pool(cmd, s, 0, 1);
            }
        }
    }

    /// Write timestamp `index` after `stage`.
    pub fn timestamp(&self, cmd: vk::CommandBuffer, index: u32, stage: vk::PipelineStageFlags2) {
        // SAFETY: `index < count` by construction in the renderer; the query was reset.
        unsafe {
            self.gpu
                .device
                .cmd_write_timestamp2(cmd, stage, self.timestamps, index)
        };
    }

    /// Begin the statistics query.
    pub fn begin_stats(&self, cmd: vk::CommandBuffer) {
        if let Some(s) = self.stats {
            // SAFETY: outside the rendering block, query reset earlier in this buffer.
            unsafe {
                self.gpu
                    .device
                    .cmd_begin_query(cmd, s, 0, vk::QueryControlFlags::empty())
            };
        }
    }

    /// End it.
    pub fn end_stats(&self, cmd: vk::CommandBuffer) {
        if let Some(s) = self.stats {
            // SAFETY: pairs with `begin_stats`.
            unsafe { self.gpu.device.cmd_end_query(cmd, s, 0) };
        }
    }

    /// Milliseconds from timestamp 0 to each timestamp (the first is 0); `None` when the
    /// queue has no valid timestamp bits.
    pub fn read_ms(&self) -> Result<Option<Vec<f64>>> {
        self.read_first_ms(self.count)
    }

    /// The same of the first `n` timestamps (at most the pool's; those a frame wrote: one
    /// that was reset and not written would never be available).
    pub fn read_first_ms(&self, n: u32) -> Result<Option<Vec<f64>>> {
        if !self.gpu.features.timestamps {
            return Ok(None);
        }
        let mut ticks = vec![0u64; n.min(self.count) as usize];
        // SAFETY: the command buffer that wrote these queries has completed (fence waited).
        unsafe {
            self.gpu.device.get_query_pool_results(
                self.timestamps,
                0,
                &mut ticks,
                vk::QueryResultFlags::TYPE_64 | vk::QueryResultFlags::WAIT,
            )
        }
        .map_err(EngineError::vk("vkGetQueryPoolResults"))?;
        let period = self.gpu.properties.limits.timestamp_period as f64;
        Ok(Some(
            ticks
                .iter()
                .map(|t| t.wrapping_sub(ticks[0]) as f64 * period * 1e-6)
                .collect(),
        ))
    }

    /// The statistics, once the submission has finished (None without the query).
    pub fn read_stats(&self) -> Result<Option<PipelineStats>> {
        let Some(s) = self.stats else {
            return Ok(None);
        };
        let mut v = [[0u64; 3]];
        // SAFETY: as in `read_ms`; three counters were requested, in flag-bit order.
        unsafe {
            self.gpu.device.get_query_pool_results(
                s,
                0,
                &mut v,
                vk::QueryResultFlags::TYPE_64 | vk::QueryResultFlags::WAIT,
            )
        }
        .map_err(EngineError::vk("vkGetQueryPoolResults"))?;
        let [v] = v;
        Ok(Some(PipelineStats {
            input_assembly_primitives: v[0],
            clipping_primitives: v[1],
            fragment_shader_invocations: v[2],
        }))
    }
}

impl Drop for Queries {
    fn drop(&mut self) {
        let (timestamps, stats) = (self.timestamps, self.stats);
        // SAFETY: deferred until no submission that writes the pools is pending.
        self.gpu.destroy_later(move |gpu| unsafe {
            gpu.device.destroy_query_pool(timestamps, None);
            if let Some(s) = stats {
                gpu.device.destroy_query_pool(s, None);
            }
        });
    }
}
