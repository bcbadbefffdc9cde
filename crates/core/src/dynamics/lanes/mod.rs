//! The recursions written once over a scalar that is one state ([`f64`]) or four ([`F4`]):
//! the single-state algorithms of [`crate::dynamics`] and the batched ones of
//! [`crate::dynamics::batch`] run the same code, so a batch lane equals the single-state
//! result bit for bit.
//!
//! Joint transforms are applied in two stages specialised when the model is built
//! (`xf.rs`): most URDF joints rotate about a coordinate axis of a frame placed by the
//! identity or by a rotation about one coordinate axis, each stage a few multiplications
//! instead of a full 3x3 product.

pub(crate) mod aba;
pub(crate) mod algebra;
pub(crate) mod crba;
pub mod real;
pub(crate) mod regressor;
pub(crate) mod rigid;
pub(crate) mod rnea;
pub(crate) mod xf;

pub use real::{Real, F4};
