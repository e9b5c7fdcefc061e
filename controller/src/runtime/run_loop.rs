//! The controller daemon's real-time loop: on each release, the newest sensor frame → the
//! controller cycle → the command published → timing and telemetry recorded. It allocates
//! nothing (the counting allocator proves it), locks nothing and writes no file.

use super::inject::FaultInjection;
use super::setup::Daemon;
use crate::cycle::ControllerCycle;
use crate::service::ServiceLoop;
use armloop_rt::alloc_guard::{prefault_pool, rt_alloc_stats, RtSection};
use armloop_rt::{thread_cpu_ns, Clock, TerminationFlag};
use ipc_types::command_flags;

/// What the loop counted.
pub(crate) struct LoopEnd {
    /// Why it ended: "completed", "terminated" or "fault".
    pub reason: &'static str,
    /// Command frames sent (their last sequence number).
    pub sequence: u64,
    /// Cycles run.
    pub cycles: u64,
    /// Fresh sensor frames used.
    pub sensor_frames: u64,
    /// The plant's count of command frames it lost.
    pub command_frames_lost: u64,
    /// Heap allocations inside the loop (must be 0).
    pub allocations_in_loop: u64,
    /// Pool allocations inside the loop.
    pub pool_allocations_in_loop: u64,
    /// The pool's high-water mark.
    pub pool_high_water: u64,
    /// The loop thread's CPU time over the loop's wall time (fraction of one core): what the
    /// loop costs its CPU, a sleep-then-spin wake-up's margin included.
    pub loop_cpu_share: f64,
}

/// Runs `cycle` for up to `total_cycles` releases, until `stop` or a fault that reached the
/// brake. `sequence` is the last command's sequence number, kept current so that a panic's
/// brake commands (`super::brake_tail`) number on from it. In service mode (`service`) the
/// loop takes prepared changes at each cycle boundary and a latched fault does not end it.
pub(crate) fn run_loop(
    d: &mut Daemon,
    cycle: &mut ControllerCycle,
    total_cycles: u64,
    stop: &TerminationFlag,
    inject: &FaultInjection,
    sequence: &mut u64,
    mut service: Option<&mut ServiceLoop>,
) -> LoopEnd {
    let mut cycles = 0u64;
    let mut sensor_frames = 0u64;
    let mut command_frames_lost = 0u64;
    prefault_pool();
    let allocations_before = rt_alloc_stats();
    let (cpu_before, wall_before) = (thread_cpu_ns(), d.clock.now_ns());
    let reason = {
        let _rt = RtSection::enter();
        loop {
            if stop.is_raised() {
                break "terminated";
            }
            // The systemd watchdog is fed only while this advances (armloop_rt::notify).
            armloop_rt::notify::beat();
            let next = match d.sensor_trigger.as_mut() {
                Some(t) => t.wait_next(&mut d.clock, &d.sensors, &mut d.pending, |seq| {
                    cycle.observe_sequence(seq)
                }),
                None => d.ticker.wait_next(&mut d.clock),
            };
            let Some(release) = next else {
                continue;
            };
            if release.index >= total_cycles {
                break "completed";
            }
            // 1. The newest sensor frame (older ones queued behind it are superseded).
            let mut newest = d.pending.take();
            if let Some(f) = newest.as_ref() {
                cycle.observe_sequence(f.header.sequence);
            }
            while let Ok(Some(s)) = d.sensors.receive() {
                let f = *s.payload();
                cycle.observe_sequence(f.header.sequence);
                newest = Some(f);
            }
            let read_ns = d.clock.now_ns();
            // A plant that ends because we are both being stopped is not a fault. A plant that
            // dies during a hold (after any other fault) is: the hold brakes at once.
            if d.peer.is_dead() && !stop.is_raised() {
                cycle.peer_died(read_ns, &mut d.events);
            }
            if d.operator_stop.load(std::sync::atomic::Ordering::Relaxed) && cycle.fault().is_none()
            {
                cycle.operator_stop(read_ns, &mut d.events);
            }
            if let Some(s) = service.as_deref_mut() {
                s.at_boundary(cycle, read_ns, &mut d.events, &d.operator_stop);
            }
            // 2. Safety, law.
            let t_s = (release.release_ns - d.t0) as f64 * 1e-9;
            let out = cycle.step(t_s, read_ns, newest.as_ref(), &mut d.events);
            // 3. Publish the command.
            *sequence += 1;
            let mut cmd = out.command(*sequence, release.woke_ns);
            cmd.header.sender_pid = d.my_pid;
            inject.on_command(cycles, &out, &mut cmd);
            if let Some(s) = service.as_deref_mut() {
                s.on_command(&mut cmd);
            }
            cmd.header.publish_time_ns = d.clock.now_ns();
            let _ = d.commands.send_copy(cmd);
            if let Some(t) = d.sensor_trigger.as_ref() {
                t.command_sent();
            }
            let published_ns = d.clock.now_ns();
            // 4. Record.
            cycles += 1;
            let missed = d.timing.record_cycle(&release, published_ns);
            cycle.on_deadline(release.skipped, missed, published_ns, &mut d.events);
            if out.fresh {
                sensor_frames += 1;
                d.timing.record_sensor(
                    out.sensor_sample_ns,
                    read_ns,
                    published_ns,
                    out.round_trip_ns,
                );
            }
            if let Some(f) = newest.as_ref() {
                command_frames_lost = f.command_frames_lost;
            }
            let mut tf = out.telemetry(t_s, release.index, release.release_ns);
            tf.header.sequence = *sequence;
            tf.header.sample_time_ns = release.woke_ns;
            tf.header.publish_time_ns = published_ns;
            tf.wakeup_latency_ns = release.wakeup_latency_ns();
            tf.execution_ns = published_ns.saturating_sub(release.woke_ns);
            tf.sensor_to_command_ns = published_ns.saturating_sub(out.sensor_sample_ns);
            d.sink.push(tf);
            if let Some(p) = d.telemetry_pub.as_ref() {
                let _ = p.send_copy(tf);
            }
            if let Some(s) = service.as_deref_mut() {
                let alive = !d.peer.is_dead();
                s.after_cycle(
                    cycle,
                    &out,
                    newest.as_ref(),
                    missed,
                    release.skipped,
                    alive,
                    published_ns,
                    cycles,
                    &mut d.events,
                );
                continue;
            }
            // A latched fault ends the run once the controlled stop reached the brake.
            if cycle.fault().is_some() && out.flags & command_flags::BRAKE != 0 {
                break "fault";
            }
        }
    };
    let after = rt_alloc_stats();
    let wall_ns = d.clock.now_ns().saturating_sub(wall_before);
    let loop_cpu_share = thread_cpu_ns().saturating_sub(cpu_before) as f64 / wall_ns.max(1) as f64;
    LoopEnd {
        reason,
        sequence: *sequence,
        cycles,
        sensor_frames,
        command_frames_lost,
        allocations_in_loop: after.heap - allocations_before.heap,
        pool_allocations_in_loop: after.pool - allocations_before.pool,
        pool_high_water: after.pool_high_water,
        loop_cpu_share,
    }
}
