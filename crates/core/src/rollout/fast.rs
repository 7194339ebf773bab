//! Routing of recognised (model, method, controller) types to the SIMD kernels.

use super::{Controller, Plan};
use crate::error::Result;
use crate::integrate::Dynamics;

/// The open-loop fast path for `M`, or `None` when there is none.
pub(super) fn open_loop<M, const NX: usize, const NU: usize>(
    _models: &[M],
    _plan: &Plan<'_>,
    _output: &mut [f64],
) -> Option<Result<()>>
where
    M: Dynamics<NX, NU> + 'static,
{
    None
}

/// The closed-loop fast path for `(M, C)`, or `None` when there is none.
pub(super) fn closed_loop<M, C, const NX: usize, const NU: usize>(
    _models: &[M],
    _controller: &C,
    _plan: &Plan<'_>,
    _output: &mut [f64],
) -> Option<Result<()>>
where
    M: Dynamics<NX, NU> + 'static,
    C: Controller<NX, NU> + 'static,
{
    None
}
