//! The inertial parameters of a model: the bodies' own inertias, the attached payloads and
//! the effective inertias (own + payloads) the algorithms read.

use super::{unknown, Inertia, Model, ModelError, Payload, PARAMS_PER_BODY};

impl Model {
    fn validate_inertia(&self, body: &str, inertia: &Inertia) -> Result<(), ModelError> {
        if self.lenient {
            inertia.validate_basic(body)
        } else {
            inertia.validate(body)
        }
    }
    /// Effective inertia of body `i` (own + payloads).
    pub fn inertia(&self, i: usize) -> &Inertia {
        &self.inertias[i]
    }
    /// Own inertia of body `i`, without payloads.
    pub fn own_inertia(&self, i: usize) -> &Inertia {
        &self.own[i]
    }
    /// The full parameter vector `pi` (effective: own + payloads), 10 per body.
    pub fn parameters(&self) -> Vec<f64> {
        let mut p = vec![0.0; self.n_parameters()];
        self.write_parameters(&mut p);
        p
    }
    pub fn write_parameters(&self, out: &mut [f64]) {
        for (i, inertia) in self.inertias.iter().enumerate() {
            inertia.write_parameters(&mut out[PARAMS_PER_BODY * i..PARAMS_PER_BODY * (i + 1)]);
        }
    }
    /// Sets the effective parameters to `pi` (payloads stay attached; the bodies' own
    /// inertias absorb the difference). Each body's result must be physically consistent.
    pub fn set_parameters(&mut self, pi: &[f64]) -> Result<(), ModelError> {
        if pi.len() != self.n_parameters() {
            return Err(ModelError::Length {
                what: "parameter vector".into(),
                got: pi.len(),
                expected: self.n_parameters(),
            });
        }
        for i in 0..self.dof() {
            let eff = Inertia::from_parameters(&pi[PARAMS_PER_BODY * i..PARAMS_PER_BODY * (i + 1)]);
            self.validate_inertia(&self.joints[i].body, &eff)?;
        }
        for i in 0..self.dof() {
            let eff = Inertia::from_parameters(&pi[PARAMS_PER_BODY * i..PARAMS_PER_BODY * (i + 1)]);
            self.own[i] = eff.sub(&self.payload_sum(i));
        }
        self.refresh_inertias();
        Ok(())
    }
    /// Sets the effective parameters of body `i` to `p` (10 entries) without any
    /// consistency check and without allocating: for controllers whose model holds
    /// *estimates*, which may leave the physical set during adaptation. The body's own
    /// inertia absorbs the difference from its payloads.
    pub fn set_body_parameters_unchecked(&mut self, i: usize, p: &[f64]) {
        self.set_body_parameters_deferred(i, p);
        self.refresh_kernel_constants();
    }
    /// [`Model::set_body_parameters_unchecked`] without refreshing the kernel constants: for
    /// updates of several bodies at once, which call [`Model::refresh_kernel_constants`] after
    /// the last (the kernels read stale terms until then).
    pub(crate) fn set_body_parameters_deferred(&mut self, i: usize, p: &[f64]) {
        let eff = Inertia::from_parameters(p);
        let mut own = eff;
        for pl in self.payloads.iter().filter(|pl| pl.body == i) {
            own = own.sub(&pl.inertia);
        }
        self.own[i] = own;
        self.inertias[i] = eff;
    }
    /// Sets body `i`'s own inertia (payloads stay attached).
    pub fn set_body_inertia(&mut self, i: usize, inertia: Inertia) -> Result<(), ModelError> {
        self.check_body(i)?;
        self.validate_inertia(&self.joints[i].body, &inertia.add(&self.payload_sum(i)))?;
        self.own[i] = inertia;
        self.refresh_inertias();
        Ok(())
    }
    /// Attaches a payload; returns its index in [`Model::payloads`].
    pub fn attach_payload(&mut self, payload: Payload) -> Result<usize, ModelError> {
        self.check_body(payload.body)?;
        payload.inertia.validate(&payload.name)?;
        if self.payloads.iter().any(|p| p.name == payload.name) {
            return Err(ModelError::DuplicateName {
                what: "payload",
                name: payload.name,
            });
        }
        self.payloads.push(payload);
        self.refresh_inertias();
        Ok(self.payloads.len() - 1)
    }
    /// Detaches the payload named `name` and returns it.
    pub fn detach_payload(&mut self, name: &str) -> Result<Payload, ModelError> {
        let k = self
            .payloads
            .iter()
            .position(|p| p.name == name)
            .ok_or_else(|| {
                unknown(
                    "payload",
                    name,
                    self.payloads.iter().map(|p| p.name.as_str()),
                )
            })?;
        let p = self.payloads.remove(k);
        self.refresh_inertias();
        Ok(p)
    }
    pub fn payloads(&self) -> &[Payload] {
        &self.payloads
    }
    fn payload_sum(&self, i: usize) -> Inertia {
        self.payloads
            .iter()
            .filter(|p| p.body == i)
            .fold(Inertia::zero(), |acc, p| acc.add(&p.inertia))
    }
    fn refresh_inertias(&mut self) {
        for i in 0..self.dof() {
            self.inertias[i] = self.own[i].add(&self.payload_sum(i));
        }
        self.refresh_kernel_constants();
    }
}
