//! The z-buffer: analytic answers (intersection lines, ties, order independence) and the banded
//! parallel pass against the straightforward reference scan (bit-identical for any thread count).

mod analytic;
mod binned;
