//! The DDP / iLQR solver: Tassa's control-limited DDP (ICRA 2014) with the paper's backward
//! pass (eq. 9–17), the iLQG regularisation schedule and a backtracking line search.
//!
//! One [`Solver`] type, its methods grouped by idea: [`state`] holds the struct and its
//! accessors, [`solve`] the entry point, [`outer`] the augmented-Lagrangian loop around
//! [`iterate`] (one DDP iteration after another), whose steps are the derivative pass
//! ([`derivatives`]), the backward pass ([`backward`], knot by knot in [`sweep`] with the
//! arithmetic of [`expansion`]), the stopping tests ([`stopping`]), the line search
//! ([`line_search`]) over the forward rollouts ([`rollout`]) and the regularisation schedule
//! ([`regularization`]).

#[cfg(target_arch = "x86_64")]
mod avx;
mod backward;
mod carried;
mod derivatives;
mod expansion;
mod iterate;
mod line_search;
mod newton;
mod outer;
mod regularization;
mod rollout;
mod solve;
mod state;
mod stopping;
mod sweep;

pub use rollout::WarmStart;
pub use state::Solver;
