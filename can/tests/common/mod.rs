//! Set-up shared by the link tests: the screw-cable MPC, the board's estimator and law.
#![allow(dead_code)]

use nalgebra::SVector;
use sinew_actuators::{tasks, ScrewCableSea};
use sinew_can::node::{Node, NodeConfig};
use sinew_can::profile::FrameProfile;
use sinew_can::protocol::NodeId;
use sinew_costs::StepReference;
use sinew_ddp::{ControlBounds, Mpc, Options, Problem};
use sinew_dynamics::{Discretized, Rk4};
use sinew_executor::{
    sim_estimator, Estimator, FeedbackLaw, SafeMode, SimBackend, SimConfig, TwoMassSim,
};

pub const HORIZON: usize = 60;
pub const STEP: f64 = 0.3; // rad
pub const DURATION: f64 = 0.3; // s

pub type Task = tasks::OutputTracking<4, 1, StepReference<1>>;
pub type Dyn = Discretized<ScrewCableSea, Rk4>;
pub type Board = Node<Estimator, TwoMassSim<ScrewCableSea>, 4, 2>;

pub fn node_id() -> NodeId {
    NodeId::new(1).unwrap()
}

pub fn mpc() -> Mpc<Dyn, Task, 4, 1> {
    let nominal = ScrewCableSea::paper();
    let step = StepReference {
        before: SVector::from([0.0]),
        after: SVector::from([STEP]),
        step_knot: 0,
    };
    let problem = Problem::new(
        Discretized::new(nominal, Rk4, 1e-3).with_substeps(4),
        tasks::position(&nominal, step),
        HORIZON,
    )
    .with_bounds(ControlBounds::symmetric(SVector::from([10.0])));
    Mpc::new(problem, Options::default(), 2).unwrap()
}

pub fn estimator() -> Estimator {
    let mut linear = ScrewCableSea::paper();
    linear.parameters.coulomb_friction = 0.0;
    let p = linear.parameters;
    sim_estimator(
        linear,
        p.reduction,
        p.stiffness,
        &SimConfig::default(),
        5000.0,
    )
    .unwrap()
}

pub fn law<const CAP: usize>() -> FeedbackLaw<4, 1, CAP> {
    FeedbackLaw::symmetric(SVector::from([10.0]), SafeMode::ZeroInput).unwrap()
}

pub fn board() -> Board {
    let plant = SimBackend::new(ScrewCableSea::paper(), SimConfig::default());
    Node::new(
        NodeConfig::new(node_id()),
        FrameProfile::two_mass(),
        law(),
        estimator(),
        plant,
    )
    .unwrap()
}
