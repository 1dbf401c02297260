//! Reading GPU buffers back to the host, written once: a blocking copy of a
//! whole buffer (for finished frames), and the non-blocking read of the
//! ray counter that live statistics poll every frame.

use std::sync::Arc;
use std::sync::atomic::{AtomicU8, Ordering};

use crate::abi::ACCUMULATOR_HEADER_BYTES;

/// Copy `size` bytes of `source` (which needs `COPY_SRC`) into host memory
/// and wait for them. wgpu runs `map_async`'s callback during `poll`, so the
/// mapping is ready once the poll has waited for the copy.
pub fn read_buffer(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    source: &wgpu::Buffer,
    size: u64,
) -> Result<Vec<u8>, String> {
    let staging = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("read back"),
        size,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let mut encoder = device.create_command_encoder(&Default::default());
    encoder.copy_buffer_to_buffer(source, 0, &staging, 0, size);
    queue.submit([encoder.finish()]);
    let (tx, rx) = std::sync::mpsc::channel();
    staging.map_async(wgpu::MapMode::Read, .., move |r| {
        let _ = tx.send(r);
    });
    device
        .poll(wgpu::PollType::wait_indefinitely())
        .map_err(|e| e.to_string())?;
    rx.recv()
        .map_err(|e| e.to_string())?
        .map_err(|e| e.to_string())?;
    let bytes = staging
        .get_mapped_range(..)
        .map_err(|e| e.to_string())?
        .to_vec();
    staging.unmap();
    Ok(bytes)
}

/// The 64-bit shadow-ray count at the head of an accumulator (two words, low first).
pub fn shadow_rays_of(header: &[u8]) -> u64 {
    let words: &[u32] = bytemuck::cast_slice(&header[..8]);
    words[0] as u64 | (words[1] as u64) << 32
}

const IDLE: u8 = 0;
const MAPPING: u8 = 1;
const READY: u8 = 2;

/// The accumulator's ray counter, read without waiting: each
/// [`poll`](Self::poll) returns the count an earlier poll asked for (once
/// it has arrived) and asks for a fresh one.
pub struct RayCounter {
    buffer: wgpu::Buffer,
    state: Arc<AtomicU8>,
}

impl RayCounter {
    pub fn new(device: &wgpu::Device) -> Self {
        RayCounter {
            buffer: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("ray counter read back"),
                size: ACCUMULATOR_HEADER_BYTES,
                usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            }),
            state: Arc::default(),
        }
    }

    /// The shadow rays counted in `accumulator`, as of an earlier call.
    pub fn poll(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        accumulator: &wgpu::Buffer,
    ) -> Option<u64> {
        let mut result = None;
        if self.state.load(Ordering::Acquire) == READY {
            if let Ok(view) = self.buffer.get_mapped_range(..) {
                result = Some(shadow_rays_of(&view));
            }
            self.buffer.unmap();
            self.state.store(IDLE, Ordering::Release);
        }
        if self.state.load(Ordering::Acquire) == IDLE {
            let mut encoder = device.create_command_encoder(&Default::default());
            encoder.copy_buffer_to_buffer(
                accumulator,
                0,
                &self.buffer,
                0,
                ACCUMULATOR_HEADER_BYTES,
            );
            queue.submit([encoder.finish()]);
            self.state.store(MAPPING, Ordering::Release);
            let state = self.state.clone();
            self.buffer.map_async(wgpu::MapMode::Read, .., move |r| {
                state.store(if r.is_ok() { READY } else { IDLE }, Ordering::Release);
            });
            // Let wgpu run callbacks of finished work, without waiting.
            let _ = device.poll(wgpu::PollType::Poll);
        }
        result
    }
}
