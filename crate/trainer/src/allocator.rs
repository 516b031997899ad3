//! Keeps freed heap memory for reuse instead of returning it to the kernel.
//!
//! Training allocates and frees tensors of tens of MB many times per update (im2col patches,
//! matmul outputs, gradients). glibc serves blocks over its mmap threshold (≤ 32 MB) with a fresh
//! `mmap` and unmaps them on free, so every such tensor paid page faults and kernel page zeroing
//! again: about a fifth of an update's time in the profile. With mmap off and a high trim
//! threshold, freed blocks stay in the heap and the next tensor of that size reuses them.
//!
//! The heap still grew in glibc's default 128 KiB steps, and every step's fresh pages faulted in
//! one by one: about 0.5 M minor faults in a 4-update `sasavan-train bench`. Growing it by
//! 256 MiB of padding at a time cut that to 0.2 M, and the bench's update from 1.68–2.12 s to
//! 1.57–1.71 s (4 alternating pairs, env steps/s median ×1.09). The padding is address space,
//! resident only once touched: peak RSS stayed within 760–860 MB.

/// How much extra heap glibc asks the kernel for whenever the heap has to grow (see the module
/// docs).
#[cfg(all(target_os = "linux", target_env = "gnu"))]
const HEAP_GROWTH_PADDING_BYTES: i32 = 256 << 20;

/// Switches glibc's allocator to keep freed memory (see the module docs). Call it once, early in
/// `main`, before threads start. A no-op where the C library is not glibc.
pub fn keep_freed_memory() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    // SAFETY: `mallopt` only changes allocator thresholds; called before other threads exist.
    unsafe {
        libc::mallopt(libc::M_MMAP_MAX, 0);
        libc::mallopt(libc::M_TRIM_THRESHOLD, i32::MAX);
        libc::mallopt(libc::M_TOP_PAD, HEAP_GROWTH_PADDING_BYTES);
    }
}
