//! Keeps freed heap memory for reuse instead of returning it to the kernel.
//!
//! Training allocates and frees tensors of tens of MB many times per update (im2col patches,
//! matmul outputs, gradients). glibc serves blocks over its mmap threshold (≤ 32 MB) with a fresh
//! `mmap` and unmaps them on free, so every such tensor paid page faults and kernel page zeroing
//! again: about a fifth of an update's time in the profile. With mmap off and a high trim
//! threshold, freed blocks stay in the heap and the next tensor of that size reuses them.

/// Switches glibc's allocator to keep freed memory (see the module docs). Call it once, early in
/// `main`, before threads start. A no-op where the C library is not glibc.
pub fn keep_freed_memory() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    // SAFETY: `mallopt` only changes allocator thresholds; called before other threads exist.
    unsafe {
        libc::mallopt(libc::M_MMAP_MAX, 0);
        libc::mallopt(libc::M_TRIM_THRESHOLD, i32::MAX);
    }
}
