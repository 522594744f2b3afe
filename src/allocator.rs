//! The process's allocator policy, set once at start-up.
//!
//! glibc serves a block of 128 KiB or more with its own mapping and returns
//! it to the system when freed, but whenever it frees such a block larger
//! than the threshold it raises the threshold to that block's size (up to
//! 32 MiB). A world's buffers and the scene's temporaries are that large, so
//! once the first temporary is freed (the sphere list a scene was built
//! from, a checkpoint file read into memory) the per-pair buffers of a
//! settling packing up to that size come from the heap instead, and each
//! time one grows the old copy is left as a hole that stays resident for
//! good: about 200 bytes per particle of the dense-packing benchmark after
//! its settle, a quarter of the world itself.
//! A fixed threshold keeps large buffers in mappings of their own, so
//! growing one remaps it and freeing one gives the memory back.

/// Blocks from this size up get a mapping of their own. Below glibc's
/// default of 128 KiB so that medium buffers (a neighbour grid's cell list,
/// a wall's per-body index) do not fragment the heap either; per-step loops
/// allocate nothing, so the extra map and unmap calls come only at
/// neighbour rebuilds.
#[cfg(all(target_os = "linux", target_env = "gnu"))]
const OWN_MAPPING_FROM: libc::c_int = 64 * 1024;

/// Fixes glibc's threshold for blocks with a mapping of their own (see the
/// module doc); other platforms keep their allocator's defaults.
pub fn fix_large_block_threshold() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    // SAFETY: mallopt only changes glibc's allocation policy; it takes the
    // allocator's own lock and has no preconditions on the caller.
    unsafe {
        libc::mallopt(libc::M_MMAP_THRESHOLD, OWN_MAPPING_FROM);
    }
}
