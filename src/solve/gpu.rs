//! The GPU host (wgpu): `shaders/integrate.wgsl` advances every scenario of a batch by one
//! chunk per dispatch and `shaders/accumulate.wgsl` folds the chunk into the rides' totals and
//! organ spectra on the device; state and totals stay there, and the host reads the totals
//! back once, at the end of the batch. The host records and submits the next chunk while the
//! device runs the current one (two chunks in flight). The evaluator that packs a plan's
//! scenarios into batches is `evaluate::gpu`.

use std::time::{Duration, Instant};

use wgpu::util::DeviceExt;

use super::accumulate::{ride_totals, RideTotals};
use super::driver::Integrator;
use super::layout::*;
use crate::dsp::psd::Welch;
use crate::error::{Error, Result};
use crate::progress::thread_cpu_s;

/// The compute shader sources, each after the declarations both share: the chunk's steps,
/// then the accumulate pass.
pub const INTEGRATE_WGSL: &str =
    concat!(include_str!("../../shaders/common.wgsl"), include_str!("../../shaders/integrate.wgsl"));
/// The accumulate pass's source, after the shared declarations.
pub const ACCUMULATE_WGSL: &str =
    concat!(include_str!("../../shaders/common.wgsl"), include_str!("../../shaders/accumulate.wgsl"));
/// Longest Welch segment the accumulate pass transforms in workgroup memory (`2 × MAX_HALF`
/// in the shader): 16 KiB of complex f32, the least every adapter offers.
pub const MAX_SEGMENT_SAMPLES: usize = 4096;
/// Invocations per workgroup of the integrate pass unless set otherwise (its `WORKGROUP_SIZE`
/// override; `ridesweep bench --workgroups` measures others). The accumulate pass's
/// cooperative FFT is written for its own fixed 64.
pub(crate) const DEFAULT_WORKGROUP_SIZE: u32 = 64;
/// Bytes of the integrate pass's model uniform (`MODELS_VEC4S` × 16 in the shader): 64 KiB,
/// the least uniform binding every adapter offers.
pub const MODELS_UNIFORM_BYTES: usize = 1 << 16;
/// Most design points of a rigid seat a batch may hold for its models to be read from the
/// uniform; a batch of more reads them from storage ([`integrate_source`]).
pub const MAX_UNIFORM_MODELS: usize = uniform_models::<N_DOF>();

/// Most design points of `D` DOFs the model uniform holds.
pub const fn uniform_models<const D: usize>() -> usize {
    MODELS_UNIFORM_BYTES / std::mem::size_of::<ModelCoeffs<f32, D>>()
}
/// The integrate pass's model binding as written, a uniform, and as compiled for a batch of more
/// design points than it holds: read-only storage of the same words, read the same way.
const MODELS_AS_UNIFORM: &str = "var<uniform> models: array<vec4<u32>, MODELS_VEC4S>;";
const MODELS_AS_STORAGE: &str = "var<storage, read> models: array<vec4<u32>>;";

/// Whether a batch of `models` design points of `D` DOFs reads them from the model uniform.
fn models_in_uniform<const D: usize>(models: usize) -> bool {
    models <= uniform_models::<D>()
}

/// Each member of `ModelCoeffs<f32, D>` by name, with its byte offset, in declaration order
/// (the shader's struct and its uniform word offsets are held to these).
pub fn model_coeffs_members<const D: usize>() -> Vec<(String, u32)> {
    macro_rules! members {
        ($($field:ident),*) => {
            vec![$((stringify!($field).to_string(), std::mem::offset_of!(ModelCoeffs<f32, D>, $field) as u32)),*]
        };
    }
    members!(
        gain,
        kc,
        tyre_k,
        tyre_c,
        axis_terms,
        sickness_terms,
        axis_term_count,
        pitch_load,
        static_load,
        corner_lever,
        corner_track,
        jounce_travel,
        rebound_travel,
        jounce_stop_rate,
        jounce_stop_progression,
        rebound_stop_rate,
        rebound_stop_progression,
        damper_asymmetry,
        unilateral_tyre,
        seat_mount_lever,
        seat_mount_track,
        seat_stop_travel,
        seat_stop_rate,
        seat_stop_progression,
        seat_friction,
        seat_friction_slope
    )
}

/// The word offset of each member of `ModelCoeffs<f32, D>` by the name of its shader constant
/// (`MODEL_GAIN` …), and the words of one model (`MODEL_WORDS`).
fn model_word_offsets<const D: usize>() -> Vec<(String, usize)> {
    let words = std::mem::size_of::<ModelCoeffs<f32, D>>() as u32;
    model_coeffs_members::<D>()
        .into_iter()
        .chain([("words".to_string(), words)])
        .map(|(name, bytes)| (format!("MODEL_{}", name.to_uppercase()), bytes as usize / 4))
        .collect()
}

/// The integrate pass for a batch of `models` design points of `D` DOFs. The shader as written
/// is the rigid seat's; for another DOF count its `N_DOF` and its model word offsets are
/// rewritten from the layout (every `MODEL_*` constant must be one of the layout's).
pub fn integrate_source<const D: usize>(models: usize) -> std::borrow::Cow<'static, str> {
    let mut source: std::borrow::Cow<'static, str> = INTEGRATE_WGSL.into();
    if D != N_DOF {
        let offsets = model_word_offsets::<D>();
        let rewrite = |line: &str| -> String {
            let Some(name) = line.strip_prefix("const ").and_then(|l| l.split(':').next()) else {
                return line.to_string();
            };
            let value = match name {
                "N_DOF" => Some(D),
                _ if name.starts_with("MODEL_") => {
                    let found = offsets.iter().find(|(n, _)| n == name);
                    Some(found.unwrap_or_else(|| panic!("shader constant {name} is no member of ModelCoeffs")).1)
                }
                _ => None,
            };
            value.map_or_else(|| line.to_string(), |v| format!("const {name}: u32 = {v}u;"))
        };
        source = source.lines().map(rewrite).collect::<Vec<_>>().join("\n").into();
    }
    if !models_in_uniform::<D>(models) {
        source = source.replace(MODELS_AS_UNIFORM, MODELS_AS_STORAGE).into();
    }
    source
}

/// Bytes of the integrate pass's filter uniform (`FILTERS_VEC4S` × 16): the filter bank
/// rounded up to whole 16-byte rows.
pub const FILTERS_UNIFORM_BYTES: usize = std::mem::size_of::<FilterBank<f32>>().div_ceil(16) * 16;
/// Steps per dispatch on a software adapter, with room under lavapipe's loop cap (the loops of
/// twelve weighted channels are not all unrolled there).
pub(crate) const SOFTWARE_DISPATCH_STEPS: u32 = 100;

/// An adapter, its device and the compiled pipeline.
pub struct GpuContext {
    pub(crate) device: wgpu::Device,
    pub(crate) queue: wgpu::Queue,
    /// The integrate pass of a rigid seat with its models in a uniform; the others (in storage,
    /// for a batch of more than [`MAX_UNIFORM_MODELS`] design points, and a suspension seat's),
    /// compiled the first time a batch needs them: `integrate_pass`.
    integrate: Pass,
    integrate_variants: [std::sync::OnceLock<Pass>; 3],
    /// Invocations per workgroup the integrate pass was compiled with.
    workgroup_size: u32,
    accumulate: Pass,
    pub(crate) info: wgpu::AdapterInfo,
    pub(crate) limits: wgpu::Limits,
    /// Most steps one dispatch advances: software rasterisers cap the iterations of loops
    /// they do not unroll (lavapipe: 65 535 per dispatch).
    pub(crate) max_dispatch_steps: u32,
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

/// Why this machine cannot have a hardware GPU that a Vulkan, Metal or DX12 driver could
/// open, or None where it may: on Linux a hardware GPU has a device node (`/dev/dri/renderD*`
/// for Mesa and AMD, `/dev/nvidia*` for NVIDIA's driver, `/dev/dxg` under WSL). Where there is
/// none, a context that refuses software adapters needs no adapter probe, which costs about
/// 100 ms where a software driver is installed (lavapipe initialises LLVM).
fn no_hardware_gpu() -> Option<&'static str> {
    if !cfg!(target_os = "linux") {
        return None;
    }
    let render_node = std::fs::read_dir("/dev/dri")
        .map(|d| d.flatten().any(|e| e.file_name().to_string_lossy().starts_with("renderD")))
        .unwrap_or(false);
    let other = ["/dev/nvidia0", "/dev/nvidiactl", "/dev/dxg"].iter().any(|p| std::path::Path::new(p).exists());
    (!render_node && !other).then_some("no GPU device node (/dev/dri/renderD*, /dev/nvidia*, /dev/dxg)")
}

impl GpuContext {
    /// Pick the best adapter: a hardware GPU first; a software adapter (lavapipe, device type
    /// Cpu) only with `allow_software`. Backends follow `WGPU_BACKEND` (default: Vulkan, Metal,
    /// DX12).
    pub fn new(allow_software: bool) -> Result<Self> {
        if let Some(reason) = no_hardware_gpu().filter(|_| !allow_software) {
            return Err(Error::input(reason));
        }
        let mut desc = wgpu::InstanceDescriptor::new_without_display_handle();
        desc.backends = wgpu::Backends::from_env().unwrap_or(wgpu::Backends::PRIMARY);
        let instance = wgpu::Instance::new(desc);
        let mut adapters = pollster::block_on(instance.enumerate_adapters(wgpu::Backends::all()));
        adapters.sort_by_key(|a| rank(a.get_info().device_type));
        let Some(adapter) = adapters.into_iter().next() else {
            return Err(Error::input(
                "no GPU adapter found (install a Vulkan driver; on a machine without a GPU, \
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
        let (integrate, accumulate) = compiled(&device, &info, || {
            // Bindings in shader order: uniforms, then read-only storage, then read-write storage.
            let integrate = compile_integrate::<N_DOF>(&device, 1, DEFAULT_WORKGROUP_SIZE);
            (integrate, Pass::new(&device, "accumulate", ACCUMULATE_WGSL, [1, 4, 4], &[], None))
        })?;
        let max_dispatch_steps =
            if info.device_type == wgpu::DeviceType::Cpu { SOFTWARE_DISPATCH_STEPS } else { u32::MAX };
        Ok(GpuContext {
            device,
            queue,
            integrate,
            integrate_variants: Default::default(),
            workgroup_size: DEFAULT_WORKGROUP_SIZE,
            accumulate,
            info,
            limits,
            max_dispatch_steps,
        })
    }

    /// The integrate pass for a batch of `models` design points of `D` DOFs.
    fn integrate_pass<const D: usize>(&self, models: usize) -> Result<&Pass> {
        let in_uniform = models_in_uniform::<D>(models);
        let variant = match (D == N_DOF, in_uniform) {
            (true, true) => return Ok(&self.integrate),
            (true, false) => 0,
            (false, true) => 1,
            (false, false) => 2,
        };
        let slot = &self.integrate_variants[variant];
        if let Some(pass) = slot.get() {
            return Ok(pass);
        }
        let size = self.workgroup_size;
        let pass = compiled(&self.device, &self.info, || compile_integrate::<D>(&self.device, models, size))?;
        Ok(slot.get_or_init(|| pass))
    }

    /// Invocations per workgroup of the integrate pass.
    pub(crate) fn workgroup_size(&self) -> u32 {
        self.workgroup_size
    }

    /// Recompile the integrate pass with `size` invocations per workgroup.
    pub(crate) fn set_workgroup_size(&mut self, size: u32) -> Result<()> {
        let l = &self.limits;
        let most = l.max_compute_invocations_per_workgroup.min(l.max_compute_workgroup_size_x);
        if size == 0 || size > most {
            return Err(Error::input(format!(
                "workgroup size {size}: expected 1 to {most} invocations (the limit of {})",
                self.info.name
            )));
        }
        self.integrate = compiled(&self.device, &self.info, || compile_integrate::<N_DOF>(&self.device, 1, size))?;
        self.integrate_variants = Default::default();
        self.workgroup_size = size;
        Ok(())
    }

    pub(crate) fn is_software(&self) -> bool {
        self.info.device_type == wgpu::DeviceType::Cpu
    }

    /// "name (backend, device type, driver)".
    pub(crate) fn describe(&self) -> String {
        let i = &self.info;
        let driver = if i.driver.is_empty() { String::new() } else { format!(", {} {}", i.driver, i.driver_info) };
        format!("{} ({:?}, {:?}{driver})", i.name, i.backend, i.device_type)
    }

    /// Largest buffer one storage binding may hold (bytes).
    pub(crate) fn max_binding_bytes(&self) -> u64 {
        self.limits.max_storage_buffer_binding_size.min(self.limits.max_buffer_size)
    }
}

/// What `build` compiles, or the validation error it raised on `adapter`.
fn compiled<T>(device: &wgpu::Device, adapter: &wgpu::AdapterInfo, build: impl FnOnce() -> T) -> Result<T> {
    let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
    let built = build();
    match pollster::block_on(scope.pop()) {
        Some(e) => Err(Error::failed(format!("the shaders do not compile on {}: {e}", adapter.name))),
        None => Ok(built),
    }
}

/// The integrate pass for a batch of `models` design points of `D` DOFs, `size` invocations
/// per workgroup.
fn compile_integrate<const D: usize>(device: &wgpu::Device, models: usize, size: u32) -> Pass {
    let uniforms = if models_in_uniform::<D>(models) { 3 } else { 2 };
    let counts = [uniforms, 6 - uniforms, 3];
    let window = Some(std::mem::size_of::<ChunkInfo>() as u64);
    let source = integrate_source::<D>(models);
    Pass::new(device, "integrate", &source, counts, &[("WORKGROUP_SIZE", size as f64)], window)
}

/// One compute pipeline: its uniforms first, then its read-only, then its read-write storage.
struct Pass {
    pipeline: wgpu::ComputePipeline,
    layout: wgpu::BindGroupLayout,
    /// Bytes of binding 0 where it is a window at a dynamic offset (the integrate pass's
    /// chunk slices, all recorded into one submission).
    dynamic_window: Option<u64>,
}

impl Pass {
    /// `counts`: how many uniform, read-only and read-write bindings, in that order;
    /// `constants`: values of the shader's overrides; `dynamic_window`: see [`Pass`].
    fn new(
        device: &wgpu::Device,
        name: &str,
        source: &str,
        counts: [u32; 3],
        constants: &[(&str, f64)],
        dynamic_window: Option<u64>,
    ) -> Self {
        let [uniforms, read_only, read_write] = counts;
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some(name),
            source: wgpu::ShaderSource::Wgsl(source.into()),
        });
        let entries: Vec<wgpu::BindGroupLayoutEntry> = (0..uniforms + read_only + read_write)
            .map(|binding| wgpu::BindGroupLayoutEntry {
                binding,
                visibility: wgpu::ShaderStages::COMPUTE,
                ty: wgpu::BindingType::Buffer {
                    ty: match binding {
                        b if b < uniforms => wgpu::BufferBindingType::Uniform,
                        b if b < uniforms + read_only => wgpu::BufferBindingType::Storage { read_only: true },
                        _ => wgpu::BufferBindingType::Storage { read_only: false },
                    },
                    has_dynamic_offset: binding == 0 && dynamic_window.is_some(),
                    min_binding_size: None,
                },
                count: None,
            })
            .collect();
        let layout =
            device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor { label: Some(name), entries: &entries });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some(name),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let entry = format!("{name}_main");
        let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some(&entry),
            layout: Some(&pipeline_layout),
            module: &module,
            entry_point: Some(&entry),
            compilation_options: wgpu::PipelineCompilationOptions { constants, ..Default::default() },
            cache: None,
        });
        Pass { pipeline, layout, dynamic_window }
    }

    fn bind(&self, device: &wgpu::Device, buffers: &[&wgpu::Buffer]) -> wgpu::BindGroup {
        let entries: Vec<wgpu::BindGroupEntry> = buffers
            .iter()
            .enumerate()
            .map(|(i, b)| {
                let resource = match self.dynamic_window {
                    Some(bytes) if i == 0 => wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                        buffer: b,
                        offset: 0,
                        size: std::num::NonZeroU64::new(bytes),
                    }),
                    _ => b.as_entire_binding(),
                };
                wgpu::BindGroupEntry { binding: i as u32, resource }
            })
            .collect();
        device.create_bind_group(&wgpu::BindGroupDescriptor { label: None, layout: &self.layout, entries: &entries })
    }

    /// One dispatch of `groups` per dynamic offset of binding 0 (or one without, where it has
    /// none), in one compute pass.
    fn dispatch(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        bind_group: &wgpu::BindGroup,
        groups: (u32, u32),
        offsets: &[u32],
    ) {
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor { label: None, timestamp_writes: None });
        pass.set_pipeline(&self.pipeline);
        if offsets.is_empty() {
            pass.set_bind_group(0, bind_group, &[]);
            pass.dispatch_workgroups(groups.0, groups.1, 1);
        }
        for &offset in offsets {
            pass.set_bind_group(0, bind_group, &[offset]);
            pass.dispatch_workgroups(groups.0, groups.1, 1);
        }
    }
}

/// The Welch window, then e^(−2πik/nperseg) for k = 0..=nperseg/2 as (re, im): computed in
/// f64, rounded once (the accumulate pass's `tables`).
pub fn spectrum_tables(welch: &Welch) -> Vec<f32> {
    let n = welch.nperseg();
    let mut out: Vec<f32> = welch.window().iter().map(|&w| w as f32).collect();
    for k in 0..=n / 2 {
        let angle = -2.0 * std::f64::consts::PI * k as f64 / n as f64;
        out.extend([angle.cos() as f32, angle.sin() as f32]);
    }
    out
}

/// Where the GPU path's time goes.
#[derive(Debug, Clone, Copy, Default, serde::Serialize)]
pub struct GpuTimings {
    /// Waiting for the device: for the chunk before the one just submitted, and for the last (s).
    pub(crate) kernel_s: f64,
    /// Reading the rides' totals back (s).
    pub(crate) transfer_s: f64,
    /// Buffer creation and initial uploads (s).
    pub(crate) setup_s: f64,
    /// Bytes read back from the device (the rides' totals, checkpoints and PSD sums).
    pub readback_bytes: u64,
    /// Road bytes written to the device ring by ring, chunk by chunk.
    pub(crate) road_upload_bytes: u64,
    /// Command buffers the chunks were submitted in: one each, whatever the dispatch slices.
    pub chunk_submissions: u64,
    /// CPU time the calling thread spent inside device waits (s): a software adapter spins
    /// there; a hardware driver sleeps.
    pub(crate) wait_cpu_s: f64,
}

/// One batch resident on the device.
pub struct GpuIntegrator<'a> {
    ctx: &'a GpuContext,
    integrate: &'a Pass,
    integrate_group: wgpu::BindGroup,
    /// The integrate pass's bindings after the chunk's (its bind group is rebuilt with them
    /// when the chunk buffer grows).
    integrate_buffers: [wgpu::Buffer; 8],
    accumulate_group: wgpu::BindGroup,
    /// One [`ChunkInfo`] per dispatch slice of a chunk, `chunk_stride` bytes apart (the
    /// adapter's uniform offset alignment).
    chunk_buf: wgpu::Buffer,
    chunk_stride: u64,
    cursor_buf: wgpu::Buffer,
    state_buf: wgpu::Buffer,
    accum_buf: wgpu::Buffer,
    slow_buf: wgpu::Buffer,
    road_buf: wgpu::Buffer,
    ride_buf: wgpu::Buffer,
    ckpt_buf: wgpu::Buffer,
    psd_buf: wgpu::Buffer,
    info: AccumulateInfo,
    bins: [BinRange; N_SEG],
    n: usize,
    groups: (u32, u32),
    /// The last chunk submitted; the host waits for it before submitting the one after next.
    in_flight: Option<wgpu::SubmissionIndex>,
    /// Thread CPU inside waits so far (waits borrow `self` shared; folded into `timings`).
    wait_cpu_s: std::cell::Cell<f64>,
    pub(crate) timings: GpuTimings,
}

/// The road the integrate pass reads: given whole, or rings of this many samples in all that
/// [`GpuIntegrator::write_road`] fills chunk by chunk.
pub enum RoadBuffer<'r> {
    /// The whole road, uploaded once.
    Whole(&'r [[f32; 4]]),
    /// Rings of this many samples, written chunk by chunk.
    Rings(usize),
}

/// What a storage buffer starts as.
enum Init<'b> {
    Bytes(&'b [u8]),
    /// `n` zero bytes: wgpu zero-fills a new buffer itself (WebGPU requires it), so nothing
    /// is allocated or copied on the host.
    Zeros(usize),
}

fn storage(ctx: &GpuContext, label: &str, init: Init, writable: bool) -> Result<wgpu::Buffer> {
    let len = match init {
        Init::Bytes(b) => b.len(),
        Init::Zeros(n) => n,
    };
    if len as u64 > ctx.max_binding_bytes() {
        return Err(Error::failed(format!(
            "GPU buffer `{label}` needs {} MiB, more than the adapter's {} MiB per binding",
            len >> 20,
            ctx.max_binding_bytes() >> 20
        )));
    }
    let usage = wgpu::BufferUsages::STORAGE
        | wgpu::BufferUsages::COPY_DST
        | if writable { wgpu::BufferUsages::COPY_SRC } else { wgpu::BufferUsages::empty() };
    Ok(match init {
        Init::Bytes(contents) if !contents.is_empty() => {
            ctx.device.create_buffer_init(&wgpu::util::BufferInitDescriptor { label: Some(label), contents, usage })
        }
        // A zero-sized binding is invalid: keep at least one word.
        _ => ctx.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size: (len as u64).max(16),
            usage,
            mapped_at_creation: false,
        }),
    })
}

/// A uniform buffer of `size` bytes the queue writes.
fn uniform(ctx: &GpuContext, label: &str, size: u64) -> wgpu::Buffer {
    ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size,
        usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    })
}

/// A uniform buffer of `size` bytes that starts with `contents` (zeros after them).
fn uniform_init(ctx: &GpuContext, label: &str, contents: &[u8], size: usize) -> Result<wgpu::Buffer> {
    if contents.len() > size {
        return Err(Error::failed(format!("GPU uniform `{label}`: {} bytes do not fit its {size}", contents.len())));
    }
    let mut bytes = contents.to_vec();
    bytes.resize(size, 0);
    Ok(ctx.device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some(label),
        contents: &bytes,
        usage: wgpu::BufferUsages::UNIFORM,
    }))
}

fn staging(ctx: &GpuContext, label: &str, size: u64) -> wgpu::Buffer {
    ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size: size.max(16),
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    })
}

/// Bytes between the chunk buffer's slices: a [`ChunkInfo`] rounded up to the adapter's
/// uniform offset alignment.
fn chunk_stride(ctx: &GpuContext) -> u64 {
    let align = ctx.limits.min_uniform_buffer_offset_alignment.max(1) as u64;
    (std::mem::size_of::<ChunkInfo>() as u64).div_ceil(align) * align
}

fn bind_integrate(ctx: &GpuContext, pass: &Pass, chunk: &wgpu::Buffer, rest: &[wgpu::Buffer; 8]) -> wgpu::BindGroup {
    let buffers: Vec<&wgpu::Buffer> = std::iter::once(chunk).chain(rest).collect();
    pass.bind(&ctx.device, &buffers)
}

/// A 2-D dispatch grid of at least `n` workgroups (one dimension is capped by the adapter).
fn grid(ctx: &GpuContext, n: u32) -> (u32, u32) {
    let x = n.max(1).min(ctx.limits.max_compute_workgroups_per_dimension);
    (x, n.max(1).div_ceil(x))
}

impl<'a> GpuIntegrator<'a> {
    /// `info` sizes the rides' buffers (its row width is set here), `bins` are the PSD bins
    /// each channel keeps; `tables` are [`spectrum_tables`] of the plan's Welch estimator.
    #[allow(clippy::too_many_arguments)]
    pub fn new<const D: usize>(
        ctx: &'a GpuContext,
        filters: &FilterBank<f32>,
        models: &[ModelCoeffs<f32, D>],
        scenarios: &[ScenarioParams<f32>],
        road: RoadBuffer<'_>,
        states: &[ScenarioState<f32, D>],
        info: AccumulateInfo,
        bins: &[BinRange; N_SEG],
        tables: &[f32],
    ) -> Result<Self> {
        let started = Instant::now();
        let n = scenarios.len();
        if info.nperseg as usize > MAX_SEGMENT_SAMPLES {
            return Err(Error::input(format!(
                "the GPU path transforms Welch segments of at most {MAX_SEGMENT_SAMPLES} samples; \
                 output.psd_resolution_hz asks for {} (use a coarser resolution or --backend cpu)",
                info.nperseg
            )));
        }
        let groups = grid(ctx, n as u32);
        let info = AccumulateInfo { row_width: groups.0, ..info };
        let slow_len = n * info.slow_capacity as usize * N_SEG;
        let scope = ctx.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let chunk_stride = chunk_stride(ctx);
        let chunk_buf = uniform(ctx, "chunk", chunk_stride);
        let info_buf = uniform(ctx, "accumulate info", std::mem::size_of::<AccumulateInfo>() as u64);
        ctx.queue.write_buffer(&info_buf, 0, bytemuck::bytes_of(&info));
        let filters_buf = uniform_init(ctx, "filters", bytemuck::bytes_of(filters), FILTERS_UNIFORM_BYTES)?;
        let integrate = ctx.integrate_pass::<D>(models.len())?;
        let models_buf = if models_in_uniform::<D>(models.len()) {
            uniform_init(ctx, "models", bytemuck::cast_slice(models), MODELS_UNIFORM_BYTES)?
        } else {
            storage(ctx, "models", Init::Bytes(bytemuck::cast_slice(models)), false)?
        };
        let scenarios_buf = storage(ctx, "scenarios", Init::Bytes(bytemuck::cast_slice(scenarios)), false)?;
        let cursor_buf = storage(ctx, "cursors", Init::Zeros(n * std::mem::size_of::<Cursor<f32>>()), false)?;
        let road_init = match road {
            RoadBuffer::Whole(samples) => Init::Bytes(bytemuck::cast_slice(samples)),
            RoadBuffer::Rings(samples) => Init::Zeros(samples * std::mem::size_of::<[f32; 4]>()),
        };
        let road_buf = storage(ctx, "road", road_init, false)?;
        let state_buf = storage(ctx, "states", Init::Bytes(bytemuck::cast_slice(states)), true)?;
        let accum_buf = storage(ctx, "accums", Init::Zeros(n * std::mem::size_of::<ChunkAccum<f32>>()), true)?;
        let slow_buf = storage(ctx, "slow_out", Init::Zeros(slow_len * 4), true)?;
        let tables_buf = storage(ctx, "tables", Init::Bytes(bytemuck::cast_slice(tables)), false)?;
        let bins_buf = storage(ctx, "bins", Init::Bytes(bytemuck::cast_slice(bins)), false)?;
        let ring_buf = storage(ctx, "ring", Init::Zeros(n * info.ring_per_scenario() * 4), true)?;
        let ride_buf = storage(ctx, "rides", Init::Zeros(n * std::mem::size_of::<RideSums<f32>>()), true)?;
        let ckpt_buf = storage(ctx, "ckpt_sums", Init::Zeros(n * info.ckpts_per_scenario() * 8), true)?;
        let psd_buf = storage(ctx, "psd", Init::Zeros(2 * n * info.bins_per_scenario() * 4), true)?;
        let integrate_buffers = [
            filters_buf,
            models_buf,
            scenarios_buf,
            cursor_buf.clone(),
            road_buf.clone(),
            state_buf.clone(),
            accum_buf.clone(),
            slow_buf.clone(),
        ];
        let integrate_group = bind_integrate(ctx, integrate, &chunk_buf, &integrate_buffers);
        let accumulate_group = ctx.accumulate.bind(
            &ctx.device,
            &[&info_buf, &tables_buf, &bins_buf, &accum_buf, &slow_buf, &ring_buf, &ride_buf, &ckpt_buf, &psd_buf],
        );
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(Error::failed(format!("GPU buffers: {e}")));
        }
        Ok(GpuIntegrator {
            ctx,
            integrate,
            integrate_group,
            integrate_buffers,
            accumulate_group,
            chunk_buf,
            chunk_stride,
            cursor_buf,
            state_buf,
            accum_buf,
            slow_buf,
            road_buf,
            ride_buf,
            ckpt_buf,
            psd_buf,
            info,
            bins: *bins,
            n,
            groups,
            in_flight: None,
            wait_cpu_s: std::cell::Cell::new(0.0),
            timings: GpuTimings { setup_s: started.elapsed().as_secs_f64(), ..Default::default() },
        })
    }

    /// Write road samples from sample `at` of the road buffer (before the chunk that reads
    /// them is advanced; the queue orders the write after the chunks already submitted).
    pub(crate) fn write_road(&mut self, at: usize, samples: &[[f32; 4]]) {
        let bytes: &[u8] = bytemuck::cast_slice(samples);
        self.ctx.queue.write_buffer(&self.road_buf, (at * std::mem::size_of::<[f32; 4]>()) as u64, bytes);
        self.timings.road_upload_bytes += bytes.len() as u64;
    }

    /// Copy the scenarios' states back (tests compare them with the CPU twin's).
    pub fn read_states<const D: usize>(&self) -> Result<Vec<ScenarioState<f32, D>>> {
        let mut out = vec![ScenarioState::zeroed(); self.n];
        self.read(&self.state_buf, &mut out)?;
        Ok(out)
    }

    /// Copy the last chunk's sums and slow samples back (tests compare them with the twin's).
    pub fn read_chunk(&self) -> Result<(Vec<ChunkAccum<f32>>, Vec<f32>)> {
        let mut accums = vec![ChunkAccum::zeroed(); self.n];
        let mut slow = vec![0.0f32; self.n * self.info.slow_capacity as usize * N_SEG];
        self.read(&self.accum_buf, &mut accums)?;
        self.read(&self.slow_buf, &mut slow)?;
        Ok((accums, slow))
    }

    fn wait_for(&self, submission: Option<wgpu::SubmissionIndex>) -> Result<()> {
        let cpu = thread_cpu_s();
        let done = self
            .ctx
            .device
            .poll(wgpu::PollType::Wait { submission_index: submission, timeout: Some(Duration::from_secs(600)) })
            .map(|_| ())
            .map_err(|e| Error::failed(format!("GPU: {e}")));
        if let (Some(after), Some(before)) = (thread_cpu_s(), cpu) {
            self.wait_cpu_s.set(self.wait_cpu_s.get() + after - before);
        }
        done
    }

    /// Copy the first `size_of_val(out)` bytes of `buffer` into `out`, through a staging buffer.
    fn read<T: bytemuck::Pod>(&self, buffer: &wgpu::Buffer, out: &mut [T]) -> Result<()> {
        let bytes = std::mem::size_of_val(out) as u64;
        if bytes == 0 {
            return Ok(());
        }
        let staging = staging(self.ctx, "staging", bytes);
        let mut encoder =
            self.ctx.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("read") });
        encoder.copy_buffer_to_buffer(buffer, 0, &staging, 0, bytes);
        self.ctx.queue.submit([encoder.finish()]);
        let slice = staging.slice(..bytes);
        let (tx, rx) = std::sync::mpsc::channel();
        slice.map_async(wgpu::MapMode::Read, move |r| {
            let _ = tx.send(r);
        });
        self.wait_for(None)?;
        rx.recv()
            .map_err(|_| Error::failed("GPU: mapping was dropped"))?
            .map_err(|e| Error::failed(format!("GPU: cannot map the results: {e}")))?;
        let view = slice.get_mapped_range().map_err(|e| Error::failed(format!("GPU: {e}")))?;
        out.copy_from_slice(bytemuck::cast_slice(&view));
        Ok(())
    }
}

impl Integrator<f32> for GpuIntegrator<'_> {
    fn advance(&mut self, chunk: &ChunkInfo, cursors: &[Cursor<f32>]) -> Result<()> {
        let ctx = self.ctx;
        if chunk.steps == 0 {
            return Ok(());
        }
        let size = ctx.workgroup_size;
        let integrate_groups = grid(ctx, (self.n as u32).div_ceil(size));
        ctx.queue.write_buffer(&self.cursor_buf, 0, bytemuck::cast_slice(cursors));
        // The chunk's slices (several only where a software adapter caps a dispatch's loop)
        // as one submission: one ChunkInfo per slice at its own dynamic offset.
        let slice = ctx.max_dispatch_steps.max(1);
        let slots = chunk.steps.div_ceil(slice);
        if slots as u64 * self.chunk_stride > self.chunk_buf.size() {
            self.chunk_buf = uniform(ctx, "chunk", slots as u64 * self.chunk_stride);
            self.integrate_group = bind_integrate(ctx, self.integrate, &self.chunk_buf, &self.integrate_buffers);
        }
        let stride = self.chunk_stride as usize;
        let mut infos = vec![0u8; slots as usize * stride];
        for (k, window) in infos.chunks_exact_mut(stride).enumerate() {
            let first_step = k as u32 * slice;
            let steps = slice.min(chunk.steps - first_step);
            let info = ChunkInfo { row_width: integrate_groups.0 * size, first_step, steps, ..*chunk };
            window[..std::mem::size_of::<ChunkInfo>()].copy_from_slice(bytemuck::bytes_of(&info));
        }
        ctx.queue.write_buffer(&self.chunk_buf, 0, &infos);
        let offsets: Vec<u32> = (0..slots).map(|k| k * self.chunk_stride as u32).collect();
        let mut encoder = ctx.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("chunk") });
        self.integrate.dispatch(&mut encoder, &self.integrate_group, integrate_groups, &offsets);
        ctx.accumulate.dispatch(&mut encoder, &self.accumulate_group, self.groups, &[]);
        let submitted = ctx.queue.submit([encoder.finish()]);
        self.timings.chunk_submissions += 1;
        // Keep at most two chunks queued: the host records the next while this one runs.
        let t0 = Instant::now();
        if let Some(previous) = self.in_flight.replace(submitted) {
            self.wait_for(Some(previous))?;
        }
        self.timings.kernel_s += t0.elapsed().as_secs_f64();
        Ok(())
    }

    fn totals(&mut self) -> Result<Vec<RideTotals>> {
        let t0 = Instant::now();
        let last = self.in_flight.take();
        self.wait_for(last)?;
        let t1 = Instant::now();
        let info = self.info;
        let mut rides = vec![RideSums::<f32>::zeroed(); self.n];
        let mut ckpts = vec![Pair::<f32>::default(); self.n * info.ckpts_per_scenario()];
        let mut psd_hi = vec![0.0f32; self.n * info.bins_per_scenario()];
        self.read(&self.ride_buf, &mut rides)?;
        self.read(&self.ckpt_buf, &mut ckpts)?;
        self.read(&self.psd_buf, &mut psd_hi)?;
        self.timings.kernel_s += (t1 - t0).as_secs_f64();
        self.timings.transfer_s += t1.elapsed().as_secs_f64();
        self.timings.wait_cpu_s = self.wait_cpu_s.get();
        self.timings.readback_bytes += (std::mem::size_of_val(rides.as_slice())
            + std::mem::size_of_val(ckpts.as_slice())
            + psd_hi.len() * 4) as u64;
        Ok(ride_totals(&info, &self.bins, &rides, &ckpts, &psd_hi))
    }
}
