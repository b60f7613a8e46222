//! The simulation core: the paper's closed loop as an exact hybrid system.
//!
//! This module knows nothing of rendering, windows or files: it takes a
//! [`Problem`] and [`SimOptions`] and returns a [`Run`]. Layers above it
//! (scenario I/O, renderer, UI, CLI) depend on it, never the other way round.
//!
//! - [`model`]: unicycle (2.1), point N, errors (2.4), laws (3.1)–(3.2).
//! - [`reference`](mod@reference): reference trajectories with exact derivatives and v_max.
//! - [`robot`]: actuator limits and gains, disturbance, digital controller.
//! - [`schedule`]: periodic, listed and random widths Δ_k, and the impulsive
//!   limit Δ → 0 (its jump in `impulse`).
//! - [`solver`]: Dormand–Prince 5(4) steps with dense output.
//! - [`digital`]: the sampled-data loop (exact arcs between input changes).
//! - [`hybrid`]: the event-exact integrator (switching instants, boundary
//!   crossings, Filippov sliding) and the metrics.
//! - [`theorem`]: condition (3.3) as printed and as the proof needs it.

pub mod digital;
pub mod hybrid;
mod impulse;
pub mod model;
pub mod reference;
pub mod robot;
pub mod schedule;
mod short;
pub mod solver;
mod splitmix;
pub mod theorem;

pub use hybrid::{
    simulate, simulate_into, Metrics, NoSamples, PeriodContraction, Run, Sample, SampleSink,
    SimError, SimOptions, SolverStats, Transition,
};
pub use model::{
    error_rate, Controller, ControllerKind, Input, InsideLaw, Kinematics, Mode, Pose, Problem,
    Robot, SwitchingSet,
};
pub use reference::Reference;
pub use robot::{Actuators, Digital, Disturbance, SatPattern, Saturation, Trigger, Wheels};
pub use schedule::Schedule;
pub use short::{Approx, Short};
pub use theorem::TheoremCheck;
