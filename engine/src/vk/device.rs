//! The one shared device owner: physical-device choice, the logical device, its queue and the
//! memory allocator. Every resource holds an `Arc<Gpu>`; `Gpu::drop` runs last.
use std::ffi::CStr;
use std::mem::ManuallyDrop;
use std::sync::{Arc, Mutex, MutexGuard};

use ash::{ext::debug_utils, vk};
use gpu_allocator::vulkan::{Allocator, AllocatorCreateDesc};

use super::deferred::{Deferred, Destroy};
use super::instance::{Instance, ValidationCounts};
use crate::error::{EngineError, Result};

/// How to create a [`Gpu`].
#[derive(Clone, Debug, Default)]
pub struct GpuDesc {
    /// Enable VK_LAYER_KHRONOS_validation (also on with `ANISOPHONG_VALIDATION=1`).
    pub validation: bool,
    /// Pick the first device whose name contains this substring (case-insensitive).
    pub device: Option<String>,
    /// The display of the windows to present to (the viewer); `None`: headless. With it the
    /// instance gets the surface extensions and the device VK_KHR_swapchain.
    pub display: Option<raw_window_handle::RawDisplayHandle>,
}

/// Optional device features, and whether the chosen device has them.
#[derive(Clone, Copy, Debug)]
pub struct Features {
    /// Geometry shaders (the footprint pipeline's geometry stage).
    pub geometry_shader: bool,
    /// Pipeline statistics queries.
    pub pipeline_statistics: bool,
    /// Sample-rate shading (the sample-shading mode).
    pub sample_rate_shading: bool,
    /// Stores and atomics in fragment shaders (the fragment counter of `COUNT_FRAGMENTS`).
    pub fragment_stores: bool,
    /// Relaxed interface matching between stages (Vulkan 1.3 maintenance4).
    pub maintenance4: bool,
    /// Timestamps are valid on the graphics queue (timestampValidBits > 0).
    pub timestamps: bool,
    /// Anisotropic texture filtering (samplerAnisotropy: `--texture-filter anisotropic`).
    pub sampler_anisotropy: bool,
}

/// The features `ANISOPHONG_MASK_FEATURES` can mask, by the names it takes.
pub const MASKABLE_FEATURES: &[&str] = &[
    "geometryShader",
    "pipelineStatisticsQuery",
    "timestamps",
    "sampleRateShading",
    "fragmentStoresAndAtomics",
    "samplerAnisotropy",
];

/// The features `ANISOPHONG_MASK_FEATURES` names (a comma-separated list of
/// [`MASKABLE_FEATURES`]), which the engine then treats as absent: how devices without them
/// are tested on one that has them. Empty without the variable; a name it cannot mask gets one
/// sentence.
pub fn feature_mask() -> Result<Vec<&'static str>> {
    let Ok(mask) = std::env::var("ANISOPHONG_MASK_FEATURES") else {
        return Ok(Vec::new());
    };
    mask.split(',')
        .map(str::trim)
        .filter(|n| !n.is_empty())
        .map(|name| {
            MASKABLE_FEATURES
                .iter()
                .find(|m| **m == name)
                .copied()
                .ok_or_else(|| {
                    EngineError::options(format!(
                        "ANISOPHONG_MASK_FEATURES names '{name}', which is not a feature it can \
                         mask; it takes {}",
                        MASKABLE_FEATURES.join(", ")
                    ))
                })
        })
        .collect()
}

impl Features {
    /// These features less the ones named in `mask` (the names `ANISOPHONG_MASK_FEATURES`
    /// takes: `vk::device::MASKABLE_FEATURES`).
    pub fn without(mut self, mask: &[&str]) -> Features {
        for name in mask {
            match *name {
                "geometryShader" => self.geometry_shader = false,
                "pipelineStatisticsQuery" => self.pipeline_statistics = false,
                "timestamps" => self.timestamps = false,
                "sampleRateShading" => self.sample_rate_shading = false,
                "fragmentStoresAndAtomics" => self.fragment_stores = false,
                "samplerAnisotropy" => self.sampler_anisotropy = false,
                _ => {}
            }
        }
        self
    }
}

/// What a physical device offers the engine: its features, its first graphics queue family
/// and that family's timestamp bits, and whether it has dynamic rendering and
/// synchronization2 (which the engine requires).
pub(crate) struct Offered {
    pub features: Features,
    pub graphics_family: Option<usize>,
    pub timestamp_bits: u32,
    pub dynamic_rendering: bool,
}

/// Read what `pd` offers.
pub(crate) fn offered(raw: &ash::Instance, pd: vk::PhysicalDevice) -> Offered {
    // SAFETY: `pd` belongs to `raw`; `f2` chains only a struct that lives across the call.
    let (families, base, f13) = unsafe {
        let families = raw.get_physical_device_queue_family_properties(pd);
        let mut f13 = vk::PhysicalDeviceVulkan13Features::default();
        let mut f2 = vk::PhysicalDeviceFeatures2::default().push_next(&mut f13);
        raw.get_physical_device_features2(pd, &mut f2);
        (families, f2.features, f13)
    };
    let graphics_family = families
        .iter()
        .position(|f| f.queue_flags.contains(vk::QueueFlags::GRAPHICS));
    let timestamp_bits = graphics_family.map_or(0, |g| families[g].timestamp_valid_bits);
    Offered {
        features: Features {
            maintenance4: f13.maintenance4 == vk::TRUE,
            geometry_shader: base.geometry_shader == vk::TRUE,
            pipeline_statistics: base.pipeline_statistics_query == vk::TRUE,
            sample_rate_shading: base.sample_rate_shading == vk::TRUE,
            fragment_stores: base.fragment_stores_and_atomics == vk::TRUE,
            timestamps: timestamp_bits > 0,
            sampler_anisotropy: base.sampler_anisotropy == vk::TRUE,
        },
        graphics_family,
        timestamp_bits,
        dynamic_rendering: f13.dynamic_rendering == vk::TRUE && f13.synchronization2 == vk::TRUE,
    }
}

/// Limits beyond `VkPhysicalDeviceLimits` that the engine sizes its buffers by.
#[derive(Clone, Copy, Debug)]
pub struct BufferLimits {
    /// The largest single allocation (Vulkan 1.1 maxMemoryAllocationSize).
    pub max_allocation: u64,
    /// The largest buffer (Vulkan 1.3 maxBufferSize).
    pub max_buffer: u64,
}

/// The one shared device owner: every Vulkan object holds an `Arc<Gpu>`.
pub struct Gpu {
    /// The logical device.
    pub(crate) device: ash::Device,
    /// The physical device.
    pub(crate) physical: vk::PhysicalDevice,
    /// The one queue, behind a lock: Vulkan requires queue access to be externally
    /// synchronised, and `Gpu` is shared between threads. Submit through `submit` or
    /// `with_queue`.
    queue: Mutex<vk::Queue>,
    /// The queue's family.
    pub(crate) queue_family: u32,
    /// The physical device's properties and limits.
    pub properties: vk::PhysicalDeviceProperties,
    /// The optional features the engine uses, as enabled.
    pub features: Features,
    /// The allocation and buffer size limits.
    pub(crate) buffer_limits: BufferLimits,
    /// The features `ANISOPHONG_MASK_FEATURES` took away (empty without it).
    pub masked: Vec<&'static str>,
    /// The device's name.
    pub name: String,
    /// Its driver's name and version.
    pub driver: String,
    /// VK_KHR_swapchain is enabled (a display was given and the device has it).
    pub(crate) presentation: bool,
    debug_utils: Option<debug_utils::Device>,
    /// The one pipeline cache every pipeline is created through (vk/pipeline_cache.rs: a
    /// file can fill it and keep it between runs).
    pipeline_cache: vk::PipelineCache,
    /// Destructions of dropped objects waiting for the submissions that may use them.
    deferred: Deferred,
    allocator: ManuallyDrop<Mutex<Allocator>>,
    // Dropped after `Gpu::drop` has destroyed the device (fields drop after the body).
    /// The instance (and the validation messenger).
    pub(crate) instance: Instance,
}

/// The driver's name and info, and the buffer limits, of a physical device.
pub(crate) fn driver_and_buffer_limits(
    raw: &ash::Instance,
    physical: vk::PhysicalDevice,
) -> (String, BufferLimits) {
    let mut driver = vk::PhysicalDeviceDriverProperties::default();
    let mut p11 = vk::PhysicalDeviceVulkan11Properties::default();
    let mut p13 = vk::PhysicalDeviceVulkan13Properties::default();
    let mut props2 = vk::PhysicalDeviceProperties2::default()
        .push_next(&mut driver)
        .push_next(&mut p11)
        .push_next(&mut p13);
    // SAFETY: `props2` chains only structs that live across the call; `physical` belongs to
    // `raw`.
    unsafe { raw.get_physical_device_properties2(physical, &mut props2) };
    let cstr = |s: Result<&CStr, _>| s.map(|s| s.to_string_lossy().into_owned());
    let name = format!(
        "{} {}",
        cstr(driver.driver_name_as_c_str()).unwrap_or_default(),
        cstr(driver.driver_info_as_c_str()).unwrap_or_default()
    )
    .trim()
    .to_string();
    let limits = BufferLimits {
        max_allocation: p11.max_memory_allocation_size,
        max_buffer: p13.max_buffer_size,
    };
    (name, limits)
}

fn device_type_rank(t: vk::PhysicalDeviceType) -> u32 {
    match t {
        vk::PhysicalDeviceType::DISCRETE_GPU => 0,
        vk::PhysicalDeviceType::INTEGRATED_GPU => 1,
        vk::PhysicalDeviceType::VIRTUAL_GPU => 2,
        vk::PhysicalDeviceType::CPU => 3,
        _ => 4,
    }
}

impl Gpu {
    /// Pick a device as `desc` says and create it.
    pub fn new(desc: &GpuDesc) -> Result<Arc<Gpu>> {
        let validation = desc.validation
            || std::env::var("ANISOPHONG_VALIDATION").is_ok_and(|v| v == "1" || v == "true");
        let instance = Instance::new(validation, desc.display)?;
        let raw = &instance.raw;
        let mask = feature_mask()?;
        let (physical, properties, name, queue_family, features) =
            choose_device(raw, desc.device.as_deref(), &mask)?;
        let (driver, buffer_limits) = driver_and_buffer_limits(raw, physical);
        let (device, presentation) = create_device(
            raw,
            (physical, queue_family),
            &features,
            desc.display.is_some(),
        )?;
        // SAFETY: family `queue_family`, index 0 was created with the device.
        let queue = unsafe { device.get_device_queue(queue_family, 0) };
        let pipeline_cache = match super::pipeline_cache::create(&device, &[]) {
            Ok(c) => c,
            Err(e) => {
                // SAFETY: nothing was made on the device yet.
                unsafe { device.destroy_device(None) };
                return Err(e);
            }
        };
        let deferred = match Deferred::new(&device) {
            Ok(d) => d,
            Err(e) => {
                // SAFETY: only the pipeline cache was made on the device.
                unsafe {
                    device.destroy_pipeline_cache(pipeline_cache, None);
                    device.destroy_device(None);
                }
                return Err(e);
            }
        };
        let allocator = Allocator::new(&AllocatorCreateDesc {
            instance: raw.clone(),
            device: device.clone(),
            physical_device: physical,
            debug_settings: Default::default(),
            buffer_device_address: false,
            allocation_sizes: Default::default(),
        })
        .map_err(|source| EngineError::Allocation {
            name: "allocator".into(),
            source,
        })?;
        let debug_utils = instance
            .debug_utils
            .as_ref()
            .map(|_| debug_utils::Device::new(raw, &device));
        log::info!("using device '{name}' ({driver})");
        Ok(Arc::new(Gpu {
            device,
            physical,
            queue: Mutex::new(queue),
            queue_family,
            properties,
            features,
            buffer_limits,
            masked: mask,
            name,
            driver,
            presentation,
            debug_utils,
            pipeline_cache,
            deferred,
            allocator: ManuallyDrop::new(Mutex::new(allocator)),
            instance,
        }))
    }

    /// The pipeline cache every pipeline is created through (internally synchronised: it may
    /// be used from several threads at once).
    pub(crate) fn pipeline_cache(&self) -> vk::PipelineCache {
        self.pipeline_cache
    }

    /// The allocator, locked. A poisoned lock (a panic elsewhere) is recovered: the allocator's
    /// state is only mutated inside its own methods.
    pub(crate) fn allocator(&self) -> MutexGuard<'_, Allocator> {
        self.allocator.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// Submit to the queue, holding its lock for the call. The submission also signals the
    /// deferred-deletion timeline, with the returned value, in a batch of its own in the same
    /// call: a `Commands` told the value ([`Commands::track`](super::commands::Commands::track))
    /// waits for it with its fence, so that what was dropped before is destroyed then.
    pub fn submit(&self, submits: &[vk::SubmitInfo<'_>], fence: vk::Fence) -> Result<u64> {
        let queue = self.queue.lock().unwrap_or_else(|p| p.into_inner());
        let value = self.deferred.next();
        let values = [value];
        let semaphores = [self.deferred.timeline];
        let mut timeline =
            vk::TimelineSemaphoreSubmitInfo::default().signal_semaphore_values(&values);
        let mut all = submits.to_vec();
        all.push(
            vk::SubmitInfo::default()
                .signal_semaphores(&semaphores)
                .push_next(&mut timeline),
        );
        // SAFETY: the queue lock is held, so no other thread uses the queue; the caller
        // passes executable command buffers and an unsignalled fence (or null); the added
        // batch signals the timeline with a value greater than any before.
        unsafe { self.device.queue_submit(*queue, &all, fence) }
            .map_err(EngineError::vk("vkQueueSubmit"))?;
        self.deferred.signalled(value);
        drop(queue);
        self.deferred.collect(self);
        Ok(value)
    }

    /// Wait until the submission that signalled `value` (from [`Gpu::submit`]) has passed
    /// the deferred-deletion timeline, and destroy what waited for it. A fence wait alone
    /// does not say so on every driver (lavapipe may signal the fence first).
    pub(crate) fn wait_for_submission(&self, value: u64) -> Result<()> {
        self.deferred.wait_for(&self.device, value)?;
        self.deferred.collect(self);
        Ok(())
    }

    /// Run `f` with the queue locked (for a caller's own submissions or presentation); then
    /// the timeline is signalled after whatever `f` submitted, so that objects those
    /// submissions use are destroyed only when they have finished.
    pub(crate) fn with_queue<R>(&self, f: impl FnOnce(vk::Queue) -> R) -> R {
        let queue = self.queue.lock().unwrap_or_else(|p| p.into_inner());
        let r = f(*queue);
        let value = self.deferred.next();
        let values = [value];
        let semaphores = [self.deferred.timeline];
        let mut timeline =
            vk::TimelineSemaphoreSubmitInfo::default().signal_semaphore_values(&values);
        let batch = [vk::SubmitInfo::default()
            .signal_semaphores(&semaphores)
            .push_next(&mut timeline)];
        // SAFETY: as in `submit`; the batch has no commands, only the signal.
        match unsafe { self.device.queue_submit(*queue, &batch, vk::Fence::null()) } {
            Ok(()) => self.deferred.signalled(value),
            // The device is lost: what waits is destroyed by the device's drop.
            Err(e) => log::error!("signalling the deferred-deletion timeline failed: {e}"),
        }
        r
    }

    /// Destroy with `destroy` once every submission made so far has finished (at once when
    /// none is pending). Owners of Vulkan objects call it from their `Drop`; the closure
    /// holds raw handles only, never an `Arc<Gpu>`.
    pub(crate) fn destroy_later(&self, destroy: impl FnOnce(&Gpu) + Send + 'static) {
        self.deferred.later(self, Box::new(destroy) as Destroy);
    }

    /// The logical device, for a caller's own Vulkan calls (its command buffers, semaphores
    /// and queries; their objects are the caller's to destroy).
    pub fn device(&self) -> &ash::Device {
        &self.device
    }

    /// Whether the validation layer is on.
    pub fn validation(&self) -> bool {
        self.instance.validation
    }

    /// Run the deferred destructions whose submissions have finished (each submission does
    /// this too).
    pub fn collect_garbage(&self) {
        self.deferred.collect(self);
    }

    /// Destructions still waiting for submissions in flight.
    #[cfg(feature = "internals")]
    pub fn deferred_destructions(&self) -> usize {
        self.deferred.waiting()
    }

    /// Live GPU memory allocations (a leak check for tests).
    pub fn live_allocations(&self) -> usize {
        self.allocator().generate_report().allocations.len()
    }

    /// The validation layer's message counts (zero without validation).
    pub fn validation_counts(&self) -> Arc<ValidationCounts> {
        self.instance.counts()
    }

    /// Give a Vulkan object a name that validation messages and debuggers show.
    pub fn set_name<H: vk::Handle>(&self, handle: H, name: &str) {
        if let Some(du) = &self.debug_utils {
            let Ok(cname) = std::ffi::CString::new(name) else {
                return;
            };
            let info = vk::DebugUtilsObjectNameInfoEXT::default()
                .object_handle(handle)
                .object_name(&cname);
            // SAFETY: the handle belongs to this device; the name outlives the call. A failure
            // to name is harmless and ignored.
            let _ = unsafe { du.set_debug_utils_object_name(&info) };
        }
    }

    /// Open a labelled region in a command buffer (shown by validation and debuggers).
    pub fn begin_label(&self, cmd: vk::CommandBuffer, label: &str) {
        if let Some(du) = &self.debug_utils {
            let Ok(cname) = std::ffi::CString::new(label) else {
                return;
            };
            let info = vk::DebugUtilsLabelEXT::default().label_name(&cname);
            // SAFETY: `cmd` is in the recording state (callers record between begin and end).
            unsafe { du.cmd_begin_debug_utils_label(cmd, &info) };
        }
    }

    /// Close the region `begin_label` opened.
    pub fn end_label(&self, cmd: vk::CommandBuffer) {
        if let Some(du) = &self.debug_utils {
            // SAFETY: pairs with `begin_label` on the same recording command buffer.
            unsafe { du.cmd_end_debug_utils_label(cmd) };
        }
    }

    /// Wait until the device is idle.
    pub fn wait_idle(&self) {
        // SAFETY: waiting is always valid on a live device; a failure (device lost) leaves
        // nothing to wait for.
        let _ = unsafe { self.device.device_wait_idle() };
    }
}

/// A physical device the engine can use (Vulkan 1.3, a graphics queue, dynamic rendering),
/// whose name contains `want` where given, the discrete kind first; with its properties, name,
/// graphics queue family and the features it offers less `mask`.
fn choose_device(
    raw: &ash::Instance,
    want: Option<&str>,
    mask: &[&'static str],
) -> Result<(
    vk::PhysicalDevice,
    vk::PhysicalDeviceProperties,
    String,
    u32,
    Features,
)> {
    // SAFETY: plain queries on a live instance.
    let physicals = unsafe { raw.enumerate_physical_devices() }
        .map_err(EngineError::vk("vkEnumeratePhysicalDevices"))?;
    let mut candidates = Vec::new();
    for pd in physicals {
        // SAFETY: `pd` was returned by this instance.
        let props = unsafe { raw.get_physical_device_properties(pd) };
        let name = props
            .device_name_as_c_str()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        if props.api_version < vk::API_VERSION_1_3 {
            log::info!("skipping '{name}': Vulkan 1.3 not supported");
            continue;
        }
        if let Some(want) = want {
            if !name.to_lowercase().contains(&want.to_lowercase()) {
                continue;
            }
        }
        let offer = offered(raw, pd);
        let Some(family) = offer.graphics_family else {
            continue;
        };
        if !offer.dynamic_rendering {
            log::info!("skipping '{name}': no dynamic rendering / synchronization2");
            continue;
        }
        let features = offer.features.without(mask);
        candidates.push((pd, props, name, family as u32, features));
    }
    candidates.sort_by_key(|c| device_type_rank(c.1.device_type));
    candidates.into_iter().next().ok_or_else(|| {
        EngineError::NoDevice(match want {
            Some(want) => {
                format!("no Vulkan 1.3 device with graphics and dynamic rendering matches '{want}'")
            }
            None => "no Vulkan 1.3 device with graphics and dynamic rendering was found; \
                         install the Debian package mesa-vulkan-drivers (lavapipe) or your \
                         GPU's driver (run `make deps`)"
                .into(),
        })
    })
}

/// The logical device on `physical` with one queue of `queue_family`, `features` enabled (and
/// Vulkan 1.2's timeline semaphores, 1.3's dynamic rendering and synchronization2), and
/// VK_KHR_swapchain where a `display` is wanted and the device has it (the second value).
fn create_device(
    raw: &ash::Instance,
    (physical, queue_family): (vk::PhysicalDevice, u32),
    features: &Features,
    display: bool,
) -> Result<(ash::Device, bool)> {
    let priorities = [1.0f32];
    let queue_info = [vk::DeviceQueueCreateInfo::default()
        .queue_family_index(queue_family)
        .queue_priorities(&priorities)];
    let base = vk::PhysicalDeviceFeatures::default()
        .geometry_shader(features.geometry_shader)
        .pipeline_statistics_query(features.pipeline_statistics)
        .sample_rate_shading(features.sample_rate_shading)
        .fragment_stores_and_atomics(features.fragment_stores)
        .sampler_anisotropy(features.sampler_anisotropy);
    // Timeline semaphores (deferred deletion's clock) are a Vulkan 1.2 core feature that
    // every 1.3 device offers.
    let mut f12 = vk::PhysicalDeviceVulkan12Features::default().timeline_semaphore(true);
    let mut f13 = vk::PhysicalDeviceVulkan13Features::default()
        .dynamic_rendering(true)
        .synchronization2(true)
        .maintenance4(features.maintenance4);
    // SAFETY: plain enumeration on a live physical device.
    let device_exts = unsafe { raw.enumerate_device_extension_properties(physical) }
        .map_err(EngineError::vk("vkEnumerateDeviceExtensionProperties"))?;
    let presentation = display
        && device_exts
            .iter()
            .any(|e| e.extension_name_as_c_str().ok() == Some(ash::khr::swapchain::NAME));
    let device_ext_names = if presentation {
        vec![ash::khr::swapchain::NAME.as_ptr()]
    } else {
        vec![]
    };
    let info = vk::DeviceCreateInfo::default()
        .queue_create_infos(&queue_info)
        .enabled_extension_names(&device_ext_names)
        .enabled_features(&base)
        .push_next(&mut f12)
        .push_next(&mut f13);
    // SAFETY: the features requested were reported supported above; pointers are locals.
    let device = unsafe { raw.create_device(physical, &info, None) }
        .map_err(EngineError::vk("vkCreateDevice"))?;
    Ok((device, presentation))
}

impl Drop for Gpu {
    fn drop(&mut self) {
        self.wait_idle();
        // Nothing runs any more: what waited for submissions is destroyed now.
        self.deferred.destroy_all(self);
        // SAFETY: every resource holds an Arc<Gpu>, so when this runs they are all gone; the
        // allocator is dropped (freeing its memory blocks) before the device is destroyed.
        unsafe {
            let allocator = ManuallyDrop::take(&mut self.allocator);
            allocator
                .lock()
                .unwrap_or_else(|p| p.into_inner())
                .report_memory_leaks(log::Level::Warn);
            drop(allocator);
            self.device
                .destroy_pipeline_cache(self.pipeline_cache, None);
            self.device.destroy_device(None);
        }
    }
}
