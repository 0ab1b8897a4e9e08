//! GPU timestamps around the passes of a frame, when the adapter has `TIMESTAMP_QUERY`: the
//! lights' shadow maps (rasterization along each light), the G-buffer (rasterization, whose
//! cost follows the triangle count) and the FIV shading (whose cost follows the occluders
//! reaching each tile) are timed apart.

use std::time::Duration;

use super::device::{GpuContext, GpuError};

pub struct PassTimer {
    pub queries: wgpu::QuerySet,
    resolved: wgpu::Buffer,
    readback: wgpu::Buffer,
}

/// Device time of each pass of one frame.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PassTimes {
    /// Every light's shadow-map passes, from the first's start to the last's end (zero
    /// without lights, and in every frame after a renderer's first, which keeps its maps).
    pub shadow: Duration,
    pub gbuffer: Duration,
    pub shade: Duration,
}

/// Timestamps 0–3 bracket the G-buffer and shading passes, 4–5 the shadow-map passes.
const QUERIES: u32 = 6;

impl PassTimer {
    /// `None` when the device cannot write timestamps.
    pub fn new(ctx: &GpuContext) -> Option<PassTimer> {
        if !ctx
            .device
            .features()
            .contains(wgpu::Features::TIMESTAMP_QUERY)
        {
            return None;
        }
        let size = u64::from(QUERIES) * std::mem::size_of::<u64>() as u64;
        Some(PassTimer {
            queries: ctx.device.create_query_set(&wgpu::QuerySetDescriptor {
                label: Some("pass timestamps"),
                ty: wgpu::QueryType::Timestamp,
                count: QUERIES,
            }),
            resolved: ctx.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("resolved timestamps"),
                size,
                usage: wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
                mapped_at_creation: false,
            }),
            readback: ctx.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("timestamp readback"),
                size,
                usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            }),
        })
    }

    pub fn render_writes(&self) -> wgpu::RenderPassTimestampWrites<'_> {
        wgpu::RenderPassTimestampWrites {
            query_set: &self.queries,
            beginning_of_pass_write_index: Some(0),
            end_of_pass_write_index: Some(1),
        }
    }

    /// For one of the shadow-map passes: the first writes the start, the last the end, and a
    /// pass between them writes none (wgpu refuses a timestamp-writes record with neither index,
    /// so those passes get `None`).
    pub fn shadow_writes(
        &self,
        first: bool,
        last: bool,
    ) -> Option<wgpu::RenderPassTimestampWrites<'_>> {
        (first || last).then(|| wgpu::RenderPassTimestampWrites {
            query_set: &self.queries,
            beginning_of_pass_write_index: first.then_some(4),
            end_of_pass_write_index: last.then_some(5),
        })
    }

    pub fn compute_writes(&self) -> wgpu::ComputePassTimestampWrites<'_> {
        wgpu::ComputePassTimestampWrites {
            query_set: &self.queries,
            beginning_of_pass_write_index: Some(2),
            end_of_pass_write_index: Some(3),
        }
    }

    /// Resolves the frame's timestamps; `shadows`: whether it had shadow-map passes (the
    /// queries of passes that never ran are not resolved).
    pub fn resolve(&self, encoder: &mut wgpu::CommandEncoder, shadows: bool) {
        let count = if shadows { QUERIES } else { 4 };
        encoder.resolve_query_set(&self.queries, 0..count, &self.resolved, 0);
        encoder.copy_buffer_to_buffer(&self.resolved, 0, &self.readback, 0, None);
    }

    /// The last resolved frame's pass times (after the queue has finished it); `shadows` as
    /// for [`Self::resolve`].
    pub fn read(&self, ctx: &GpuContext, shadows: bool) -> Result<PassTimes, GpuError> {
        let bytes = ctx.read_buffer(&self.readback)?;
        let ticks: [u64; QUERIES as usize] = bytemuck::pod_read_unaligned(&bytes[..48]);
        let period = ctx.queue.get_timestamp_period() as f64;
        let span =
            |a: u64, b: u64| Duration::from_nanos((b.saturating_sub(a) as f64 * period) as u64);
        Ok(PassTimes {
            shadow: if shadows {
                span(ticks[4], ticks[5])
            } else {
                Duration::ZERO
            },
            gbuffer: span(ticks[0], ticks[1]),
            shade: span(ticks[2], ticks[3]),
        })
    }
}
