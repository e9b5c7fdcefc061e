//! The per-step methods of `Arm` never allocate: counted with a global allocator wrapper.

mod common;

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use arm_model::{ArmState, Elbow, Vec2};

struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
}

// SAFETY: defers to the system allocator; only adds a thread-local counter.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.with(|n| n.set(n.get() + 1));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations() -> u64 {
    ALLOCATIONS.with(Cell::get)
}

#[test]
fn per_step_methods_do_not_allocate() {
    let arms = common::all_arms();
    let before = allocations();
    let mut sink = 0.0;
    for (_, arm) in &arms {
        let q = Vec2::new(0.3, 0.8);
        let dq = Vec2::new(-1.0, 2.0);
        let tau = Vec2::new(0.1, -0.2);
        sink += arm.forward(q).sum();
        sink += arm
            .inverse(Vec2::new(0.1, 0.1), Elbow::Positive)
            .map_or(0.0, |v| v.sum());
        sink += arm
            .inverse(Vec2::new(9.0, 0.1), Elbow::Negative)
            .map_or(0.0, |v| v.sum());
        sink += arm.jacobian(q).sum() + arm.jacobian_dot(q, dq).sum();
        sink += arm.tip_velocity(q, dq).sum() + arm.reach().0;
        sink += arm.mass_matrix(q).sum() + arm.coriolis(q, dq).sum();
        sink += arm.gravity(q).sum() + arm.damping(dq).sum();
        sink += arm.forward_dynamics(q, dq, tau).sum();
        sink += arm.inverse_dynamics(q, dq, tau).sum();
        sink += arm.kinetic_energy(q, dq) + arm.potential_energy(q);
        sink += arm.cartesian_mass_matrix(q).map_or(0.0, |m| m.sum());
        let s = arm.integrate(ArmState { q, dq }, tau, 1e-3, 10);
        sink += arm.rk4_step(s, tau, 1e-4).q.sum();
        sink += arm_model::frame_b_to_a(q).sum() + arm_model::frame_a_to_b(q).sum();
    }
    let after = allocations();
    assert!(sink.is_finite());
    assert_eq!(after - before, 0, "per-step methods allocated");
    // The counter itself works: a Vec allocates.
    let v: Vec<u8> = Vec::with_capacity(8);
    assert!(allocations() > after && v.capacity() >= 8);
}
