//! The lower-layer loop allocates nothing per sample (counting global allocator). Only this
//! test's thread is counted: the test harness's own threads allocate too (its "running for
//! over 60 seconds" notice on a loaded machine made the count 2 once).

use runtime::mpc::linear::{ClosedLoop, LmpcSettings};
use runtime::plant::QuadParams;
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct Counting;

thread_local! {
    // const-initialized: reading it never allocates (no lazy initialization)
    static ALLOCS: Cell<usize> = const { Cell::new(0) };
}

fn count() {
    let _ = ALLOCS.try_with(|c| c.set(c.get() + 1));
}

fn allocs() -> usize {
    ALLOCS.with(|c| c.get())
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        count();
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        count();
        unsafe { System.realloc(p, l, n) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn quad_alloc_closed_loop_samples_do_not_allocate() {
    let p = QuadParams::default();
    let s = LmpcSettings::default();
    let mut cl = ClosedLoop::new(&p, &s, [0.0, 0.0, 1.0]).unwrap();
    // first sample: the solver sizes its workspaces and factors H
    cl.step([1.0, 1.0, 1.0]);
    let before = allocs();
    for k in 0..300 {
        // setpoint changes every 21 samples, as the hybrid layer does, so constraints activate
        let r = (k / 21) as f64;
        cl.step([r, -r, 1.0 + 0.5 * r]);
    }
    let after = allocs();
    assert_eq!(after - before, 0, "allocations in 300 samples");
    assert_eq!(cl.mpc.stats().fallbacks, 0);
}
