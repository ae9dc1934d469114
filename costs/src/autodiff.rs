//! Forward-mode AD defaults for [`Cost`](crate::Cost): x and u in separate passes (stable Rust
//! cannot size a dual by NX + NU), a hyper-dual for the cross term.

use nalgebra::{Const, SVector, U1};
use num_dual::{Dual2SVec64, HyperDualSVec64};

use crate::{Cost, CostDerivatives, TerminalDerivatives};

fn seeded_dual2<const N: usize>(v: &SVector<f64, N>) -> SVector<Dual2SVec64<N>, N> {
    SVector::from_fn(|i, _| Dual2SVec64::<N>::from_re(v[i]).derivative(i))
}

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

    let xh: SVector<HyperDualSVec64<NU, NX>, NX> =
        SVector::from_fn(|i, _| HyperDualSVec64::<NU, NX>::from_re(x[i]).derivative2(i));
    let uh: SVector<HyperDualSVec64<NU, NX>, NU> =
        SVector::from_fn(|i, _| HyperDualSVec64::<NU, NX>::from_re(u[i]).derivative1(i));
    let lux = cost.running(k, &xh, &uh);
    out.l_ux = lux.eps1eps2.unwrap_generic(Const::<NU>, Const::<NX>);
}

pub(crate) fn terminal<C, const NX: usize, const NU: usize>(
    cost: &C,
    x: &SVector<f64, NX>,
    out: &mut TerminalDerivatives<NX>,
) where
    C: Cost<NX, NU> + ?Sized,
{
    let lt = cost.terminal(&seeded_dual2(x));
    out.value = lt.re;
    out.l_x = lt.v1.unwrap_generic(U1, Const::<NX>).transpose();
    out.l_xx = lt.v2.unwrap_generic(Const::<NX>, Const::<NX>);
}
