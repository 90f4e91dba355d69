//! The Vulkan instance, the validation layer and the debug-utils messenger that counts
//! validation warnings and errors.
use std::ffi::{c_void, CStr};
use std::sync::atomic::{AtomicU32, Ordering};
use std::sync::Arc;

use ash::{ext::debug_utils, vk};

use crate::error::{EngineError, Result};

const VALIDATION_LAYER: &CStr = c"VK_LAYER_KHRONOS_validation";

/// The most validation messages whose text [`ValidationCounts`] keeps (the first ones; the
/// counts go on): a run that repeats one message per frame keeps its first occurrences, not
/// its memory's worth.
pub const KEPT_VALIDATION_MESSAGES: usize = 32;

/// One validation message kept with its text.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ValidationMessage {
    /// An error (else a warning).
    pub error: bool,
    /// The layer's text (its VUID first).
    pub text: String,
}

impl std::fmt::Display for ValidationMessage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let kind = if self.error { "error" } else { "warning" };
        write!(f, "validation {kind}: {}", self.text)
    }
}

/// Counts of validation messages seen by the messenger, and the text of the first
/// [`KEPT_VALIDATION_MESSAGES`] warnings and errors (so that a count is never all a caller
/// learns, with or without a logger); shared with callers so that a test can read them after
/// every Vulkan object is gone.
#[derive(Debug, Default)]
pub struct ValidationCounts {
    warnings: AtomicU32,
    errors: AtomicU32,
    kept: std::sync::Mutex<Vec<ValidationMessage>>,
}

impl ValidationCounts {
    /// Warnings reported.
    pub fn warnings(&self) -> u32 {
        self.warnings.load(Ordering::SeqCst)
    }
    /// Errors reported.
    pub fn errors(&self) -> u32 {
        self.errors.load(Ordering::SeqCst)
    }
    /// The first warnings and errors with their text, in the order reported.
    pub fn messages(&self) -> Vec<ValidationMessage> {
        self.kept.lock().map(|k| k.clone()).unwrap_or_default()
    }
    /// One line for a failure: the counts and the first message's text (the first error's
    /// where there is one), or `None` where the layer said nothing.
    pub fn summary(&self) -> Option<String> {
        let (w, e) = (self.warnings(), self.errors());
        if w + e == 0 {
            return None;
        }
        let kept = self.messages();
        let first = kept.iter().find(|m| m.error).or(kept.first());
        let text = first.map_or(String::new(), |m| {
            let t: String = m.text.chars().take(400).collect();
            format!("; the first {}: {t}", if m.error { "error" } else { "warning" })
        });
        Some(format!(
            "the validation layer reported {w} warning(s) and {e} error(s){text}"
        ))
    }
    fn keep(&self, error: bool, text: &str) {
        // A poisoned lock (a panic while it was held) keeps no more text; the counts go on.
        if let Ok(mut kept) = self.kept.lock() {
            if kept.len() < KEPT_VALIDATION_MESSAGES {
                kept.push(ValidationMessage {
                    error,
                    text: text.to_string(),
                });
            }
        }
    }
}

/// Owns the loader entry, the instance and (when validation is on) the messenger.
pub struct Instance {
    /// The loader.
    pub entry: ash::Entry,
    /// The instance.
    pub raw: ash::Instance,
    /// The debug-utils instance functions, when VK_EXT_debug_utils is available.
    pub debug_utils: Option<debug_utils::Instance>,
    messenger: vk::DebugUtilsMessengerEXT,
    counts: Arc<ValidationCounts>,
    /// Raw pointer handed to the messenger as user data; freed in Drop after the messenger.
    counts_ptr: *const ValidationCounts,
    /// Whether the validation layer is on.
    pub validation: bool,
}

// SAFETY: the raw pointer is only an `Arc` payload read atomically by the callback.
unsafe impl Send for Instance {}
unsafe impl Sync for Instance {}

unsafe extern "system" fn debug_callback(
    severity: vk::DebugUtilsMessageSeverityFlagsEXT,
    _types: vk::DebugUtilsMessageTypeFlagsEXT,
    data: *const vk::DebugUtilsMessengerCallbackDataEXT<'_>,
    user: *mut c_void,
) -> vk::Bool32 {
    // SAFETY: the layer passes a valid callback-data struct for the duration of the call, and
    // `user` is the `ValidationCounts` pointer that outlives the messenger.
    let (message, counts) = unsafe {
        let msg = if data.is_null() || (*data).p_message.is_null() {
            "(no message)".into()
        } else {
            CStr::from_ptr((*data).p_message).to_string_lossy()
        };
        (msg.into_owned(), &*(user as *const ValidationCounts))
    };
    if severity.contains(vk::DebugUtilsMessageSeverityFlagsEXT::ERROR) {
        counts.errors.fetch_add(1, Ordering::SeqCst);
        counts.keep(true, &message);
        log::error!("validation: {message}");
    } else if severity.contains(vk::DebugUtilsMessageSeverityFlagsEXT::WARNING) {
        counts.warnings.fetch_add(1, Ordering::SeqCst);
        counts.keep(false, &message);
        log::warn!("validation: {message}");
    } else {
        log::debug!("validation: {message}");
    }
    vk::FALSE
}

impl Instance {
    /// An instance with validation (or not) and the window system's surface extensions for
    /// `display` (presentation; `None`: headless).
    pub fn new(
        validation: bool,
        display: Option<raw_window_handle::RawDisplayHandle>,
    ) -> Result<Instance> {
        // SAFETY: loading libvulkan.so.1 runs its initialisers; the loader is a well-behaved
        // system library.
        let entry =
            unsafe { ash::Entry::load() }.map_err(|e| EngineError::NoLoader(e.to_string()))?;
        // SAFETY: plain enumeration calls on a loaded entry.
        let layers = unsafe { entry.enumerate_instance_layer_properties() }
            .map_err(EngineError::vk("vkEnumerateInstanceLayerProperties"))?;
        let exts = unsafe { entry.enumerate_instance_extension_properties(None) }
            .map_err(EngineError::vk("vkEnumerateInstanceExtensionProperties"))?;
        let has_layer = layers
            .iter()
            .any(|l| l.layer_name_as_c_str().ok() == Some(VALIDATION_LAYER));
        if validation && !has_layer {
            return Err(EngineError::NoDevice(
                "validation was requested but VK_LAYER_KHRONOS_validation is not installed; \
                 install the Debian package vulkan-validationlayers (run `make deps`)"
                    .into(),
            ));
        }
        let has_debug_utils = validation
            || exts
                .iter()
                .any(|e| e.extension_name_as_c_str().ok() == Some(debug_utils::NAME));

        let app = vk::ApplicationInfo::default()
            .application_name(c"anisophong")
            .engine_name(c"anisophong")
            .api_version(vk::API_VERSION_1_3);
        let layer_names = if validation {
            vec![VALIDATION_LAYER.as_ptr()]
        } else {
            vec![]
        };
        let mut ext_names = if has_debug_utils {
            vec![debug_utils::NAME.as_ptr()]
        } else {
            vec![]
        };
        if let Some(display) = display {
            let surface = ash_window::enumerate_required_extensions(display).map_err(|_| {
                EngineError::NoDevice(
                    "this window system has no Vulkan surface extension (ash-window knows \
                     none for its display)"
                        .into(),
                )
            })?;
            for &name in surface {
                // SAFETY: ash-window's names are static NUL-terminated strings.
                let wanted = unsafe { CStr::from_ptr(name) };
                if !exts
                    .iter()
                    .any(|e| e.extension_name_as_c_str().ok() == Some(wanted))
                {
                    return Err(EngineError::NoDevice(format!(
                        "the Vulkan loader lacks {}, which a window on this display needs",
                        wanted.to_string_lossy()
                    )));
                }
            }
            ext_names.extend_from_slice(surface);
        }
        let counts = Arc::new(ValidationCounts::default());
        let counts_ptr = Arc::into_raw(counts.clone());
        let mut messenger_info = vk::DebugUtilsMessengerCreateInfoEXT::default()
            .message_severity(
                vk::DebugUtilsMessageSeverityFlagsEXT::ERROR
                    | vk::DebugUtilsMessageSeverityFlagsEXT::WARNING
                    | vk::DebugUtilsMessageSeverityFlagsEXT::INFO,
            )
            .message_type(
                vk::DebugUtilsMessageTypeFlagsEXT::GENERAL
                    | vk::DebugUtilsMessageTypeFlagsEXT::VALIDATION
                    | vk::DebugUtilsMessageTypeFlagsEXT::PERFORMANCE,
            )
            .pfn_user_callback(Some(debug_callback))
            .user_data(counts_ptr as *mut c_void);
        let mut info = vk::InstanceCreateInfo::default()
            .application_info(&app)
            .enabled_layer_names(&layer_names)
            .enabled_extension_names(&ext_names);
        if validation {
            // Also report messages from vkCreateInstance / vkDestroyInstance themselves.
            info = info.push_next(&mut messenger_info);
        }
        // SAFETY: every pointer in `info` refers to locals that outlive the call.
        let raw = match unsafe { entry.create_instance(&info, None) } {
            Ok(raw) => raw,
            Err(e) => {
                // SAFETY: the pointer came from Arc::into_raw above and was not shared.
                unsafe { drop(Arc::from_raw(counts_ptr)) };
                return Err(if e == vk::Result::ERROR_INCOMPATIBLE_DRIVER {
                    EngineError::NoDevice(
                        "no Vulkan 1.3 driver found; install the Debian package \
                         mesa-vulkan-drivers (lavapipe) or your GPU's driver (run `make deps`)"
                            .into(),
                    )
                } else {
                    EngineError::vk("vkCreateInstance")(e)
                });
            }
        };
        let debug_utils = has_debug_utils.then(|| debug_utils::Instance::new(&entry, &raw));
        let messenger = match (&debug_utils, validation) {
            (Some(du), true) => {
                // SAFETY: the messenger info is valid and its user data outlives the messenger.
                unsafe { du.create_debug_utils_messenger(&messenger_info, None) }
                    .map_err(EngineError::vk("vkCreateDebugUtilsMessengerEXT"))?
            }
            _ => vk::DebugUtilsMessengerEXT::null(),
        };
        Ok(Instance {
            entry,
            raw,
            debug_utils,
            messenger,
            counts,
            counts_ptr,
            validation,
        })
    }

    /// The validation message counters (shared; they outlive the instance).
    pub fn counts(&self) -> Arc<ValidationCounts> {
        self.counts.clone()
    }
}

impl Drop for Instance {
    fn drop(&mut self) {
        // SAFETY: the device and every child object were destroyed by `Gpu::drop` before this
        // runs (field order); the messenger is destroyed before the instance, and the counter
        // pointer is released only after both are gone.
        unsafe {
            if let Some(du) = &self.debug_utils {
                if self.messenger != vk::DebugUtilsMessengerEXT::null() {
                    du.destroy_debug_utils_messenger(self.messenger, None);
                }
            }
            self.raw.destroy_instance(None);
            drop(Arc::from_raw(self.counts_ptr));
        }
    }
}
