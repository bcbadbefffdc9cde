//! The generated dynamics kernels a model dispatches to ([`crate::dynamics::generated`]): the
//! switches, and the kernel's parameter-only terms kept fresh on every parameter change.

use super::Model;

impl Model {
    /// The generated dynamics kernels [`aba`](crate::dynamics::aba()) and
    /// [`rnea`](crate::dynamics::rnea()) run for this model's structure, if any (see
    /// [`crate::dynamics::generated`]).
    pub fn generated_kernel(&self) -> Option<&'static str> {
        self.kernel.map(crate::dynamics::generated::name)
    }
    /// Whether [`aba`](crate::dynamics::aba()) and [`rnea`](crate::dynamics::rnea()) may run
    /// a generated kernel for this structure (the default) or always the generic recursions.
    pub fn set_generated_kernels(&mut self, enabled: bool) {
        self.generated_enabled = enabled;
        self.find_kernel();
    }
    /// Which traced algorithm the generated forward dynamics run (default: the CRBA with its
    /// factorisation, the faster; see [`GeneratedForward`](crate::dynamics::generated::GeneratedForward)).
    pub fn set_generated_forward(&mut self, method: crate::dynamics::generated::GeneratedForward) {
        self.generated_forward = method;
    }
    pub fn generated_forward(&self) -> crate::dynamics::generated::GeneratedForward {
        self.generated_forward
    }
    pub(crate) fn find_kernel(&mut self) {
        self.kernel = if self.generated_enabled {
            crate::dynamics::generated::find(self)
        } else {
            None
        };
        self.refresh_kernel_constants();
    }
    /// Recomputes the kernel's parameter-only terms; allocation-free once sized.
    pub(crate) fn refresh_kernel_constants(&mut self) {
        use crate::dynamics::generated as g;
        if let Some(k) = self.kernel {
            let mut c = std::mem::take(&mut self.kernel_constants);
            g::refresh_constants(k, self, &mut c);
            self.kernel_constants = c;
            self.kernel_symmetric = g::has_symmetric_variant(k) && g::symmetric_bodies(self);
        } else {
            self.kernel_symmetric = false;
        }
    }
    /// Whether the generated kernel runs its variant for bodies symmetric about their frame's
    /// x-y plane (`h_z = I_xz = I_yz = 0` for every body; the thesis arm with its payloads),
    /// which the parameters decide anew on every change.
    pub fn generated_symmetric_variant(&self) -> bool {
        self.kernel.is_some() && self.kernel_symmetric
    }
}
