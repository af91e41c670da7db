//! The hot paths allocate nothing: a counting global allocator over many evaluations of every
//! thesis controller (all type-reduction methods and algorithms among them) and many steps of
//! the plants of units (the DFIG's, the PV's, the battery's), each test counting its own
//! thread's allocations.

use std::alloc::{GlobalAlloc, Layout, System};
use t2grid::control::{Controller, Dq, DqController};
use t2grid::fuzzy::Algorithm;
use t2grid::params::{ParamFile, ParamValue};

struct Counting;

thread_local! {
    /// This thread's allocations: the test harness's own threads allocate when another test
    /// ends, and those are not the hot path's.
    static THIS_THREAD: std::cell::Cell<usize> = const { std::cell::Cell::new(0) };
}

/// Allocations made on this thread so far.
fn allocations() -> usize {
    THIS_THREAD.with(|c| c.get())
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let _ = THIS_THREAD.try_with(|c| c.set(c.get() + 1));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn controller(file: &str, algorithm: Option<Algorithm>) -> DqController {
    let (_, map) = ParamFile::load(format!("params/controllers/{file}").as_ref()).unwrap().only_node().unwrap();
    let mut c = DqController::from_params(map).unwrap();
    if let Some(a) = algorithm {
        c.set_parameter("fls.algorithm", ParamValue::String(a.name().into())).unwrap();
    }
    c
}

#[test]
fn controller_steps_and_fuzzy_evaluation_allocate_nothing() {
    let mut controllers = vec![controller("ch3_rt_pi.yaml", None)];
    for file in ["ch3_rt_it2flc.yaml", "ch3_matlab_it2flc.yaml", "ch4_it2flc.yaml", "ch3_rt_t1flc.yaml"] {
        for alg in Algorithm::ALL {
            controllers.push(controller(file, Some(alg)));
        }
    }
    for c in &mut controllers {
        let before = allocations();
        for k in 0..2000 {
            let e = 0.8 * (k as f64 * 0.01).sin();
            let u = c.step(Dq { d: e, q: -0.5 * e }, 100e-6).unwrap();
            std::hint::black_box(u);
        }
        let after = allocations();
        assert_eq!(after - before, 0, "{:?} allocated {} times in 2000 steps", c.kind(), after - before);
    }
}

#[test]
fn plant_steps_with_their_loops_allocate_nothing() {
    for (system, file) in
        [("smib", "ch3_rt_it2flc.yaml"), ("pv_smib", "ch5_pv_it2flc.yaml"), ("battery_island", "battery_pi.yaml")]
    {
        let s = t2grid::sim::System::load_named(system, std::path::Path::new(".")).unwrap();
        let mut plant = t2grid::plant::Plant::new(s.units().unwrap(), s.config.step_s).unwrap();
        let mut c = controller(file, None);
        c.initialize(plant.steady_command(0));
        let mut step = |plant: &mut t2grid::plant::Plant, k: usize| {
            if k.is_multiple_of(2) {
                let e = plant.errors(0);
                let u = c.step(e, 100e-6).unwrap();
                plant.set_command(0, u);
            }
            plant.step().unwrap();
        };
        // The first steps factorize the network's matrix (once per switch state).
        for k in 0..100 {
            step(&mut plant, k);
        }
        let before = allocations();
        for k in 0..4000 {
            step(&mut plant, k);
        }
        let after = allocations();
        assert_eq!(after - before, 0, "{system}: {} allocations in 4000 steps", after - before);
    }
}
