//! Derivative kernels: a model step, its Jacobians and the DDP second-order contraction, by
//! automatic differentiation (num-dual) — the numbers docs/design.md lists for this machine kind.

use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;

use sinew::costs::CostDerivatives;
use sinew::dynamics::{Linearization, SecondOrder};
use sinew::prelude::*;
use sinew_cli::benchmarks::{unicycle_cost, FlexibleJoint};

fn actuator(c: &mut Criterion) {
    let model = Discretized::new(FlexibleJoint::anchors(1.0), ExplicitEuler, 1e-4);
    let x = SVector::from([0.3, 12.0, 0.003, 0.1]);
    let u = SVector::from([4.0]);
    let lambda = SVector::from([1.0, -2.0, 0.5, 0.1]);
    let mut lin = Linearization::default();
    let mut second = SecondOrder::default();
    c.bench_function("actuator step (f64)", |b| {
        b.iter(|| model.step(black_box(&x), black_box(&u)))
    });
    c.bench_function("actuator linearize (AD: f, f_x, f_u)", |b| {
        b.iter(|| model.linearize(black_box(&x), black_box(&u), &mut lin))
    });
    c.bench_function(
        "actuator second order (AD: λᵀf_xx, λᵀf_ux, λᵀf_uu)",
        |b| {
            b.iter(|| {
                model.contract_second_order(
                    black_box(&x),
                    black_box(&u),
                    black_box(&lambda),
                    &mut second,
                )
            })
        },
    );
}

fn unicycle(c: &mut Criterion) {
    let model = Unicycle::default();
    let x = SVector::from([0.3, -0.2, 0.7]);
    let u = SVector::from([0.5, -1.0]);
    let mut lin = Linearization::default();
    c.bench_function("unicycle linearize (AD)", |b| {
        b.iter(|| model.linearize(black_box(&x), black_box(&u), &mut lin))
    });
    // The same quadratic cost through the AD default instead of its analytic override.
    struct AdCost(QuadraticCost<3, 2>);
    impl Cost<3, 2> for AdCost {
        fn running<S: Scalar>(&self, k: usize, x: &SVector<S, 3>, u: &SVector<S, 2>) -> S {
            self.0.running(k, x, u)
        }
        fn terminal<S: Scalar>(&self, k: usize, x: &SVector<S, 3>) -> S {
            self.0.terminal(k, x)
        }
    }
    let analytic = unicycle_cost();
    let ad = AdCost(unicycle_cost());
    let mut d = CostDerivatives::default();
    c.bench_function("unicycle cost derivatives (analytic)", |b| {
        b.iter(|| analytic.running_derivatives(0, black_box(&x), black_box(&u), &mut d))
    });
    c.bench_function("unicycle cost derivatives (AD)", |b| {
        b.iter(|| ad.running_derivatives(0, black_box(&x), black_box(&u), &mut d))
    });
}

criterion_group!(benches, actuator, unicycle);
criterion_main!(benches);
