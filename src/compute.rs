//! How this process runs tensor maths: one thread, and an allocator that keeps
//! the memory of freed tensors.
//!
//! Measured on the 2-core machine (critic minibatch of 1000, 128-128-64):
//! OpenBLAS (Debian's libtorch links the pthread build, which starts a thread
//! per core of its own, whatever libtorch's thread count says) multiplies
//! 1000 x 128 by 128 x 128 at 78 GFLOP/s with its two threads and 119 with one;
//! libtorch at two intra-op threads trains the critic at half the speed of one.
//! Rollout workers and the trainer take turns or run side by side, so a second
//! thread would only contend. And glibc hands every freed block above 128 KiB
//! back to the kernel: a 1000 x 128 float tensor (500 KiB) is page-faulted in
//! afresh by every operation, which doubled the cost of a linear layer
//! (0.48 -> 0.28 ms with the thresholds below).

/// Sets it for this process; call it first in `main` (before worker threads).
pub fn configure() {
    tch::set_num_threads(1);
    // SAFETY: dlsym with RTLD_DEFAULT looks the name up in the objects already
    // loaded; the symbol, when found, is OpenBLAS's `void openblas_set_num_threads(int)`,
    // called with that signature. Absent (another BLAS), nothing is called.
    unsafe {
        let symbol = libc::dlsym(libc::RTLD_DEFAULT, c"openblas_set_num_threads".as_ptr());
        if !symbol.is_null() {
            let set: extern "C" fn(libc::c_int) = std::mem::transmute(symbol);
            set(1);
        }
    }
    // freed blocks up to 256 MiB stay in the heap for the next tensor of their size
    // SAFETY: mallopt only changes glibc's allocation thresholds; it takes plain integers.
    unsafe {
        libc::mallopt(libc::M_MMAP_THRESHOLD, 256 << 20);
        libc::mallopt(libc::M_TRIM_THRESHOLD, 1 << 30);
    }
}
