//! Forward-mode AD defaults for [`Cost`](crate::Cost): x and u in separate passes (stable Rust
//! cannot size a dual by NX + NU), forward over forward for the cross term.

use nalgebra::{Const, SVector, U1};
use num_dual::Dual2SVec64;
use sinew_dynamics::seed::{cross_u, cross_x, dual2 as seeded_dual2};

use crate::{Cost, CostDerivatives, TerminalDerivatives};

pub(crate) fn running<C, const NX: usize, const NU: usize>(
    cost: &C,
    k: usize,
    x: &SVector<f64, NX>,
    u: &SVector<f64, NU>,
    out: &mut CostDerivatives<NX, NU>,
) where
    C: Cost<NX, NU> + ?Sized,
{
    let lx = cost.running(k, &seeded_dual2(x), &u.map(Dual2SVec64::<NX>::from_re));
    out.value = lx.re;
    out.l_x = lx.v1.unwrap_generic(U1, Const::<NX>).transpose();
    out.l_xx = lx.v2.unwrap_generic(Const::<NX>, Const::<NX>);

    let lu = cost.running(k, &x.map(Dual2SVec64::<NU>::from_re), &seeded_dual2(u));
    out.l_u = lu.v1.unwrap_generic(U1, Const::<NU>).transpose();
    out.l_uu = lu.v2.unwrap_generic(Const::<NU>, Const::<NU>);

    // Cross term forward over forward: inner dual ∂/∂x, outer ∂/∂u_j (one pass per control).
    let xh = cross_x(x);
    for j in 0..NU {
        let uh = cross_u::<NX, NU>(u, j);
        let row = cost
            .running(k, &xh, &uh)
            .eps
            .eps
            .unwrap_generic(Const::<NX>, U1);
        out.l_ux.row_mut(j).copy_from(&row.transpose());
    }
}

pub(crate) fn terminal<C, const NX: usize, const NU: usize>(
    cost: &C,
    k: usize,
    x: &SVector<f64, NX>,
    out: &mut TerminalDerivatives<NX>,
) where
    C: Cost<NX, NU> + ?Sized,
{
    let lt = cost.terminal(k, &seeded_dual2(x));
    out.value = lt.re;
    out.l_x = lt.v1.unwrap_generic(U1, Const::<NX>).transpose();
    out.l_xx = lt.v2.unwrap_generic(Const::<NX>, Const::<NX>);
}
