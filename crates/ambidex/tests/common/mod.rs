//! Shared by the integration tests: a counting global allocator and the count of one closure's
//! allocations on the calling thread (the test harness allocates on its own threads), and the
//! error a scenario file with fields set gives when its planner is built.

#![allow(dead_code)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::path::Path;

use ambidex::scenario::{FieldOverride, Scenario};

struct Counting;

thread_local! {
    static ON: Cell<bool> = const { Cell::new(false) };
    static COUNT: Cell<usize> = const { Cell::new(0) };
}

fn note() {
    // try_with: the allocator may run while thread-locals are being torn down.
    if ON.try_with(Cell::get).unwrap_or(false) {
        let _ = COUNT.try_with(|c| c.set(c.get() + 1));
    }
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        note();
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        note();
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        note();
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Allocations (alloc, alloc_zeroed, realloc) made by `f` on this thread, and its result.
pub fn allocations<R>(f: impl FnOnce() -> R) -> (usize, R) {
    COUNT.with(|c| c.set(0));
    ON.with(|c| c.set(true));
    let r = f();
    ON.with(|c| c.set(false));
    (COUNT.with(Cell::get), r)
}

/// Allocations made by `f` on this thread.
pub fn allocations_in(f: impl FnOnce()) -> usize {
    allocations(f).0
}

/// The message of the first error loading the scenario at `path` with `sets` applied, or
/// building its planner, gives; empty if neither fails.
pub fn planner_setup_error(path: &Path, sets: &[FieldOverride]) -> String {
    match Scenario::from_path_with(path, sets).map(|s| s.planner().err()) {
        Ok(e) => e.map(|e| e.to_string()).unwrap_or_default(),
        Err(e) => e.to_string(),
    }
}

/// How far (m) finger `finger`'s tip frame gets from where it is at time `from`, by forward
/// kinematics of the joint columns `<prefix>1`, `<prefix>2`, ... of `series` (`"q_"` the
/// planned q_d, `"q_sim_"` the simulated q).
pub fn tip_travel(
    s: &Scenario,
    series: &ambidex::record::TimeSeries,
    prefix: &str,
    finger: usize,
    from: f64,
) -> f64 {
    let column = |name: &str| {
        series
            .column(name)
            .unwrap_or_else(|| panic!("no column {name}"))
    };
    let t = column("t");
    let q: Vec<Vec<f64>> = (1..=s.model.nq())
        .map(|j| column(&format!("{prefix}{j}")))
        .collect();
    let frame = s.grasp.fingers[finger].tip_frame;
    let mut kin = ambidex::kinematics::KinematicsData::new(&s.model);
    let mut start = None;
    let mut worst = 0.0_f64;
    for (k, _) in t.iter().enumerate().filter(|(_, t)| **t >= from) {
        let qk = nalgebra::DVector::from_fn(s.model.nq(), |j, _| q[j][k]);
        ambidex::kinematics::forward_kinematics(&s.model, &mut kin, &qk)
            .unwrap_or_else(|e| panic!("{e}"));
        let p = kin.frame_placements[frame.0].translation.vector;
        let p0 = *start.get_or_insert(p);
        worst = worst.max((p - p0).norm());
    }
    worst
}

/// Field overrides from `(path, TOML value)` pairs.
pub fn overrides(pairs: &[(&str, &str)]) -> Vec<FieldOverride> {
    pairs
        .iter()
        .map(|(p, v)| FieldOverride {
            path: p.to_string(),
            value: v.to_string(),
        })
        .collect()
}
