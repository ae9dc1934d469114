//! The real-time mode of the executor: the MPC on its own thread at f_mpc (wall clock), the
//! feedback loop at f_fb on the calling thread, the latest estimate going up and the newest
//! policy coming down through lock-free triple buffers. A slow MPC tick never blocks the
//! feedback loop: the board keeps running the previous policy and the miss is counted.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use nalgebra::SVector;
use sinew_costs::Cost;
use sinew_dynamics::Dynamics;

use crate::executor::{board_command, feed_disturbance, predicted_state, publishable};
use crate::handoff::TripleBuffer;
use crate::{
    Backend, CommandMode, Executor, ExecutorError, Policy, RunStats, Sample, StateEstimator,
};

/// Statistics of a real-time run.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RealtimeStats {
    /// The common statistics (MPC compute times, errors, safe commands, deadline misses: MPC
    /// ticks whose compute time exceeded the MPC period, the previous policy running meanwhile).
    pub run: RunStats,
    /// Feedback ticks that started more than one feedback period late.
    pub feedback_overruns: usize,
    /// Policies the feedback law took; with a backend whose board runs the law, policies sent
    /// to the board.
    pub policies_applied: usize,
}

/// Sleeps until `deadline`, spinning the last 100 µs for precision.
fn wait_until(deadline: Instant) {
    let now = Instant::now();
    if deadline > now + Duration::from_micros(100) {
        std::thread::sleep(deadline - now - Duration::from_micros(100));
    }
    while Instant::now() < deadline {
        std::hint::spin_loop();
    }
}

impl<D, C, B, const CAP: usize, E, const NX: usize, const NU: usize>
    Executor<D, C, B, CAP, E, NX, NU>
where
    D: Dynamics<NX, NU> + Send,
    C: Cost<NX, NU> + Send,
    B: Backend<NX, NU>,
    E: StateEstimator<NX, NU, Measurement = B::Measurement>,
{
    /// Runs `duration_s` seconds against the wall clock: the MPC on a second thread, the
    /// feedback loop here. The backend's time follows the wall clock (a simulator integrates up
    /// to it). Policies take effect when they arrive; nothing blocks. With a backend whose
    /// board runs the feedback law ([`Backend::runs_feedback`]) the feedback loop forwards each
    /// new policy to [`Backend::send_policy`] (at most one feedback period after the MPC
    /// published it) and reports the board's commands.
    pub fn run_realtime(
        &mut self,
        duration_s: f64,
        mut observe: impl FnMut(&Sample<NX, NU>, &B),
    ) -> Result<RealtimeStats, ExecutorError> {
        let feedback_period = 1.0 / self.config.feedback_rate_hz;
        let mpc_period = 1.0 / self.config.mpc_rate_hz;
        let ticks = (duration_s * self.config.feedback_rate_hz).round() as usize;
        let t_start = self.backend.time();
        let estimates =
            TripleBuffer::new((t_start, SVector::<f64, NX>::zeros(), None::<E::Disturbance>));
        let policies = TripleBuffer::new(None::<Policy<NX, NU, CAP>>);
        let stop = AtomicBool::new(false);
        let (mut estimate_writer, mut estimate_reader) = estimates.split();
        let (mut policy_writer, mut policy_reader) = policies.split();
        let Self {
            mpc,
            law,
            estimator,
            backend,
            config,
            feedforward,
            gains,
            sequence,
            disturbance_input,
            ..
        } = self;
        let disturbance_input = *disturbance_input;
        let config = *config;
        let wall_start = Instant::now();

        let (mpc_stats, feedback_stats) = std::thread::scope(|scope| {
            let stop = &stop;
            let mpc_thread = scope.spawn(move || {
                let mut stats = RealtimeStats::default();
                stats
                    .run
                    .mpc_compute_s
                    .reserve((duration_s / mpc_period) as usize + 2);
                let mut latest = None;
                let mut started = false;
                let mut tick = 0u64;
                while !stop.load(Ordering::Acquire) {
                    let deadline = wall_start + Duration::from_secs_f64(tick as f64 * mpc_period);
                    wait_until(deadline);
                    tick += 1;
                    if let Some(value) = estimate_reader.take() {
                        latest = Some(value);
                    }
                    let Some((t, x, disturbance)) = latest else {
                        continue;
                    };
                    let begun = Instant::now();
                    let terms = config.terms;
                    let start = if (terms.feedforward && terms.feedback) || !started {
                        x
                    } else {
                        predicted_state(mpc, t)
                    };
                    started = true;
                    feed_disturbance(mpc, disturbance_input, disturbance, terms);
                    if mpc.update(t, &start).is_err() {
                        stats.run.mpc_errors += 1;
                    }
                    *sequence = sequence.wrapping_add(1);
                    match publishable::<D, C, CAP, NX, NU>(
                        mpc,
                        terms,
                        *sequence,
                        feedforward,
                        gains,
                    ) {
                        Ok(policy) => policy_writer.publish(&Some(policy)),
                        Err(_) => stats.run.mpc_errors += 1,
                    }
                    let compute = begun.elapsed().as_secs_f64();
                    stats.run.mpc_compute_s.push(compute);
                    if compute > mpc_period {
                        stats.run.deadline_misses += 1;
                    }
                }
                stats
            });

            let mut stats = RealtimeStats::default();
            let mut last_command = SVector::<f64, NU>::zeros();
            let remote = backend.runs_feedback();
            let mut board_safe_commands = 0;
            let outcome = (|| -> Result<(), ExecutorError> {
                for tick in 0..ticks {
                    let deadline =
                        wall_start + Duration::from_secs_f64(tick as f64 * feedback_period);
                    if Instant::now() > deadline + Duration::from_secs_f64(feedback_period) {
                        stats.feedback_overruns += 1;
                    }
                    wait_until(deadline);
                    let t = t_start + tick as f64 * feedback_period;
                    let m = backend.read()?;
                    let estimate = estimator.update(&m, &last_command);
                    estimate_writer.publish(&(t, estimate, estimator.disturbance()));
                    let fresh = policy_reader.take().flatten();
                    let command = if remote {
                        if let Some(policy) = fresh {
                            backend.send_policy(&policy)?;
                            stats.policies_applied += 1;
                        }
                        let command = board_command(&*backend);
                        board_safe_commands += u64::from(command.mode != CommandMode::Tracking);
                        command
                    } else {
                        if let Some(policy) = fresh {
                            if law.set_policy(policy).is_ok() {
                                stats.policies_applied += 1;
                            }
                        }
                        let command = law.command(t, &estimate);
                        backend.write_command(&command.input)?;
                        command
                    };
                    last_command = command.input;
                    observe(
                        &Sample {
                            time: t,
                            estimate,
                            command: last_command,
                            mode: command.mode,
                        },
                        backend,
                    );
                    backend.advance_to(t + feedback_period)?;
                }
                Ok(())
            })();
            stop.store(true, Ordering::Release);
            let mpc_stats = mpc_thread.join().expect("the MPC thread does not panic");
            if remote {
                stats.run.safe_commands = board_safe_commands;
            }
            (mpc_stats, outcome.map(|()| stats))
        });
        let mut stats = feedback_stats?;
        stats.run.mpc_compute_s = mpc_stats.run.mpc_compute_s;
        stats.run.mpc_errors = mpc_stats.run.mpc_errors;
        stats.run.deadline_misses = mpc_stats.run.deadline_misses;
        if !backend.runs_feedback() {
            stats.run.safe_commands = law.safe_commands();
        }
        Ok(stats)
    }
}
