//! The GPU host (wgpu): `shaders/integrate.wgsl` advances every scenario of a batch by one
//! chunk per dispatch; state stays on the device between chunks; each chunk's partial sums
//! and slow samples are copied back and folded into f64 on the host by the shared driver.
//! The evaluator that packs a plan's scenarios into batches is `evaluate::gpu`.

use std::time::{Duration, Instant};

use wgpu::util::DeviceExt;

use super::driver::{ChunkOutput, Integrator};
use super::layout::*;
use crate::error::{Error, Result};

/// The compute shader source.
pub const SHADER_WGSL: &str = include_str!("../../shaders/integrate.wgsl");
/// Invocations per workgroup (`@workgroup_size` in the shader).
pub const WORKGROUP_SIZE: u32 = 64;
/// Steps per dispatch on a software adapter (a quarter of what lavapipe's loop cap allows).
pub const SOFTWARE_DISPATCH_STEPS: u32 = 250;

/// An adapter, its device and the compiled pipeline.
pub struct GpuContext {
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
    pipeline: wgpu::ComputePipeline,
    layout: wgpu::BindGroupLayout,
    pub info: wgpu::AdapterInfo,
    pub limits: wgpu::Limits,
    /// Most steps one dispatch advances: software rasterisers cap the iterations of loops
    /// they do not unroll (lavapipe: 65 535 per dispatch, about 66 per step of this shader).
    pub max_dispatch_steps: u32,
}

fn rank(t: wgpu::DeviceType) -> u8 {
    match t {
        wgpu::DeviceType::DiscreteGpu => 0,
        wgpu::DeviceType::IntegratedGpu => 1,
        wgpu::DeviceType::VirtualGpu => 2,
        wgpu::DeviceType::Other => 3,
        wgpu::DeviceType::Cpu => 4,
    }
}

impl GpuContext {
    /// Pick the best adapter: a hardware GPU first; a software adapter (lavapipe, device type
    /// Cpu) only with `allow_software`. Backends follow `WGPU_BACKEND` (default: Vulkan, Metal,
    /// DX12).
    pub fn new(allow_software: bool) -> Result<Self> {
        let mut desc = wgpu::InstanceDescriptor::new_without_display_handle();
        desc.backends = wgpu::Backends::from_env().unwrap_or(wgpu::Backends::PRIMARY);
        let instance = wgpu::Instance::new(desc);
        let mut adapters = pollster::block_on(instance.enumerate_adapters(wgpu::Backends::all()));
        adapters.sort_by_key(|a| rank(a.get_info().device_type));
        let Some(adapter) = adapters.into_iter().next() else {
            return Err(Error::input(
                "--backend gpu: no GPU adapter found (install a Vulkan driver; on a machine without a GPU, \
                 mesa-vulkan-drivers provides the lavapipe software adapter)",
            ));
        };
        let info = adapter.get_info();
        if info.device_type == wgpu::DeviceType::Cpu && !allow_software {
            return Err(Error::input(format!("only a software adapter is available ({})", info.name)));
        }
        let limits = adapter.limits();
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("ridesweep"),
            required_limits: limits.clone(),
            ..Default::default()
        }))
        .map_err(|e| Error::failed(format!("GPU adapter {}: cannot open a device: {e}", info.name)))?;
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let desc = wgpu::ShaderModuleDescriptor {
            label: Some("integrate.wgsl"),
            source: wgpu::ShaderSource::Wgsl(SHADER_WGSL.into()),
        };
        let module = device.create_shader_module(desc);
        // Bindings in shader order: 0 chunk (uniform), 1–5 read-only storage, 6–8 read-write.
        let entries: Vec<wgpu::BindGroupLayoutEntry> = (0..9)
            .map(|binding| wgpu::BindGroupLayoutEntry {
                binding,
                visibility: wgpu::ShaderStages::COMPUTE,
                ty: wgpu::BindingType::Buffer {
                    ty: match binding {
                        0 => wgpu::BufferBindingType::Uniform,
                        1..=5 => wgpu::BufferBindingType::Storage { read_only: true },
                        _ => wgpu::BufferBindingType::Storage { read_only: false },
                    },
                    has_dynamic_offset: false,
                    min_binding_size: None,
                },
                count: None,
            })
            .collect();
        let layout = device
            .create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor { label: Some("integrate"), entries: &entries });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("integrate"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("integrate_main"),
            layout: Some(&pipeline_layout),
            module: &module,
            entry_point: Some("integrate_main"),
            compilation_options: Default::default(),
            cache: None,
        });
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(Error::failed(format!("integrate.wgsl does not compile on {}: {e}", info.name)));
        }
        let max_dispatch_steps =
            if info.device_type == wgpu::DeviceType::Cpu { SOFTWARE_DISPATCH_STEPS } else { u32::MAX };
        Ok(GpuContext { device, queue, pipeline, layout, info, limits, max_dispatch_steps })
    }

    pub fn is_software(&self) -> bool {
        self.info.device_type == wgpu::DeviceType::Cpu
    }

    /// "name (backend, device type, driver)".
    pub fn describe(&self) -> String {
        let i = &self.info;
        let driver = if i.driver.is_empty() { String::new() } else { format!(", {} {}", i.driver, i.driver_info) };
        format!("{} ({:?}, {:?}{driver})", i.name, i.backend, i.device_type)
    }

    /// Largest buffer one storage binding may hold (bytes).
    pub fn max_binding_bytes(&self) -> u64 {
        self.limits.max_storage_buffer_binding_size.min(self.limits.max_buffer_size)
    }
}

/// Where the GPU path's time goes.
#[derive(Debug, Clone, Copy, Default, serde::Serialize)]
pub struct GpuTimings {
    /// Dispatch until the device is idle (s).
    pub kernel_s: f64,
    /// Uploads per chunk, copies to staging, mapping and reading back (s).
    pub transfer_s: f64,
    /// Buffer creation and initial uploads (s).
    pub setup_s: f64,
    /// Bytes read back from the device (chunk sums and decimated channels).
    pub readback_bytes: u64,
}

/// One batch resident on the device.
pub struct GpuIntegrator<'a> {
    ctx: &'a GpuContext,
    bind_group: wgpu::BindGroup,
    chunk_buf: wgpu::Buffer,
    cursor_buf: wgpu::Buffer,
    state_buf: wgpu::Buffer,
    accum_buf: wgpu::Buffer,
    slow_buf: wgpu::Buffer,
    accum_staging: wgpu::Buffer,
    slow_staging: wgpu::Buffer,
    n: usize,
    accums: Vec<ChunkAccum<f32>>,
    slow: Vec<f32>,
    pub timings: GpuTimings,
}

fn storage(ctx: &GpuContext, label: &str, bytes: &[u8], writable: bool) -> Result<wgpu::Buffer> {
    if bytes.len() as u64 > ctx.max_binding_bytes() {
        return Err(Error::failed(format!(
            "GPU buffer `{label}` needs {} MiB, more than the adapter's {} MiB per binding",
            bytes.len() >> 20,
            ctx.max_binding_bytes() >> 20
        )));
    }
    let usage = wgpu::BufferUsages::STORAGE
        | wgpu::BufferUsages::COPY_DST
        | if writable { wgpu::BufferUsages::COPY_SRC } else { wgpu::BufferUsages::empty() };
    // A zero-sized binding is invalid: keep at least one word.
    let padded: Vec<u8>;
    let contents = if bytes.is_empty() {
        padded = vec![0u8; 16];
        &padded[..]
    } else {
        bytes
    };
    Ok(ctx.device.create_buffer_init(&wgpu::util::BufferInitDescriptor { label: Some(label), contents, usage }))
}

fn staging(ctx: &GpuContext, label: &str, size: u64) -> wgpu::Buffer {
    ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size: size.max(16),
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    })
}

impl<'a> GpuIntegrator<'a> {
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        ctx: &'a GpuContext,
        filters: &FilterBank<f32>,
        models: &[ModelCoeffs<f32>],
        scenarios: &[ScenarioParams<f32>],
        road: &[[f32; 4]],
        states: &[ScenarioState<f32>],
        slow_capacity: u32,
    ) -> Result<Self> {
        let started = Instant::now();
        let n = scenarios.len();
        let slow_len = n * slow_capacity as usize * N_SEG;
        let scope = ctx.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let chunk_buf = ctx.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("chunk"),
            size: std::mem::size_of::<ChunkInfo>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let filters_buf = storage(ctx, "filters", bytemuck::bytes_of(filters), false)?;
        let models_buf = storage(ctx, "models", bytemuck::cast_slice(models), false)?;
        let scenarios_buf = storage(ctx, "scenarios", bytemuck::cast_slice(scenarios), false)?;
        let cursor_buf = storage(ctx, "cursors", &vec![0u8; n * std::mem::size_of::<Cursor<f32>>()], false)?;
        let road_buf = storage(ctx, "road", bytemuck::cast_slice(road), false)?;
        let state_buf = storage(ctx, "states", bytemuck::cast_slice(states), true)?;
        let accum_bytes = n * std::mem::size_of::<ChunkAccum<f32>>();
        let accum_buf = storage(ctx, "accums", &vec![0u8; accum_bytes], true)?;
        let slow_buf = storage(ctx, "slow_out", &vec![0u8; slow_len * 4], true)?;
        let buffers = [
            &chunk_buf,
            &filters_buf,
            &models_buf,
            &scenarios_buf,
            &cursor_buf,
            &road_buf,
            &state_buf,
            &accum_buf,
            &slow_buf,
        ];
        let entries: Vec<wgpu::BindGroupEntry> = buffers
            .iter()
            .enumerate()
            .map(|(i, b)| wgpu::BindGroupEntry { binding: i as u32, resource: b.as_entire_binding() })
            .collect();
        let bind_group = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("integrate"),
            layout: &ctx.layout,
            entries: &entries,
        });
        let accum_staging = staging(ctx, "accums staging", accum_bytes as u64);
        let slow_staging = staging(ctx, "slow staging", slow_len as u64 * 4);
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(Error::failed(format!("GPU buffers: {e}")));
        }
        Ok(GpuIntegrator {
            ctx,
            bind_group,
            chunk_buf,
            cursor_buf,
            state_buf,
            accum_buf,
            slow_buf,
            accum_staging,
            slow_staging,
            n,
            accums: vec![ChunkAccum::zeroed(); n],
            slow: vec![0.0; slow_len],
            timings: GpuTimings { setup_s: started.elapsed().as_secs_f64(), ..Default::default() },
        })
    }

    /// Copy the scenarios' states back (tests compare them with the CPU twin's).
    pub fn read_states(&self) -> Result<Vec<ScenarioState<f32>>> {
        let bytes = (self.n * std::mem::size_of::<ScenarioState<f32>>()) as u64;
        let staging = staging(self.ctx, "states staging", bytes);
        let mut encoder =
            self.ctx.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("states") });
        encoder.copy_buffer_to_buffer(&self.state_buf, 0, &staging, 0, bytes);
        self.ctx.queue.submit([encoder.finish()]);
        let mut out = vec![ScenarioState::zeroed(); self.n];
        self.read_back(&staging, &mut out)?;
        Ok(out)
    }

    fn wait(&self) -> Result<()> {
        self.ctx
            .device
            .poll(wgpu::PollType::Wait { submission_index: None, timeout: Some(Duration::from_secs(600)) })
            .map(|_| ())
            .map_err(|e| Error::failed(format!("GPU: {e}")))
    }

    fn read_back<T: bytemuck::Pod>(&self, buffer: &wgpu::Buffer, out: &mut [T]) -> Result<()> {
        let bytes = std::mem::size_of_val(out) as u64;
        if bytes == 0 {
            return Ok(());
        }
        let slice = buffer.slice(..bytes);
        let (tx, rx) = std::sync::mpsc::channel();
        slice.map_async(wgpu::MapMode::Read, move |r| {
            let _ = tx.send(r);
        });
        self.wait()?;
        rx.recv()
            .map_err(|_| Error::failed("GPU: mapping was dropped"))?
            .map_err(|e| Error::failed(format!("GPU: cannot map the results: {e}")))?;
        {
            let view = slice.get_mapped_range().map_err(|e| Error::failed(format!("GPU: {e}")))?;
            out.copy_from_slice(bytemuck::cast_slice(&view));
        }
        buffer.unmap();
        Ok(())
    }
}

impl Integrator<f32> for GpuIntegrator<'_> {
    fn advance(&mut self, chunk: &ChunkInfo, cursors: &[Cursor<f32>]) -> Result<ChunkOutput<'_, f32>> {
        let t0 = Instant::now();
        let groups = (self.n as u32).div_ceil(WORKGROUP_SIZE).max(1);
        let groups_x = groups.min(self.ctx.limits.max_compute_workgroups_per_dimension);
        let groups_y = groups.div_ceil(groups_x);
        self.ctx.queue.write_buffer(&self.cursor_buf, 0, bytemuck::cast_slice(cursors));
        let slice = self.ctx.max_dispatch_steps.max(1);
        let mut first_step = 0;
        while first_step < chunk.steps {
            let steps = slice.min(chunk.steps - first_step);
            let info = ChunkInfo { row_width: groups_x * WORKGROUP_SIZE, first_step, steps, ..*chunk };
            self.ctx.queue.write_buffer(&self.chunk_buf, 0, bytemuck::bytes_of(&info));
            let mut encoder =
                self.ctx.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("chunk") });
            {
                let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                    label: Some("integrate"),
                    timestamp_writes: None,
                });
                pass.set_pipeline(&self.ctx.pipeline);
                pass.set_bind_group(0, &self.bind_group, &[]);
                pass.dispatch_workgroups(groups_x, groups_y, 1);
            }
            self.ctx.queue.submit([encoder.finish()]);
            first_step += steps;
        }
        self.wait()?;
        let t1 = Instant::now();
        let mut encoder =
            self.ctx.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("read back") });
        let accum_bytes = std::mem::size_of_val(self.accums.as_slice()) as u64;
        let slow_bytes = std::mem::size_of_val(self.slow.as_slice()) as u64;
        encoder.copy_buffer_to_buffer(&self.accum_buf, 0, &self.accum_staging, 0, accum_bytes);
        if slow_bytes > 0 {
            encoder.copy_buffer_to_buffer(&self.slow_buf, 0, &self.slow_staging, 0, slow_bytes);
        }
        self.ctx.queue.submit([encoder.finish()]);
        let mut accums = std::mem::take(&mut self.accums);
        let mut slow = std::mem::take(&mut self.slow);
        self.read_back(&self.accum_staging, &mut accums)?;
        self.read_back(&self.slow_staging, &mut slow)?;
        self.accums = accums;
        self.slow = slow;
        let t2 = Instant::now();
        self.timings.kernel_s += (t1 - t0).as_secs_f64();
        self.timings.transfer_s += (t2 - t1).as_secs_f64();
        self.timings.readback_bytes += accum_bytes + slow_bytes;
        Ok(ChunkOutput { accums: &self.accums, slow: &self.slow })
    }
}
