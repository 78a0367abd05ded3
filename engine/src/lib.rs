//! The engine of the bench: one scenario, run end to end.
//!
//! * [`config`] reads a scenario config (TOML with `extends`) and validates it against the
//!   component descriptions, every mistake with file, line and key;
//! * [`master`] is the fixed-step algorithm and [`master::plan`] the order it steps in;
//! * [`hosting`] is where the components live (in-process, or a process each over the
//!   iceoryx2 transport), behind one [`hosting::Backend`];
//! * [`observers`] see every step (the CSV log) and sum a run up (latency, summary);
//! * [`verdicts`] judge a run by the criteria its scenario declares;
//! * [`execution`] ties them into one run with its folder of results ([`run_dir`]; the
//!   process writing one is named by [`owner`]), and [`realtime`] gives a paced run the
//!   real-time privileges Linux permits;
//! * [`external`] hosts programs in other languages as components, and [`conformance`]
//!   checks any component process against the wire protocol;
//! * [`replay`] plays a recorded log back as a component and re-runs one against it;
//! * [`variant_process`] runs a study's variant in a process of its own.

pub mod config;
pub mod conformance;
pub mod execution;
pub mod external;
pub mod fmu;
pub mod hosting;
pub mod inputs_file;
pub mod kinds;
pub mod master;
pub mod observers;
pub mod owner;
pub mod params_file;
pub mod phases;
pub mod realtime;

pub mod replay;
pub mod run_dir;
pub mod signals;
pub mod variant_process;
pub mod verdicts;
