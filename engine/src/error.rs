//! The engine's error type: every failure a user can cause or meet is an `EngineError` with a
//! sentence that says what went wrong and, where there is one, the file and line or key.
use std::path::PathBuf;

use ash::vk;

/// Result alias used throughout the engine.
pub type Result<T, E = EngineError> = std::result::Result<T, E>;

#[derive(Debug, thiserror::Error)]
/// Every error the engine returns: each a sentence a user can act on.
pub enum EngineError {
    /// The Vulkan loader (libvulkan.so.1) could not be loaded.
    #[error(
        "no Vulkan loader found ({0}); install the Debian packages libvulkan1 and \
         mesa-vulkan-drivers (run `make deps`)"
    )]
    NoLoader(String),
    /// No physical device satisfies the engine's needs.
    #[error("{0}")]
    NoDevice(String),
    /// A feature that the requested mode needs is missing on the chosen device.
    #[error("device '{device}' lacks {feature}, which {needed_by} needs")]
    MissingFeature {
        /// The device's name.
        device: String,
        /// The missing feature, in words.
        feature: &'static str,
        /// What needs it (a mode, an option).
        needed_by: String,
    },
    /// A Vulkan call failed.
    #[error("Vulkan call {call} failed: {result}")]
    Vulkan {
        /// The Vulkan function.
        call: &'static str,
        /// What it returned.
        result: vk::Result,
    },
    /// The memory allocator failed.
    #[error("GPU memory allocation for '{name}' failed: {source}")]
    Allocation {
        /// The allocation's name (the buffer or image it is for).
        name: String,
        #[source]
        /// The allocator's error.
        source: gpu_allocator::AllocationError,
    },
    /// A shader did not compile; the message names the file and line.
    #[error("shader compilation failed: {0}")]
    Shader(String),
    /// The scene file (or a mesh it names) is malformed.
    #[error("{0}")]
    Scene(String),
    /// A shading option (a field of `ShadingOptions`, or a render size) out of range, or two
    /// that do not go together: worded with the fields' names ([`OptionError::library`], the
    /// `Display`), or with the command line's flags ([`OptionError::with_flags`]).
    #[error("{}", .0.library())]
    Option(OptionError),
    /// A rendered image held a NaN or an infinity: the net under the scene's range checks
    /// (scene/range.rs), so that no non-finite pixel leaves the renderer silently.
    #[error("{0}")]
    NonFinite(String),
    /// An invariant of the engine's own did not hold (a bug, not the caller's input).
    #[error("internal error: {0}")]
    Internal(String),
    /// A file could not be read or written.
    #[error("{path}: {message}")]
    Io {
        /// The file.
        path: PathBuf,
        /// What went wrong, in words.
        message: String,
    },
}

/// A message about options, each option in it written `{field}` (its `ShadingOptions` field,
/// as the command line's flag `--field-with-dashes`) or `{field|--flag value}` (where the flag
/// says it otherwise: `{adaptive|--samples auto}`, or names what is not a field:
/// `{the image width|--width}`).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct OptionError {
    template: String,
    /// A message without options in braces (its braces are text).
    literal: bool,
}

impl OptionError {
    /// The message `template` (see the type).
    pub fn new(template: impl Into<String>) -> OptionError {
        OptionError {
            template: template.into(),
            literal: false,
        }
    }

    /// A message that names no option in braces (the same in both wordings; braces in it are
    /// text): a value out of range that has no field, as a render size in a viewer's words.
    pub fn message(text: impl Into<String>) -> OptionError {
        OptionError {
            template: text.into(),
            literal: true,
        }
    }

    /// In a library's words: each option as `ShadingOptions::field` (a name with a space,
    /// which is not a field, as it is: `{the image width|--width}`).
    pub fn library(&self) -> String {
        self.render(|field, _| {
            if field.contains(' ') {
                field.to_string()
            } else {
                format!("ShadingOptions::{field}")
            }
        })
    }

    /// In the command line's words: each option as its flag.
    pub fn with_flags(&self) -> String {
        self.render(|field, flag| match flag {
            Some(f) => f.to_string(),
            None => format!("--{}", field.replace('_', "-")),
        })
    }

    fn render(&self, name: impl Fn(&str, Option<&str>) -> String) -> String {
        if self.literal {
            return self.template.clone();
        }
        let mut out = String::new();
        let mut rest = self.template.as_str();
        while let Some(start) = rest.find('{') {
            out.push_str(&rest[..start]);
            let Some(len) = rest[start..].find('}') else {
                rest = &rest[start..];
                break;
            };
            let token = &rest[start + 1..start + len];
            let (field, flag) = match token.split_once('|') {
                Some((f, flag)) => (f, Some(flag)),
                None => (token, None),
            };
            out.push_str(&name(field, flag));
            rest = &rest[start + len + 1..];
        }
        out.push_str(rest);
        out
    }
}

impl EngineError {
    /// An [`EngineError::Option`] from a message template (see [`OptionError`]).
    pub fn option(template: impl Into<String>) -> EngineError {
        EngineError::Option(OptionError::new(template))
    }

    /// An [`EngineError::Option`] with a plain message (see [`OptionError::message`]).
    pub fn options(text: impl Into<String>) -> EngineError {
        EngineError::Option(OptionError::message(text))
    }

    /// Wrap a `vk::Result` with the name of the call that returned it.
    pub fn vk(call: &'static str) -> impl FnOnce(vk::Result) -> EngineError {
        move |result| EngineError::Vulkan { call, result }
    }

    /// An I/O error on `path`, worded from `err`.
    pub fn io(path: impl Into<PathBuf>, err: impl std::fmt::Display) -> EngineError {
        EngineError::Io {
            path: path.into(),
            message: err.to_string(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_option_error_names_fields_for_a_library_and_flags_for_the_command_line() {
        let e = EngineError::option(
            "{samples|--max-samples} 99 is out of range with {adaptive|--samples auto}; \
             {max_walk} 0 too",
        );
        assert_eq!(
            e.to_string(),
            "ShadingOptions::samples 99 is out of range with ShadingOptions::adaptive; \
             ShadingOptions::max_walk 0 too"
        );
        let EngineError::Option(o) = e else {
            unreachable!()
        };
        assert_eq!(
            o.with_flags(),
            "--max-samples 99 is out of range with --samples auto; --max-walk 0 too"
        );
        // A name that is not a field, as it is; an unclosed brace left as it is.
        let size = OptionError::new("{the image width|--width} 0 is out of range");
        assert_eq!(size.library(), "the image width 0 is out of range");
        assert_eq!(size.with_flags(), "--width 0 is out of range");
        assert_eq!(OptionError::new("a {b").library(), "a {b");
    }
}
