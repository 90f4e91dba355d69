//! Small macros shared by the option enums.

/// A fieldless enum of named choices with `name()`, `ALL`, `FromStr` (an error that lists the
/// choices) and `Display`.
macro_rules! choice {
    ($(#[$m:meta])* $name:ident { $($(#[$vm:meta])* $var:ident = $s:literal),+ $(,)? }) => {
        $(#[$m])*
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize)]
        #[serde(rename_all = "lowercase")]
        pub enum $name { $($(#[$vm])* $var),+ }
        impl $name {
            /// Every choice, in order.
            pub const ALL: &'static [$name] = &[$($name::$var),+];
            /// The name the command line and scene files use.
            pub fn name(self) -> &'static str { match self { $($name::$var => $s),+ } }
        }
        impl std::str::FromStr for $name {
            type Err = $crate::error::EngineError;
            fn from_str(s: &str) -> $crate::error::Result<$name> {
                match s { $($s => Ok($name::$var),)+ _ => Err($crate::error::EngineError::options(format!(
                    "unknown {} '{}'; expected one of: {}", $crate::macros::words(stringify!($name)), s,
                    [$($s),+].join(", ")))) }
            }
        }
        impl std::fmt::Display for $name {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result { f.write_str(self.name()) }
        }
    };
}

/// A type's name as words (`TextureFilter` -> "texture filter"), for the choices' errors.
#[doc(hidden)]
pub fn words(name: &str) -> String {
    let mut out = String::new();
    for (i, c) in name.chars().enumerate() {
        if c.is_uppercase() && i > 0 {
            out.push(' ');
        }
        out.extend(c.to_lowercase());
    }
    out
}

/// Declares modules that are `pub` with the feature `internals` and private to the crate
/// without it. The project's own tests, benchmarks and tools turn the feature on to reach the
/// engine's parts (the shaders' interface, the f64 twins, the Vulkan owners); a library caller
/// sees only what the re-exports beside each declaration name, the API that is kept stable.
macro_rules! internal {
    ($($name:ident),+ $(,)?) => { $(
        #[cfg(feature = "internals")]
        pub mod $name;
        // Without the feature, what only the tests and tools call is unused here.
        #[cfg(not(feature = "internals"))]
        #[allow(dead_code)]
        pub(crate) mod $name;
    )+ };
}
