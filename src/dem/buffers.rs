//! Growth of the buffers that are resized at every neighbour rebuild.
//!
//! The pair count of a settling packing creeps up one rebuild at a time.
//! Vec's amortised doubling would leave up to half of each per-pair buffer
//! unused for good, while growing to the exact size would reallocate (and
//! fragment the heap) at nearly every rebuild; a sixteenth of headroom does
//! neither.

/// Makes room for `n` elements in all, with a sixteenth of headroom when
/// `v` has to grow.
pub fn reserve_tight<T>(v: &mut Vec<T>, n: usize) {
    if n > v.capacity() {
        v.reserve_exact(n + n / 16 - v.len());
    }
}

/// `Vec::resize` growing by [`reserve_tight`].
pub fn resize_tight<T: Clone>(v: &mut Vec<T>, n: usize, value: T) {
    reserve_tight(v, n);
    v.resize(n, value);
}
