//! The device's pipeline cache (one `VkPipelineCache`, owned by [`Gpu`], through which every
//! pipeline is created) and the file that carries it between runs, with the SPIR-V shaderc
//! compiled (issue 39, item 1). Where the driver compiles little itself (lavapipe) the SPIR-V
//! is most of what a run saves; on a GPU whose driver caches its own compiles, the
//! `VkPipelineCache` data carries those (measured: docs/benchmarks/game-loop.md, "Pipelines").
//!
//! The file: a header (`MAGIC`, the format's version, and a hash of the shader sources it was
//! compiled from), the SPIR-V of each (shader, defines), and the `VkPipelineCache` data. A file
//! from other sources, another format, or damaged is not used (the driver checks its own data:
//! a cache from another device or driver is ignored by it, as Vulkan requires), and is
//! replaced by the next save.
use std::io::Read;
use std::path::Path;

use ash::vk;

use super::device::Gpu;
use super::shader::{self, ShaderLibrary};
use crate::error::{EngineError, Result};

/// The file's first bytes.
const MAGIC: &[u8; 20] = b"anisophong pipelines";
/// The format's version.
const VERSION: u32 = 1;
/// The largest cache file read (a cache of every variant is a few MiB).
const MAX_FILE_BYTES: u64 = 256 << 20;

/// An empty pipeline cache for `device`, or with `data` (the driver ignores data it does not
/// recognise).
pub(crate) fn create(device: &ash::Device, data: &[u8]) -> Result<vk::PipelineCache> {
    let info = vk::PipelineCacheCreateInfo::default().initial_data(data);
    // SAFETY: `data` outlives the call; the device is valid.
    unsafe { device.create_pipeline_cache(&info, None) }
        .map_err(EngineError::vk("vkCreatePipelineCache"))
}

/// A stable 64-bit hash of `library` (FNV-1a over every name and source, in order) and of
/// this crate's version: a file compiled from other sources is not used.
fn library_hash(library: ShaderLibrary) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |bytes: &[u8]| {
        for &b in bytes {
            h ^= b as u64;
            h = h.wrapping_mul(0x0100_0000_01b3);
        }
        // A separator, so that ("ab", "c") and ("a", "bc") differ.
        h ^= 0xff;
        h = h.wrapping_mul(0x0100_0000_01b3);
    };
    eat(env!("CARGO_PKG_VERSION").as_bytes());
    for (name, source) in library {
        eat(name.as_bytes());
        eat(source.as_bytes());
    }
    h
}

/// What loading a cache file did.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Loaded {
    /// The file is not there (the first run).
    Missing,
    /// Not used, and why (other sources, another format, damaged): a sentence for a note.
    Unused(String),
    /// Used: the SPIR-V of this many shaders, and this many bytes of the driver's data.
    Used {
        /// (shader, defines) pairs whose SPIR-V came from the file.
        shaders: usize,
        /// Bytes of `VkPipelineCache` data merged into the device's cache.
        driver_bytes: usize,
    },
}

/// Load the cache file `path` for shaders of `library` into `gpu`'s pipeline cache and the
/// process's SPIR-V cache. Only a file that cannot be opened for another reason than being
/// absent is an error; one that is not usable is [`Loaded::Unused`].
pub fn load(gpu: &Gpu, path: &Path, library: ShaderLibrary) -> Result<Loaded> {
    let fail =
        |why: String| EngineError::io(path, format!("cannot read the pipeline cache: {why}"));
    let file = match std::fs::File::open(path) {
        Ok(f) => f,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Loaded::Missing),
        Err(e) => return Err(fail(e.to_string())),
    };
    let meta = file.metadata().map_err(|e| fail(e.to_string()))?;
    if !meta.is_file() {
        return Err(fail("it is not a regular file".into()));
    }
    if meta.len() > MAX_FILE_BYTES {
        return Ok(Loaded::Unused(format!(
            "it is {} bytes, more than a cache holds",
            meta.len()
        )));
    }
    let mut bytes = Vec::with_capacity(meta.len() as usize);
    file.take(MAX_FILE_BYTES)
        .read_to_end(&mut bytes)
        .map_err(|e| fail(e.to_string()))?;
    let Some((entries, driver)) = parse(&bytes, library_hash(library)) else {
        return Ok(Loaded::Unused(
            "it was written from other shader sources, by another format, or is damaged".into(),
        ));
    };
    let shaders = entries.len();
    shader::import_spirv(entries);
    if !driver.is_empty() {
        let src = create(&gpu.device, driver)?;
        // SAFETY: both caches belong to this device; `src` is not used by any other thread.
        let merged = unsafe {
            gpu.device
                .merge_pipeline_caches(gpu.pipeline_cache(), &[src])
        };
        // SAFETY: `src` was created above and is not used after this.
        unsafe { gpu.device.destroy_pipeline_cache(src, None) };
        merged.map_err(EngineError::vk("vkMergePipelineCaches"))?;
    }
    Ok(Loaded::Used {
        shaders,
        driver_bytes: driver.len(),
    })
}

/// The bytes of a cache file: the SPIR-V cache (every shader this process compiled or
/// loaded) and `gpu`'s pipeline cache data, for shaders of `library`. The caller writes them
/// (atomically: `output::write_atomic`).
pub fn contents(gpu: &Gpu, library: ShaderLibrary) -> Result<Vec<u8>> {
    // SAFETY: the cache belongs to this device.
    let driver = unsafe { gpu.device.get_pipeline_cache_data(gpu.pipeline_cache()) }
        .map_err(EngineError::vk("vkGetPipelineCacheData"))?;
    let mut out = Vec::new();
    out.extend_from_slice(MAGIC);
    out.extend(VERSION.to_le_bytes());
    out.extend(library_hash(library).to_le_bytes());
    let entries = shader::export_spirv();
    out.extend((entries.len() as u32).to_le_bytes());
    let text = |out: &mut Vec<u8>, s: &str| {
        out.extend((s.len() as u32).to_le_bytes());
        out.extend(s.as_bytes());
    };
    for ((name, defines), words) in &entries {
        text(&mut out, name);
        out.extend((defines.len() as u32).to_le_bytes());
        for d in defines {
            text(&mut out, d);
        }
        out.extend((words.len() as u32).to_le_bytes());
        for w in words {
            out.extend(w.to_le_bytes());
        }
    }
    out.extend((driver.len() as u64).to_le_bytes());
    out.extend(&driver);
    Ok(out)
}

/// The SPIR-V entries and the driver's data of a cache file whose hash is `hash`; None where
/// the file is not one (its magic, version or hash differ, or a length runs past its end).
fn parse(bytes: &[u8], hash: u64) -> Option<(Vec<shader::SpirvEntry>, &[u8])> {
    let mut at = 0usize;
    let mut take = |n: usize| -> Option<&[u8]> {
        let s = bytes.get(at..at.checked_add(n)?)?;
        at += n;
        Some(s)
    };
    if take(MAGIC.len())? != MAGIC {
        return None;
    }
    let u32_at = |s: &[u8]| u32::from_le_bytes(s.try_into().unwrap_or([0; 4]));
    if u32_at(take(4)?) != VERSION {
        return None;
    }
    if u64::from_le_bytes(take(8)?.try_into().ok()?) != hash {
        return None;
    }
    let count = u32_at(take(4)?) as usize;
    let mut entries = Vec::new();
    for _ in 0..count {
        let n = u32_at(take(4)?) as usize;
        let name = String::from_utf8(take(n)?.to_vec()).ok()?;
        let nd = u32_at(take(4)?) as usize;
        let mut defines = Vec::new();
        for _ in 0..nd {
            let n = u32_at(take(4)?) as usize;
            defines.push(String::from_utf8(take(n)?.to_vec()).ok()?);
        }
        let nw = u32_at(take(4)?) as usize;
        let words = take(nw.checked_mul(4)?)?
            .chunks_exact(4)
            .map(u32_at)
            .collect();
        entries.push(((name, defines), words));
    }
    let n = u64::from_le_bytes(take(8)?.try_into().ok()?) as usize;
    let driver = take(n)?;
    // Nothing may follow.
    (at == bytes.len()).then_some((entries, driver))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn file(entries: &[shader::SpirvEntry], hash: u64, driver: &[u8]) -> Vec<u8> {
        let mut out = MAGIC.to_vec();
        out.extend(VERSION.to_le_bytes());
        out.extend(hash.to_le_bytes());
        out.extend((entries.len() as u32).to_le_bytes());
        for ((name, defines), words) in entries {
            out.extend((name.len() as u32).to_le_bytes());
            out.extend(name.as_bytes());
            out.extend((defines.len() as u32).to_le_bytes());
            for d in defines {
                out.extend((d.len() as u32).to_le_bytes());
                out.extend(d.as_bytes());
            }
            out.extend((words.len() as u32).to_le_bytes());
            words.iter().for_each(|w| out.extend(w.to_le_bytes()));
        }
        out.extend((driver.len() as u64).to_le_bytes());
        out.extend(driver);
        out
    }

    #[test]
    fn a_cache_file_is_read_back_and_anything_else_is_not_used() {
        let entries = vec![
            (
                ("a.frag".to_string(), vec!["X".to_string(), "N=2".into()]),
                vec![7, 8, 9],
            ),
            (("b.comp".to_string(), vec![]), vec![]),
        ];
        let good = file(&entries, 42, b"driver");
        let (read, driver) = parse(&good, 42).unwrap();
        assert_eq!((read, driver), (entries.clone(), &b"driver"[..]));
        // Another hash (other sources), every truncation, a byte more, another magic.
        assert!(parse(&good, 43).is_none());
        for cut in 0..good.len() {
            assert!(parse(&good[..cut], 42).is_none(), "cut at {cut}");
        }
        let mut longer = good.clone();
        longer.push(0);
        assert!(parse(&longer, 42).is_none());
        let mut other = good.clone();
        other[0] = b'A';
        assert!(parse(&other, 42).is_none());
        // A length that points far past the end.
        let mut huge = good.clone();
        let at = MAGIC.len() + 4 + 8 + 4;
        huge[at..at + 4].copy_from_slice(&u32::MAX.to_le_bytes());
        assert!(parse(&huge, 42).is_none());
        // The hash depends on the sources.
        let lib: ShaderLibrary = &[("a.frag", "void main() {}")];
        let other_lib: ShaderLibrary = &[("a.frag", "void main() { }")];
        assert_ne!(library_hash(lib), library_hash(other_lib));
    }
}
