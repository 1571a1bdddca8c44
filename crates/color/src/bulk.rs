//! The drivers behind the bulk plane conversions: with the `rayon` feature, images of at least
//! [`PAR_MIN_PIXELS`] are split into fixed chunks and a sequential kernel runs over each on
//! rayon's current pool; otherwise the kernel runs once on the calling thread. Every kernel is a
//! per-pixel map, so the output is identical either way and for any thread count.

#[cfg(feature = "rayon")]
use rayon::prelude::*;

/// Pixels per parallel work item (small enough to balance, large enough to amortise a task).
#[cfg(feature = "rayon")]
const PAR_CHUNK: usize = 1 << 14;

/// The smallest image (in pixels) the parallel bulk functions hand to rayon; smaller ones are
/// converted on the calling thread, where a fork would cost more than it saves.
pub const PAR_MIN_PIXELS: usize = 1 << 16;

/// Whether a conversion of `n` pixels goes to rayon.
#[cfg(feature = "rayon")]
#[inline]
fn go_parallel(n: usize) -> bool {
    n >= PAR_MIN_PIXELS
}

/// Three source planes → three destination planes.
pub(crate) fn map3<F>(src: [&[f32]; 3], dst: [&mut [f32]; 3], kernel: F)
where
    F: Fn([&[f32]; 3], [&mut [f32]; 3]) + Sync + Send,
{
    #[cfg(feature = "rayon")]
    if go_parallel(src[0].len()) {
        let [d0, d1, d2] = dst;
        src[0]
            .par_chunks(PAR_CHUNK)
            .zip(src[1].par_chunks(PAR_CHUNK))
            .zip(src[2].par_chunks(PAR_CHUNK))
            .zip(d0.par_chunks_mut(PAR_CHUNK))
            .zip(d1.par_chunks_mut(PAR_CHUNK))
            .zip(d2.par_chunks_mut(PAR_CHUNK))
            .for_each(|(((((s0, s1), s2), d0), d1), d2)| kernel([s0, s1, s2], [d0, d1, d2]));
        return;
    }
    kernel(src, dst);
}

/// Three source planes → four destination planes.
pub(crate) fn map3to4<F>(src: [&[f32]; 3], dst: [&mut [f32]; 4], kernel: F)
where
    F: Fn([&[f32]; 3], [&mut [f32]; 4]) + Sync + Send,
{
    #[cfg(feature = "rayon")]
    if go_parallel(src[0].len()) {
        let [d0, d1, d2, d3] = dst;
        src[0]
            .par_chunks(PAR_CHUNK)
            .zip(src[1].par_chunks(PAR_CHUNK))
            .zip(src[2].par_chunks(PAR_CHUNK))
            .zip(d0.par_chunks_mut(PAR_CHUNK))
            .zip(d1.par_chunks_mut(PAR_CHUNK))
            .zip(d2.par_chunks_mut(PAR_CHUNK))
            .zip(d3.par_chunks_mut(PAR_CHUNK))
            .for_each(|((((((s0, s1), s2), d0), d1), d2), d3)| {
                kernel([s0, s1, s2], [d0, d1, d2, d3]);
            });
        return;
    }
    kernel(src, dst);
}

/// Interleaved bytes (3 per pixel) → three planes.
pub(crate) fn bytes_to3<F>(rgb8: &[u8], dst: [&mut [f32]; 3], kernel: F)
where
    F: Fn(&[u8], [&mut [f32]; 3]) + Sync + Send,
{
    #[cfg(feature = "rayon")]
    if go_parallel(dst[0].len()) {
        let [d0, d1, d2] = dst;
        rgb8.par_chunks(3 * PAR_CHUNK)
            .zip(d0.par_chunks_mut(PAR_CHUNK))
            .zip(d1.par_chunks_mut(PAR_CHUNK))
            .zip(d2.par_chunks_mut(PAR_CHUNK))
            .for_each(|(((s, d0), d1), d2)| kernel(s, [d0, d1, d2]));
        return;
    }
    kernel(rgb8, dst);
}

/// Three planes → interleaved bytes (3 per pixel).
pub(crate) fn to_bytes3<F>(src: [&[f32]; 3], out: &mut [u8], kernel: F)
where
    F: Fn([&[f32]; 3], &mut [u8]) + Sync + Send,
{
    #[cfg(feature = "rayon")]
    if go_parallel(src[0].len()) {
        src[0]
            .par_chunks(PAR_CHUNK)
            .zip(src[1].par_chunks(PAR_CHUNK))
            .zip(src[2].par_chunks(PAR_CHUNK))
            .zip(out.par_chunks_mut(3 * PAR_CHUNK))
            .for_each(|(((s0, s1), s2), o)| kernel([s0, s1, s2], o));
        return;
    }
    kernel(src, out);
}

/// One plane in place.
pub(crate) fn in_place<F>(plane: &mut [f32], kernel: F)
where
    F: Fn(&mut [f32]) + Sync + Send,
{
    #[cfg(feature = "rayon")]
    if go_parallel(plane.len()) {
        plane.par_chunks_mut(PAR_CHUNK).for_each(kernel);
        return;
    }
    kernel(plane);
}
