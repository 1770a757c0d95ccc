//! The device: a headless context that picks the best adapter, or an app's
//! own `wgpu::Device` and `Queue`. Opening one here is `async`; the
//! blocking `Gpu::headless` and `Gpu::wait` are in `super::blocking`
//! (native only).

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};

use super::RuntimeError;

/// Which graphics API to look for adapters on.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum Backend {
    /// Vulkan (Mesa lavapipe runs it on the CPU when there is no GPU).
    #[default]
    Vulkan,
    /// OpenGL / GLES.
    Gl,
    /// Metal (macOS).
    Metal,
    /// Direct3D 12 (Windows).
    Dx12,
    /// Whatever the platform offers.
    Any,
}

impl Backend {
    /// A browser has one backend, its WebGPU, whichever was asked for.
    #[cfg(target_arch = "wasm32")]
    fn backends(self) -> wgpu::Backends {
        wgpu::Backends::BROWSER_WEBGPU
    }

    #[cfg(not(target_arch = "wasm32"))]
    fn backends(self) -> wgpu::Backends {
        match self {
            Backend::Vulkan => wgpu::Backends::VULKAN,
            Backend::Gl => wgpu::Backends::GL,
            Backend::Metal => wgpu::Backends::METAL,
            Backend::Dx12 => wgpu::Backends::DX12,
            Backend::Any => wgpu::Backends::all(),
        }
    }
}

/// A device and queue to run effects on, with what is known about them.
#[derive(Clone)]
pub struct Gpu {
    device: wgpu::Device,
    queue: wgpu::Queue,
    /// `None` when the app handed us its device.
    adapter: Option<wgpu::AdapterInfo>,
    /// The first GPU error seen, kept so a run can fail with a message
    /// instead of a panic.
    errors: Arc<Mutex<Option<String>>>,
    /// Why the device was lost, once wgpu's device-lost callback has run.
    lost: Arc<Mutex<Option<String>>>,
    /// How many times a blocking form has waited for this device
    /// ([`Gpu::waits`]).
    waits: Arc<AtomicU64>,
}

impl std::fmt::Debug for Gpu {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Gpu")
            .field("adapter", &self.adapter_name())
            .finish()
    }
}

/// The best adapter: natively, every adapter of `backends` ranked by
/// [`rank`]; in a browser, which lists none, the one it offers for high
/// performance.
async fn pick_adapter(
    instance: &wgpu::Instance,
    backends: wgpu::Backends,
    surface: Option<&wgpu::Surface<'_>>,
) -> Option<wgpu::Adapter> {
    #[cfg(not(target_arch = "wasm32"))]
    {
        let mut adapters = instance.enumerate_adapters(backends).await;
        adapters.retain(|a| surface.is_none_or(|s| a.is_surface_supported(s)));
        adapters.sort_by_key(|a| rank(a.get_info().device_type));
        adapters.into_iter().next()
    }
    #[cfg(target_arch = "wasm32")]
    {
        let _ = backends;
        instance
            .request_adapter(&wgpu::RequestAdapterOptions {
                power_preference: wgpu::PowerPreference::HighPerformance,
                compatible_surface: surface,
                ..Default::default()
            })
            .await
            .ok()
    }
}

/// Prefer real GPUs, then virtual ones, then CPU rasterisers like lavapipe.
#[cfg(not(target_arch = "wasm32"))]
fn rank(t: wgpu::DeviceType) -> u8 {
    match t {
        wgpu::DeviceType::DiscreteGpu => 0,
        wgpu::DeviceType::IntegratedGpu => 1,
        wgpu::DeviceType::VirtualGpu => 2,
        wgpu::DeviceType::Cpu => 3,
        wgpu::DeviceType::Other => 4,
    }
}

impl Gpu {
    /// Opens the best adapter of `backend` with its full limits, without
    /// blocking (the blocking form is `Gpu::headless`, native only). The
    /// device gets the adapter's timestamp queries where it has them and
    /// no other optional feature.
    pub async fn request(backend: Backend) -> Result<Gpu, RuntimeError> {
        let mut desc = wgpu::InstanceDescriptor::new_without_display_handle();
        desc.backends = backend.backends();
        let instance = wgpu::Instance::new(desc);
        let Some(adapter) = pick_adapter(&instance, backend.backends(), None).await else {
            return Err(RuntimeError::NoAdapter {
                backend: format!("{backend:?}"),
            });
        };
        Gpu::open(adapter).await
    }

    /// Opens the best adapter of `instance` that can present to `surface`
    /// (a window's or a canvas's), with its full limits: the device a
    /// window draws with. `async` like [`Gpu::request`]; never blocks.
    pub async fn request_for_surface(
        instance: &wgpu::Instance,
        surface: &wgpu::Surface<'_>,
    ) -> Result<(Gpu, wgpu::Adapter), RuntimeError> {
        let Some(adapter) = pick_adapter(instance, wgpu::Backends::all(), Some(surface)).await
        else {
            return Err(RuntimeError::NoAdapter {
                backend: "window-capable".into(),
            });
        };
        Ok((Gpu::open(adapter.clone()).await?, adapter))
    }

    async fn open(adapter: wgpu::Adapter) -> Result<Gpu, RuntimeError> {
        let info = adapter.get_info();
        let limits = adapter.limits();
        let (device, queue) = adapter
            .request_device(&wgpu::DeviceDescriptor {
                label: Some("snowdrift"),
                // Timestamps where the adapter has them: `snowdrift bench`
                // times passes with them; nothing else writes one.
                required_features: adapter.features() & wgpu::Features::TIMESTAMP_QUERY,
                required_limits: limits,
                ..Default::default()
            })
            .await
            .map_err(|e| RuntimeError::Device {
                adapter: info.name.clone(),
                message: e.to_string(),
            })?;
        Ok(Gpu::wrap(device, queue, Some(info)))
    }

    /// Uses an app's own device and queue (its limits decide capacities).
    /// Installs snowdrift's uncaptured-error handler and device-lost
    /// callback on `device`; wgpu keeps one of each per device, so they
    /// replace any the app had set (read them with [`Gpu::check`] and
    /// [`Gpu::lost`]). Allocates nothing.
    pub fn from_device(device: wgpu::Device, queue: wgpu::Queue) -> Gpu {
        Gpu::wrap(device, queue, None)
    }

    /// Uses a device an engine owns and watches itself (Bevy's render
    /// device): installs no error handler or device-lost callback, so the
    /// engine's stay and report GPU errors their way, and [`Gpu::check`]
    /// sees none. Allocates nothing.
    pub fn shared(device: wgpu::Device, queue: wgpu::Queue) -> Gpu {
        Gpu {
            device,
            queue,
            adapter: None,
            errors: Arc::new(Mutex::new(None)),
            lost: Arc::new(Mutex::new(None)),
            waits: Arc::new(AtomicU64::new(0)),
        }
    }

    fn wrap(device: wgpu::Device, queue: wgpu::Queue, adapter: Option<wgpu::AdapterInfo>) -> Gpu {
        let errors = Arc::new(Mutex::new(None));
        let sink = errors.clone();
        device.on_uncaptured_error(Arc::new(move |e: wgpu::Error| {
            let mut slot = sink.lock().unwrap_or_else(|p| p.into_inner());
            slot.get_or_insert_with(|| e.to_string());
        }));
        let lost = Arc::new(Mutex::new(None));
        let sink = lost.clone();
        device.set_device_lost_callback(move |reason, message| {
            let mut slot = sink.lock().unwrap_or_else(|p| p.into_inner());
            let why = match reason {
                wgpu::DeviceLostReason::Destroyed => "the device was destroyed".to_string(),
                wgpu::DeviceLostReason::Unknown => "lost by the driver".to_string(),
            };
            slot.get_or_insert_with(|| {
                if message.is_empty() {
                    why
                } else {
                    format!("{why}: {message}")
                }
            });
        });
        Gpu {
            device,
            queue,
            adapter,
            errors,
            lost,
            waits: Arc::new(AtomicU64::new(0)),
        }
    }

    /// The device everything is created on (a cheap handle: clone it freely).
    pub fn device(&self) -> &wgpu::Device {
        &self.device
    }

    /// The queue everything is submitted to.
    pub fn queue(&self) -> &wgpu::Queue {
        &self.queue
    }

    /// The adapter's description; `None` for an app's own device
    /// ([`Gpu::from_device`]).
    pub fn adapter(&self) -> Option<&wgpu::AdapterInfo> {
        self.adapter.as_ref()
    }

    /// Why the device was lost, if wgpu has said it is (a driver reset, a
    /// removed GPU, or `device.destroy()`); `None` while it works.
    pub fn lost(&self) -> Option<String> {
        self.lost.lock().unwrap_or_else(|p| p.into_inner()).clone()
    }

    /// Whether the adapter runs on the CPU (lavapipe, llvmpipe, WARP): the
    /// sort fuses its passes in workgroup memory only on real GPUs.
    pub fn is_cpu(&self) -> bool {
        self.adapter
            .as_ref()
            .is_some_and(|i| i.device_type == wgpu::DeviceType::Cpu)
    }

    /// "name (backend, driver)" for `-v` and benchmark reports.
    pub fn adapter_name(&self) -> String {
        match &self.adapter {
            Some(i) => format!(
                "{} ({:?}, {:?}, {} {})",
                i.name, i.device_type, i.backend, i.driver, i.driver_info
            ),
            None => "the application's device".into(),
        }
    }

    /// How many times the runtime has blocked a thread to wait for this
    /// device (and its clones) since it opened: every wait goes through
    /// `blocking`'s one poll that waits, which counts it. The non-blocking
    /// forms never add to it, so an app can check that its frame loop
    /// never waits. (A driver may still block inside `queue.submit`:
    /// lavapipe lets one submission run at a time.)
    pub fn waits(&self) -> u64 {
        self.waits.load(Ordering::Relaxed)
    }

    /// Counts a wait (`blocking` calls it where it waits).
    #[cfg_attr(
        target_arch = "wasm32",
        allow(dead_code, reason = "no blocking forms in a browser")
    )]
    pub(super) fn count_wait(&self) {
        self.waits.fetch_add(1, Ordering::Relaxed);
    }

    /// Fails with the first GPU error seen since the device opened, or
    /// with [`RuntimeError::DeviceLost`] once the device is lost. Reads
    /// what the callbacks recorded: never polls or waits. The error is
    /// kept, so once one is seen every later check fails with it.
    pub fn check(&self) -> Result<(), RuntimeError> {
        if let Some(why) = self.lost() {
            return Err(RuntimeError::DeviceLost(why));
        }
        let slot = self.errors.lock().unwrap_or_else(|p| p.into_inner());
        match slot.as_ref() {
            Some(e) => Err(RuntimeError::Gpu(e.clone())),
            None => Ok(()),
        }
    }
}
