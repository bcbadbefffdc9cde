//! Preallocated workspaces, one per algorithm family, and a bundle of all of them.

use super::{
    aba::AbaWs, coriolis::CoriolisWs, crba::CrbaWs, kinematics::KinematicsWs,
    regressor::RegressorWs, rnea::RneaWs,
};
use crate::model::Model;

/// All workspaces for one model; each algorithm borrows only its own part.
#[derive(Clone, Debug)]
pub struct Workspace {
    pub kinematics: KinematicsWs,
    pub rnea: RneaWs,
    pub crba: CrbaWs,
    pub aba: AbaWs,
    pub regressor: RegressorWs,
    pub coriolis: CoriolisWs,
}

impl Workspace {
    pub fn new(model: &Model) -> Self {
        Self {
            kinematics: KinematicsWs::new(model),
            rnea: RneaWs::new(model),
            crba: CrbaWs::new(model),
            aba: AbaWs::new(model),
            regressor: RegressorWs::new(model),
            coriolis: CoriolisWs::new(model),
        }
    }
}
