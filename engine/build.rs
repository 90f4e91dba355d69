//! Link shaderc against the static glslang and SPIRV-Tools libraries of Debian's
//! `glslang-dev` and `spirv-tools` packages.
//!
//! Debian's `libshaderc_combined.a` holds only shaderc's own objects and its shared
//! `libshaderc.so.1` leaves glslang symbols undefined, so the pieces are named here. They are
//! `rustc-link-lib=static` so that they reach every binary that depends on this crate; the
//! linker of this toolchain (rust-lld) resolves archives in any order.
use std::path::Path;

fn main() {
    println!("cargo:rerun-if-env-changed=SHADERC_LIB_DIR");
    println!("cargo:rerun-if-changed=../shaders");
    let dir = std::env::var("SHADERC_LIB_DIR")
        .unwrap_or_else(|_| "/usr/lib/x86_64-linux-gnu".to_string());
    if !Path::new(&dir).join("libglslang.a").exists() {
        println!(
            "cargo:warning=libglslang.a not found in {dir}; install glslang-dev and spirv-tools \
             (make deps) or set SHADERC_LIB_DIR"
        );
        return;
    }
    println!("cargo:rustc-link-search=native={dir}");
    for lib in [
        "glslang",
        "MachineIndependent",
        "GenericCodeGen",
        "OSDependent",
        "OGLCompiler",
        "SPIRV",
        "glslang-default-resource-limits",
        "SPIRV-Tools-opt",
        "SPIRV-Tools",
    ] {
        println!("cargo:rustc-link-lib=static={lib}");
    }
}
