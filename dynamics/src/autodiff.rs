//! Forward-mode AD defaults for [`Dynamics`](crate::Dynamics).
//!
//! Stable Rust cannot size a dual vector by NX + NU, so x and u are differentiated in separate
//! passes; that is also cheaper than one pass over the stacked vector (docs/design.md, measured facts).

use nalgebra::{Const, SVector, U1};
use num_dual::{Dual2SVec64, DualNum, DualSVec64};

use crate::seed::{cross_u, cross_x, dual as seeded_dual, dual2 as seeded_dual2};
use crate::{Dynamics, Linearization, SecondOrder};

pub(crate) fn linearize<M, const NX: usize, const NU: usize>(
    model: &M,
    x: &SVector<f64, NX>,
    u: &SVector<f64, NU>,
    out: &mut Linearization<NX, NU>,
) where
    M: Dynamics<NX, NU> + ?Sized,
{
    let fx = model.step(&seeded_dual(x), &u.map(DualSVec64::<NX>::from_re));
    for (i, fi) in fx.iter().enumerate() {
        out.f[i] = fi.re;
        let row = fi.eps.unwrap_generic(Const::<NX>, U1);
        out.f_x.row_mut(i).copy_from(&row.transpose());
    }
    let fu = model.step(&x.map(DualSVec64::<NU>::from_re), &seeded_dual(u));
    for (i, fi) in fu.iter().enumerate() {
        let row = fi.eps.unwrap_generic(Const::<NU>, U1);
        out.f_u.row_mut(i).copy_from(&row.transpose());
    }
}

pub(crate) fn contract_second_order<M, const NX: usize, const NU: usize>(
    model: &M,
    x: &SVector<f64, NX>,
    u: &SVector<f64, NU>,
    lambda: &SVector<f64, NX>,
    out: &mut SecondOrder<NX, NU>,
) where
    M: Dynamics<NX, NU> + ?Sized,
{
    // λᵀf with second-order duals on x.
    let fxx = model.step(&seeded_dual2(x), &u.map(Dual2SVec64::<NX>::from_re));
    let cx = contract(&fxx, lambda);
    out.xx = cx.v2.unwrap_generic(Const::<NX>, Const::<NX>);

    let fuu = model.step(&x.map(Dual2SVec64::<NU>::from_re), &seeded_dual2(u));
    let cu = contract(&fuu, lambda);
    out.uu = cu.v2.unwrap_generic(Const::<NU>, Const::<NU>);

    // Mixed partials, forward over forward: the inner dual carries ∂/∂x, the outer one ∂/∂u_j,
    // so the outer derivative's inner part is row j of ∂²(λᵀf)/∂u∂x. NU cheap passes instead of
    // one hyper-dual pass (measured 2–3× faster for NU = 1).
    let xh = cross_x(x);
    for j in 0..NU {
        let uh = cross_u::<NX, NU>(u, j);
        let fux = model.step(&xh, &uh);
        let row = contract(&fux, lambda)
            .eps
            .eps
            .unwrap_generic(Const::<NX>, U1);
        out.ux.row_mut(j).copy_from(&row.transpose());
    }
}

#[inline]
fn contract<D: DualNum<Primitive = f64> + Copy, const NX: usize>(
    f: &SVector<D, NX>,
    lambda: &SVector<f64, NX>,
) -> D {
    let mut acc = D::from(0.0);
    for i in 0..NX {
        acc += f[i] * lambda[i];
    }
    acc
}
