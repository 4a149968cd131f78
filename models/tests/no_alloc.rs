//! `Plant::acceleration` and `Rk4::step` allocate nothing (the simulator calls
//! them every tick). A counting global allocator, per thread, checks it.
// The one unsafe item of the crate's tests: a `GlobalAlloc` impl that
// forwards to the system allocator and counts calls.
#![allow(unsafe_code)]

mod common;

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use models::{LinearModel, Plant, Rk4};
use nalgebra::DMatrix;

struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

// SAFETY: forwards every call unchanged to `System`; the counter is a
// const-initialized thread-local `Cell`, which itself never allocates.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
        // SAFETY: same contract as the caller's.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations() -> usize {
    ALLOCATIONS.with(Cell::get)
}

#[test]
fn step_and_acceleration_do_not_allocate() {
    let n = 20;
    let linear = Plant::Linear(
        LinearModel::new(
            DMatrix::identity(n, n) * 2.0,
            Some(DMatrix::identity(n, n) * 0.1),
            DMatrix::from_fn(n, n, |i, j| if i == j { 3.0 } else { 0.1 }),
            DMatrix::from_element(n, 2, 1.0),
        )
        .expect("valid"),
    );
    let plants = [common::load("manipulator").1, common::load("dip-cart").1, linear];
    for plant in &plants {
        let n = plant.dof();
        let mut rk4 = Rk4::new(n);
        let (mut q, mut qd, mut qdd) = (vec![0.1; n], vec![0.0; n], vec![0.0; n]);
        let u = vec![0.2; plant.inputs()];
        let before = allocations();
        for _ in 0..100 {
            plant.acceleration(&q, &qd, &u, &mut qdd);
            rk4.step(plant, &mut q, &mut qd, &u, 1e-3);
        }
        let during = allocations() - before;
        println!("{n} DOF: {during} allocations in 100 steps");
        assert_eq!(during, 0);
    }
}
