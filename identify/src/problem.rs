//! The output-error least-squares problem: weighted residuals of the fit windows, each
//! started from the measured angles and the initial velocities that best explain it
//! (variable projection), and their Jacobian from forward-mode AD sensitivities.

use nalgebra::{Const, DMatrix, DVector, SVector, U1};
use sinew_actuators::{ScrewCableParameter, ScrewCableSea, PARAMETER_COUNT};
use sinew_dynamics::num_dual::DualSVec64;

use crate::evaluation::Signals;
use crate::log::BenchLog;
use crate::parallel::parallel_map;
use crate::window_starts::{EvaluationPoint, Reuse, Starts, WindowStart};
use crate::windows::{measured_state, simulate_window, Window, WindowSet, WindowTrace, Windows};

/// Gauss–Newton iterations for a window's initial state (it is nearly linear in them).
const INITIAL_STATE_ITERATIONS: usize = 6;

/// Parameters differentiated per AD pass (more free parameters take several passes).
pub(crate) const CHUNK: usize = 8;

/// How a free parameter is mapped to the optimisation variable φ.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Transform {
    /// p = exp(φ).
    Log,
    /// p = scale·φ.
    Linear(f64),
}

impl Transform {
    pub(crate) fn to_value(self, phi: f64) -> f64 {
        match self {
            Self::Log => phi.exp(),
            Self::Linear(scale) => scale * phi,
        }
    }
    pub(crate) fn to_phi(self, value: f64) -> f64 {
        match self {
            Self::Log => value.ln(),
            Self::Linear(scale) => value / scale,
        }
    }
    /// dp/dφ at value p.
    pub(crate) fn slope(self, value: f64) -> f64 {
        match self {
            Self::Log => value,
            Self::Linear(scale) => scale,
        }
    }
}

/// The least-squares problem: model structure, free set, data, windows, weights.
#[derive(Clone)]
pub(crate) struct Problem<'a> {
    pub(crate) base: ScrewCableSea,
    pub(crate) free: Vec<ScrewCableParameter>,
    pub(crate) transforms: Vec<Transform>,
    pub(crate) log: &'a BenchLog,
    pub(crate) windows: &'a Windows,
    pub(crate) substeps: usize,
    pub(crate) weights: Signals,
    /// Re-estimate each window's initial velocities (variable projection); false: start from
    /// the smoothed measurement.
    pub(crate) estimate_initial_state: bool,
}

impl Problem<'_> {
    pub(crate) fn model_at(&self, phi: &DVector<f64>) -> Option<ScrewCableSea> {
        let mut model = self.base;
        for ((&p, &t), &v) in self.free.iter().zip(&self.transforms).zip(phi.iter()) {
            model.set_parameter(p, t.to_value(v)).ok()?;
        }
        Some(model)
    }

    /// Residual rows of one window: θm and q at every sample from `start + settle` (and after
    /// the start) to the end.
    pub(crate) fn window_rows(&self, window: &Window) -> usize {
        2 * (window.length + 1 - self.windows.settle.clamp(1, window.length))
    }

    pub(crate) fn residual_count(&self, set: WindowSet) -> usize {
        self.windows.select(set).map(|w| self.window_rows(w)).sum()
    }

    /// Weighted residuals [(θm_sim − θm)/σ_θ, (q_sim − q)/σ_q, …] of a set of windows, with
    /// each window's initial velocities re-estimated for the
    /// model (see [`FitOptions`]), and the Jacobian d r/d φ of these projected residuals if
    /// asked. None when the model diverges or is out of range.
    pub(crate) fn residuals(
        &self,
        phi: &DVector<f64>,
        set: WindowSet,
        jacobian: Option<&mut DMatrix<f64>>,
    ) -> Option<DVector<f64>> {
        self.residuals_from(phi, set, jacobian, Starts::Estimate)
            .map(|(r, _)| r)
    }

    /// [`residuals`](Self::residuals) that reuses and updates what `reuse` holds of earlier
    /// evaluations of this problem: the window starts at the same point (a Jacobian after
    /// the residuals there) and the last Jacobian (the same point asked for again). The
    /// numbers are those of `residuals`.
    pub(crate) fn residuals_reusing(
        &self,
        phi: &DVector<f64>,
        set: WindowSet,
        jacobian: Option<&mut DMatrix<f64>>,
        reuse: &mut Reuse,
    ) -> Option<DVector<f64>> {
        let at = EvaluationPoint {
            phi: phi.clone(),
            set,
            weights: self.weights,
        };
        if let Some((r, j)) = reuse.jacobian_at(&at) {
            if let Some(out) = jacobian {
                out.clone_from(j);
            }
            return Some(r.clone());
        }
        let with_jacobian = jacobian.is_some();
        let mut j = DMatrix::zeros(0, 0);
        let starts = match (reuse.starts_at(&at), reuse.anchor_for(&at)) {
            (Some(known), _) => Starts::Known(known),
            (None, Some(near)) => Starts::Near(near),
            (None, None) => Starts::Estimate,
        };
        let (r, estimated) =
            self.residuals_from(phi, set, with_jacobian.then_some(&mut j), starts)?;
        if let Some(estimated) = estimated {
            reuse.starts = Some((at.clone(), estimated));
        }
        if let Some(out) = jacobian {
            out.clone_from(&j);
            // The point of the last Jacobian is Levenberg–Marquardt's current one: the next
            // trial points start their windows from its starts.
            reuse.anchor = reuse.starts.clone();
            reuse.jacobian = Some((at, r.clone(), j));
        }
        Some(r)
    }

    /// The residuals (and the Jacobian if asked) from the window starts `starts`; the starts
    /// estimated, if they were, are returned.
    fn residuals_from(
        &self,
        phi: &DVector<f64>,
        set: WindowSet,
        jacobian: Option<&mut DMatrix<f64>>,
        starts: Starts<'_>,
    ) -> Option<(DVector<f64>, Option<Vec<WindowStart>>)> {
        let model = self.model_at(phi)?;
        if model.state_dimension() == 5 {
            self.residuals_nx::<5>(&model, set, jacobian, starts)
        } else {
            self.residuals_nx::<4>(&model, set, jacobian, starts)
        }
    }

    fn residuals_nx<const NX: usize>(
        &self,
        model: &ScrewCableSea,
        set: WindowSet,
        mut jacobian: Option<&mut DMatrix<f64>>,
        starts: Starts<'_>,
    ) -> Option<(DVector<f64>, Option<Vec<WindowStart>>)> {
        let n = self.residual_count(set);
        let p = self.free.len();
        let values: [f64; PARAMETER_COUNT] =
            std::array::from_fn(|i| model.parameter(ScrewCableParameter::ALL[i]).unwrap_or(0.0));
        let windows: Vec<&Window> = self.windows.select(set).collect();
        let (known, near) = match starts {
            Starts::Known(k) if k.len() == windows.len() => (Some(k), None),
            Starts::Near(g) if g.len() == windows.len() => (None, Some(g)),
            _ => (None, None),
        };
        let with_jacobian = jacobian.is_some();
        // Windows are independent: simulated in parallel, assembled in order (deterministic).
        let blocks = parallel_map(windows.len(), |i| {
            let start = known.map(|k| &k[i]);
            let guess = near.map(|g| &g[i].state);
            self.window_block::<NX>(model, &values, windows[i], start, guess, with_jacobian)
        });
        let mut r = DVector::zeros(n);
        if let Some(j) = jacobian.as_deref_mut() {
            *j = DMatrix::zeros(n, p);
        }
        let mut starts = Vec::with_capacity(if known.is_none() { windows.len() } else { 0 });
        let mut row = 0;
        for (i, block) in blocks.into_iter().enumerate() {
            let (start, j_w) = block?;
            // A window without a known start has estimated one.
            let r_w = &start.as_ref().or(known.map(|k| &k[i]))?.residuals;
            let rows = r_w.len();
            r.rows_mut(row, rows).copy_from(r_w);
            if let (Some(j), Some(j_w)) = (jacobian.as_deref_mut(), j_w) {
                j.rows_mut(row, rows).copy_from(&j_w);
            }
            row += rows;
            starts.extend(start);
        }
        (r.iter().all(|v| v.is_finite())
            && jacobian.is_none_or(|j| j.iter().all(|v| v.is_finite())))
        .then_some((r, known.is_none().then_some(starts)))
    }

    /// One window's rows of the (projected) Jacobian if asked, from its start `known` if
    /// given; else with its start estimated, which is returned.
    fn window_block<const NX: usize>(
        &self,
        model: &ScrewCableSea,
        values: &[f64; PARAMETER_COUNT],
        window: &Window,
        known: Option<&WindowStart>,
        guess: Option<&[f64; 5]>,
        with_jacobian: bool,
    ) -> Option<(Option<WindowStart>, Option<DMatrix<f64>>)> {
        let p = self.free.len();
        let rows = self.window_rows(window);
        let estimated = match known {
            Some(_) => None,
            None => {
                let (residuals, state_jacobian, x0) =
                    self.solve_initial_state::<NX>(model, values, window, guess)?;
                let mut state = [0.0; 5];
                state[..NX].copy_from_slice(x0.as_slice());
                Some(WindowStart {
                    residuals,
                    state_jacobian,
                    state,
                })
            }
        };
        if !with_jacobian {
            return Some((estimated, None));
        }
        let start = known.or(estimated.as_ref())?;
        let x0 = SVector::<f64, NX>::from_column_slice(&start.state[..NX]);
        let jz = &start.state_jacobian;
        let mut jt = DMatrix::zeros(rows, p);
        // Chunks of CHUNK columns, the last one no wider than it needs (a dual number costs
        // about one simulation per lane: 9 free parameters take 8 + 2 lanes, not 8 + 8).
        let mut chunk_start = 0;
        while chunk_start < p {
            let width = match p - chunk_start {
                1..=2 => 2,
                3..=4 => 4,
                _ => CHUNK,
            };
            match width {
                2 => self.jacobian_chunk::<NX, 2>(model, values, window, &x0, chunk_start, &mut jt),
                4 => self.jacobian_chunk::<NX, 4>(model, values, window, &x0, chunk_start, &mut jt),
                _ => self.jacobian_chunk::<NX, CHUNK>(
                    model,
                    values,
                    window,
                    &x0,
                    chunk_start,
                    &mut jt,
                ),
            }?;
            chunk_start += width;
        }
        if !self.estimate_initial_state {
            return Some((estimated, Some(jt)));
        }
        // Variable projection (Kaufman): remove the part of ∂r/∂φ that the window's initial
        // state absorbs, J̃ = J − J_z (J_zᵀJ_z)⁻¹ J_zᵀ J.
        let normal = jz.tr_mul(jz);
        let ridge = 1e-12 * normal.diagonal().max().max(f64::MIN_POSITIVE);
        let normal = normal + DMatrix::identity(jz.ncols(), jz.ncols()) * ridge;
        let coefficients = normal.cholesky()?.solve(&jz.tr_mul(&jt));
        let projected = jt - jz * coefficients;
        Some((estimated, Some(projected)))
    }

    /// The initial velocities of a window that best explain it for `model`, by
    /// Gauss–Newton from the smoothed measurement (the positions stay as measured): returns the
    /// window's residuals, their Jacobian in those states and the initial state.
    #[allow(clippy::type_complexity)]
    fn solve_initial_state<const NX: usize>(
        &self,
        model: &ScrewCableSea,
        values: &[f64; PARAMETER_COUNT],
        window: &Window,
        guess: Option<&[f64; 5]>,
    ) -> Option<(DVector<f64>, DMatrix<f64>, SVector<f64, NX>)> {
        type Z = DualSVec64<2>;
        // The velocities; the 5-state form's current follows from the command history.
        let free_states: &[usize] = &[1, 3];
        let m = free_states.len();
        let rows = self.window_rows(window);
        let lifted: [Z; PARAMETER_COUNT] = std::array::from_fn(|i| Z::from_re(values[i]));
        let mut x0 = measured_state::<NX>(self.log, self.windows, window);
        // Near the point that gave `guess` the solution is near its velocities: the
        // Gauss–Newton iteration starts there and stops after one or two simulations.
        if let Some(guess) = guess.filter(|g| g.iter().all(|v| v.is_finite())) {
            for &i in free_states {
                x0[i] = guess[i];
            }
        }
        let first = window.start + self.windows.settle.max(1);
        let (wt, wq) = (1.0 / self.weights.theta_m, 1.0 / self.weights.q);
        let mut r = DVector::zeros(rows);
        let mut jz = DMatrix::zeros(rows, m);
        let simulate = |x0: &SVector<f64, NX>, r: &mut DVector<f64>, jz: &mut DMatrix<f64>| {
            let mut seeded = x0.map(Z::from_re);
            for (c, &i) in free_states.iter().enumerate() {
                seeded[i] = seeded[i].derivative(c);
            }
            let mut row = 0;
            simulate_window::<Z, NX>(
                model,
                &lifted,
                self.log,
                window,
                seeded,
                self.substeps,
                |k, theta, q| {
                    if k >= first {
                        let dtheta = theta.eps.unwrap_generic(Const::<2>, U1);
                        let dq = q.eps.unwrap_generic(Const::<2>, U1);
                        r[row] = (theta.re - self.log.theta_m[k]) * wt;
                        r[row + 1] = (q.re - self.log.q[k]) * wq;
                        for c in 0..m {
                            jz[(row, c)] = dtheta[c] * wt;
                            jz[(row + 1, c)] = dq[c] * wq;
                        }
                        row += 2;
                    }
                },
            )
        };
        // Gauss–Newton, damped (Levenberg) only after a step that raised the cost: the
        // damping, relative to the largest diagonal of the normal matrix, shortens the step
        // along poorly determined directions and leaves the well determined ones. A body that
        // sticks at the window's start (a stuck encoder gives a smoothed velocity of exactly
        // 0) moves by v₀²/2a for a small v₀: its residuals do not depend on v₀ to first
        // order, and the undamped step along that near-null direction lands at several rad/s
        // with a window cost up to 10⁷ times the measured start's, while the other body's
        // velocity still needs its step. Windows whose steps all lower the cost are solved
        // exactly as by Gauss–Newton.
        if !simulate(&x0, &mut r, &mut jz) {
            return None;
        }
        let mut best = (r.norm_squared(), x0);
        let (mut normal, mut gradient) = (jz.tr_mul(&jz), jz.tr_mul(&r));
        // Whether r and jz belong to `best`.
        let mut at_best = true;
        let (mut damping, mut accepted, mut rejected) = (0.0, 1, 0);
        while accepted < INITIAL_STATE_ITERATIONS && rejected < INITIAL_STATE_ITERATIONS {
            let largest = normal.diagonal().max().max(f64::MIN_POSITIVE);
            let damped = &normal + DMatrix::identity(m, m) * ((1e-12 + damping) * largest);
            let step = -damped.cholesky()?.solve(&gradient);
            // Converged when the step would reduce |r|² by less than 1e-7 of it: far below
            // what moves the outer fit, and reached in two or three passes.
            let predicted = -step.dot(&gradient);
            if !self.estimate_initial_state || predicted <= 1e-7 * best.0 + 1e-18 {
                break;
            }
            x0 = best.1;
            for (c, &i) in free_states.iter().enumerate() {
                x0[i] += step[c];
            }
            let cost = if simulate(&x0, &mut r, &mut jz) {
                r.norm_squared()
            } else {
                f64::INFINITY
            };
            at_best = cost <= best.0;
            if at_best {
                best = (cost, x0);
                (normal, gradient) = (jz.tr_mul(&jz), jz.tr_mul(&r));
                accepted += 1;
                damping = if damping > 1e-9 { 0.1 * damping } else { 0.0 };
            } else {
                rejected += 1;
                damping = if damping > 0.0 { 10.0 * damping } else { 1e-3 };
            }
        }
        if !at_best {
            x0 = best.1;
            if !simulate(&x0, &mut r, &mut jz) {
                return None;
            }
        }
        Some((r, jz, x0))
    }

    /// Columns chunk_start.. chunk_start + W of one window's Jacobian in one dual pass.
    fn jacobian_chunk<const NX: usize, const W: usize>(
        &self,
        model: &ScrewCableSea,
        values: &[f64; PARAMETER_COUNT],
        window: &Window,
        x0: &SVector<f64, NX>,
        chunk_start: usize,
        jacobian: &mut DMatrix<f64>,
    ) -> Option<()> {
        let mut seeded: [DualSVec64<W>; PARAMETER_COUNT] =
            std::array::from_fn(|i| DualSVec64::<W>::from_re(values[i]));
        let chunk_end = (chunk_start + W).min(self.free.len());
        for j in chunk_start..chunk_end {
            let p = self.free[j];
            let slope = self.transforms[j].slope(values[p as usize]);
            seeded[p as usize] =
                DualSVec64::<W>::from_re(values[p as usize]).derivative(j - chunk_start);
            // d p/d φ_j: scale the seed.
            seeded[p as usize].eps *= slope;
        }
        let first = window.start + self.windows.settle.max(1);
        let (wt, wq) = (1.0 / self.weights.theta_m, 1.0 / self.weights.q);
        let mut row = 0;
        let ok = simulate_window::<DualSVec64<W>, NX>(
            model,
            &seeded,
            self.log,
            window,
            x0.map(DualSVec64::<W>::from_re),
            self.substeps,
            |k, theta, q| {
                if k >= first {
                    let dtheta = theta.eps.unwrap_generic(Const::<W>, U1);
                    let dq = q.eps.unwrap_generic(Const::<W>, U1);
                    for j in chunk_start..chunk_end {
                        let c = j - chunk_start;
                        jacobian[(row, j)] = dtheta[c] * wt;
                        jacobian[(row + 1, j)] = dq[c] * wq;
                    }
                    row += 2;
                }
            },
        );
        ok.then_some(())
    }

    /// The simulated (θm, q) of every sample of every window after its start, from the
    /// re-estimated initial states.
    pub(crate) fn traces(&self, model: &ScrewCableSea) -> Vec<WindowTrace> {
        let values: [f64; PARAMETER_COUNT] =
            std::array::from_fn(|i| model.parameter(ScrewCableParameter::ALL[i]).unwrap_or(0.0));
        self.windows
            .windows
            .iter()
            .map(|w| {
                let mut trace = Vec::with_capacity(w.length);
                let visit = |k, theta, q| trace.push((k, theta, q));
                if model.state_dimension() == 5 {
                    let x0 = self
                        .solve_initial_state::<5>(model, &values, w, None)
                        .map_or_else(|| measured_state(self.log, self.windows, w), |s| s.2);
                    simulate_window::<f64, 5>(
                        model,
                        &values,
                        self.log,
                        w,
                        x0,
                        self.substeps,
                        visit,
                    );
                } else {
                    let x0 = self
                        .solve_initial_state::<4>(model, &values, w, None)
                        .map_or_else(|| measured_state(self.log, self.windows, w), |s| s.2);
                    simulate_window::<f64, 4>(
                        model,
                        &values,
                        self.log,
                        w,
                        x0,
                        self.substeps,
                        visit,
                    );
                }
                WindowTrace {
                    window: *w,
                    samples: trace,
                }
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{simulate_bench, stable_substeps, BenchConfig};
    use sinew_actuators::effects::{
        Backlash, CurrentLag, HardeningSpring, PositionDependentFriction, StribeckFriction,
    };
    use sinew_actuators::Effects;

    /// The AD Jacobian of the window residuals equals central finite differences: exactly
    /// with the initial states held at the measurement, and to the Kaufman approximation
    /// (which drops terms of the order of the residual) with them re-estimated.
    fn check_jacobian_with(model: ScrewCableSea, estimate_initial_state: bool, tolerance: f64) {
        let log = simulate_bench(
            &model,
            &BenchConfig {
                duration: 0.3,
                ..BenchConfig::default()
            },
        )
        .unwrap();
        let windows = Windows::new(&log, 0.05, 0.005, 0, 4);
        let free = model.available_parameters();
        let transforms: Vec<Transform> = free
            .iter()
            .map(|p| {
                if p.is_signed() {
                    Transform::Linear(model.parameter(*p).unwrap().abs().max(1.0))
                } else {
                    Transform::Log
                }
            })
            .collect();
        let phi = DVector::from_iterator(
            free.len(),
            free.iter()
                .zip(&transforms)
                .map(|(p, t)| t.to_phi(model.parameter(*p).unwrap())),
        );
        let problem = Problem {
            base: model,
            free: free.clone(),
            transforms,
            log: &log,
            windows: &windows,
            substeps: stable_substeps(&model, log.sample_period(), 2),
            weights: Signals {
                theta_m: 1e-3,
                q: 1e-4,
            },
            estimate_initial_state,
        };
        let mut jacobian = DMatrix::zeros(0, 0);
        problem
            .residuals(&phi, WindowSet::All, Some(&mut jacobian))
            .unwrap();
        for j in 0..free.len() {
            let h = 1e-6;
            let (mut plus, mut minus) = (phi.clone(), phi.clone());
            plus[j] += h;
            minus[j] -= h;
            let rp = problem.residuals(&plus, WindowSet::All, None).unwrap();
            let rm = problem.residuals(&minus, WindowSet::All, None).unwrap();
            let fd = (rp - rm) / (2.0 * h);
            let ad = jacobian.column(j);
            let error = (&fd - ad).norm() / fd.norm().max(1e-9);
            assert!(
                error < tolerance,
                "{}: relative error {error:.2e} (fd {:.3e}, ad {:.3e})",
                free[j],
                fd.norm(),
                ad.norm()
            );
        }
    }

    #[test]
    fn ad_jacobian_matches_finite_differences() {
        check_jacobian_with(ScrewCableSea::paper(), false, 2e-5);
        check_jacobian_with(ScrewCableSea::paper(), true, 2e-2);
    }

    #[test]
    fn ad_jacobian_matches_finite_differences_with_effects_and_two_passes() {
        let effects = Effects {
            // Mild, so that the velocity-weakening friction stays above −d_M: a locally
            // unstable plant has chaotic sensitivities that no difference matches.
            stribeck_friction: Some(StribeckFriction {
                stiction_excess: 0.02,
                stribeck_velocity: 20.0,
            }),
            hardening_spring: Some(HardeningSpring {
                cubic_stiffness: 2e5,
            }),
            current_lag: Some(CurrentLag {
                time_constant: 2e-3,
            }),
            ..Effects::default()
        };
        let model = ScrewCableSea::paper().with_effects(effects).unwrap();
        assert!(model.available_parameters().len() > CHUNK);
        check_jacobian_with(model, false, 2e-5);
    }

    #[test]
    fn ad_jacobian_matches_finite_differences_with_backlash_and_ripple() {
        let effects = Effects {
            backlash: Some(Backlash {
                half_width: 2e-4,
                smoothing: 1e-5,
            }),
            position_dependent_friction: Some(PositionDependentFriction {
                harmonic: 2,
                sin_amplitude: 0.02,
                cos_amplitude: -0.01,
                screw_ratio: 1.0,
            }),
            ..Effects::default()
        };
        let model = ScrewCableSea::paper().with_effects(effects).unwrap();
        check_jacobian_with(model, false, 2e-5);
    }

    /// What a `Reuse` hands back at a point it holds is what a fresh evaluation computes, to
    /// the bit: the Jacobian from the stored window starts of the residuals at the same
    /// point, the residuals and Jacobian asked for again. At a nearby point the windows start
    /// from the stored starts and end near where a fresh estimate from the measurement ends
    /// (not exactly: that one stops within its few iterations, and here 0.1 % higher).
    #[test]
    fn reused_evaluations_equal_fresh_ones() {
        let model = ScrewCableSea::paper();
        let log = simulate_bench(
            &model,
            &BenchConfig {
                duration: 0.3,
                ..BenchConfig::default()
            },
        )
        .unwrap();
        let windows = Windows::new(&log, 0.05, 0.005, 0, 4);
        let free = model.available_parameters();
        let transforms = vec![Transform::Log; free.len()];
        let phi = DVector::from_iterator(
            free.len(),
            free.iter().map(|p| model.parameter(*p).unwrap().ln()),
        );
        let problem = Problem {
            base: model,
            free,
            transforms,
            log: &log,
            windows: &windows,
            substeps: 2,
            weights: Signals {
                theta_m: 1e-3,
                q: 1e-4,
            },
            estimate_initial_state: true,
        };
        let fresh = |phi: &DVector<f64>| {
            let mut j = DMatrix::zeros(0, 0);
            let r = problem
                .residuals(phi, WindowSet::Training, Some(&mut j))
                .unwrap();
            (r, j)
        };
        let mut reuse = Reuse::default();
        let plain = problem
            .residuals_reusing(&phi, WindowSet::Training, None, &mut reuse)
            .unwrap();
        let mut from_starts = DMatrix::zeros(0, 0);
        let r = problem
            .residuals_reusing(
                &phi,
                WindowSet::Training,
                Some(&mut from_starts),
                &mut reuse,
            )
            .unwrap();
        let (r_fresh, j_fresh) = fresh(&phi);
        assert_eq!(plain, r_fresh);
        assert_eq!(r, r_fresh);
        assert_eq!(from_starts, j_fresh);
        let mut again = DMatrix::zeros(0, 0);
        let r_again = problem
            .residuals_reusing(&phi, WindowSet::Training, Some(&mut again), &mut reuse)
            .unwrap();
        assert_eq!((&r_again, &again), (&r_fresh, &j_fresh));
        let moved = phi.map(|v| v + 1e-3);
        let mut j_moved = DMatrix::zeros(0, 0);
        let r_moved = problem
            .residuals_reusing(&moved, WindowSet::Training, Some(&mut j_moved), &mut reuse)
            .unwrap();
        let (r_fresh_moved, j_fresh_moved) = fresh(&moved);
        let cost = r_fresh_moved.norm_squared();
        assert!(
            (r_moved.norm_squared() / cost - 1.0).abs() < 1e-2,
            "cost {} from the stored starts, {cost} fresh",
            r_moved.norm_squared()
        );
        let jacobian_error = (&j_moved - &j_fresh_moved).norm() / j_fresh_moved.norm();
        assert!(jacobian_error < 5e-2, "Jacobian off by {jacobian_error:e}");
        println!(
            "cost {} from the stored starts, {cost} fresh; Jacobian off by {jacobian_error:e}",
            r_moved.norm_squared()
        );
        assert!((cost / r_fresh.norm_squared() - 1.0).abs() > 1e-3);
    }
}
