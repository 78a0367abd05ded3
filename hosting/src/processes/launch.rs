//! Starting a run of processes: the run's services, one process per component (its
//! parameter and launch files written first), the components the master steps set up,
//! and the handshake.

use std::fs::File;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use transport::wiring::Wiring;
use transport::{Launch as LaunchFile, ProducerInfo, WaitStrategy};

use super::super::local::Local;
use super::super::phases::{timed, Phases};
use super::super::spawn;
use super::super::watchdog::Watchdog;
use super::super::{Fault, FaultKind, Placement};
use super::os::cpu_set;
use super::wiring::wiring_of;
use super::{ComponentProcess, Launch, Processes, RunFiles};
use crate::latency::LatencyRecorder;
use scenario::{params_file, run_folder, Scenario};

impl Processes {
    /// Creates the run's services, spawns one process per component, and waits until
    /// every one has connected and announced itself.
    /// `phases` gets the time it took to create the services, spawn the processes and
    /// hear from each (also when the handshake fails).
    pub fn launch(
        scenario: &Scenario,
        launch: &Launch,
        phases: &mut Phases,
    ) -> Result<Self, Vec<Fault>> {
        let master_fault = |detail: String| {
            vec![Fault {
                component: "orchestrator".into(),
                kind: FaultKind::Transport,
                detail,
            }]
        };
        let wiring = wiring_of(scenario);
        let (flavor, events_chosen_by) = event_flavor(scenario);
        let strategy = scenario.run.wait;
        let exchange = timed(&mut phases.services_s, || {
            transport::create_master(launch.prefix, &wiring, flavor, strategy)
        })
        .map_err(|e| master_fault(e.to_string()))?;
        let spawn_started = Instant::now();
        let cpus = cpu_set(launch.cpus)
            .map_err(|e| master_fault(format!("cannot pin to CPUs {:?}: {e}", launch.cpus)))?;
        // A component waits for its next tick at most: the others' start-up, the step
        // timeout (twice: its producers' and its own), and, when paced slower than real
        // time, the step's wall time.
        let paced_step = scenario.run.pacing.map_or(Duration::ZERO, |p| {
            Duration::from_secs_f64((scenario.run.step_size / p.factor).min(86_400.0))
        });
        let idle_timeout = if launch.controlled {
            // A paused run is silent for as long as its user likes; a master that is
            // gone is still noticed at once (its components check their parent).
            Duration::from_secs(86_400)
        } else {
            scenario.run.startup_timeout
                + scenario.run.step_timeout * 2
                + paced_step
                + Duration::from_secs(5)
        };
        let dir = launch.run_dir.join(run_folder::COMPONENTS_FOLDER);
        // Before any process starts: each opens the file at its start, if it exists.
        let live = if launch.controlled || !scenario.overrides.is_empty() {
            std::fs::create_dir_all(&dir)
                .and_then(|()| crate::overrides::LiveWriter::create(&dir))
                .map(Some)
                .map_err(|e| {
                    vec![Fault {
                        component: "orchestrator".into(),
                        kind: FaultKind::Unwritable,
                        detail: format!("cannot create {}: {e}", crate::overrides::LIVE_FILE),
                    }]
                })?
        } else {
            None
        };
        // The components the master steps: set up first, before any process waits.
        let mut locals = Vec::new();
        let mut local_of = vec![None; scenario.components.len()];
        for (index, spec) in scenario.components.iter().enumerate() {
            if !wiring.in_master[index] || scenario.host_of(index).is_some() {
                continue;
            }
            write_parameters(spec, &dir).map_err(|f| vec![f])?;
            local_of[index] = Some(locals.len());
            locals.push(Local::set_up(scenario, index, &launch.calls).map_err(|f| vec![f])?);
        }
        // The components on other hosts, before any process here waits for a tick.
        let remotes = if scenario.has_remote() {
            let started = timed(&mut phases.handshake_s, || {
                crate::remote::Remotes::start(scenario, &wiring, idle_timeout)
            })?;
            Some(started)
        } else {
            None
        };
        let remote_of = (0..scenario.components.len())
            .map(|c| remotes.as_ref().and_then(|r| r.index_of(c)))
            .collect();
        let mut processes = Vec::new();
        let mut process_of = vec![None; scenario.components.len()];
        for (index, spec) in scenario.components.iter().enumerate() {
            if wiring.in_master[index] {
                continue;
            }
            let told = Told {
                dir: &dir,
                live: live.as_ref().map(|l| l.path()),
                index,
                flavor,
                strategy,
                idle_timeout,
                cpus,
            };
            match start_one(spec, &wiring, launch, &told) {
                Ok(process) => {
                    process_of[index] = Some(processes.len());
                    processes.push(process);
                }
                Err(fault) => {
                    // Those started already would wait for their first tick in vain.
                    kill_all(&mut processes);
                    return Err(vec![fault]);
                }
            }
        }
        let pids = processes.iter().map(|p| p.child.id()).collect();
        let watchdog = match Watchdog::start(launch.prefix, flavor, pids) {
            Ok(w) => w,
            Err(e) => {
                kill_all(&mut processes);
                return Err(master_fault(e.to_string()));
            }
        };
        let mut backend = Processes {
            exchange,
            scratch: wiring
                .components
                .iter()
                .map(|c| vec![0.0; c.outputs])
                .collect(),
            compute: vec![LatencyRecorder::new(); scenario.components.len()],
            output_names: scenario
                .components
                .iter()
                .map(|c| c.description.outputs().map(|v| v.name.clone()).collect())
                .collect(),
            processes,
            process_of,
            locals,
            local_of,
            remotes,
            remote_of,
            calls: launch.calls.clone(),
            ended: Vec::new(),
            step_order: super::step_orders(&wiring),
            wiring,
            strategy,
            step_timeout: scenario.run.step_timeout,
            placement: Placement {
                events: flavor.as_str(),
                events_chosen_by,
                wait: strategy.as_str(),
                cpus: launch.cpus.to_vec(),
                cpus_chosen_by: launch.cpus_chosen_by,
            },
            watchdog,
            live,
            _run_files: RunFiles(launch.prefix.clone()),
        };
        phases.spawn_s += crate::phases::seconds(spawn_started.elapsed());
        timed(&mut phases.handshake_s, || {
            backend.await_ready(scenario.run.startup_timeout)
        })?;
        if let Some(priority) = launch.realtime.priority {
            for process in &backend.processes {
                super::os::raise(process.child.id(), priority);
            }
        }
        // Every file of the run exists now: none of them is anyone else's business.
        transport::make_run_files_private(launch.prefix);
        Ok(backend)
    }
}

/// What a component process is told besides its own spec: where its files go, its place
/// in the scenario, how the run waits and on which CPUs.
struct Told<'a> {
    dir: &'a Path,
    /// The run's live file of overrides, if it can have any.
    live: Option<&'a Path>,
    index: usize,
    flavor: transport::EventFlavor,
    strategy: WaitStrategy,
    idle_timeout: Duration,
    cpus: Option<nix::sched::CpuSet>,
}

/// Writes one component's parameter and launch files and starts its process. A file
/// that cannot be written (a full disk) is the run's results lost, not the component's
/// death.
fn start_one(
    spec: &scenario::ComponentSpec,
    wiring: &Wiring,
    launch: &Launch,
    told: &Told,
) -> Result<ComponentProcess, Fault> {
    let fault = |kind: FaultKind, detail: String| Fault {
        component: spec.name.clone(),
        kind,
        detail,
    };
    let unwritable = |path: &Path, e: &dyn std::fmt::Display| {
        fault(
            FaultKind::Unwritable,
            format!("cannot write {}: {e}", path.display()),
        )
    };
    let params_path = write_parameters(spec, told.dir)?;
    let launch_path = told.dir.join(run_folder::launch_file_name(&spec.name));
    let stderr_path = told.dir.join(format!("{}.stderr.log", spec.name));
    let component_wiring = wiring.components[told.index].clone();
    let producers = component_wiring
        .upstream()
        .iter()
        .filter_map(|p| wiring.index(p))
        .map(|i| ProducerInfo {
            name: wiring.components[i].name.clone(),
            timing: wiring.components[i].timing,
            outputs: wiring.components[i].outputs,
        })
        .collect();
    let file = LaunchFile {
        protocol: transport::samples::PROTOCOL_VERSION,
        prefix: launch.prefix.as_str().to_string(),
        root: launch.prefix.root().to_path_buf(),
        events: told.flavor.as_str().to_string(),
        wait: told.strategy.as_str().to_string(),
        index: told.index,
        master_pid: std::process::id(),
        idle_timeout: told.idle_timeout.as_secs_f64(),
        parameters: params_path.clone(),
        wiring: component_wiring,
        producers,
        // A program reads its tunable parameters' overrides from it; a built-in component
        // process finds it beside its launch file, for its inputs and outputs too.
        overrides: told
            .live
            .filter(|_| spec.description.tunables().next().is_some())
            .map(Path::to_path_buf),
    };
    file.write(&launch_path)
        .map_err(|e| fault(FaultKind::Unwritable, e.to_string()))?;
    let stderr = File::create(&stderr_path).map_err(|e| unwritable(&stderr_path, &e))?;
    let command = spawn::component_command(
        spec.kind.as_ref(),
        &spec.name,
        spec.description.role,
        launch.executable,
    );
    let child =
        spawn::spawn(command, &launch_path, stderr, told.cpus, launch.realtime).map_err(|e| {
            fault(
                FaultKind::Died,
                format!(
                    "cannot start its process ({}): {e}",
                    spawn::program_of(spec.kind.as_ref(), launch.executable)
                ),
            )
        })?;
    Ok(ComponentProcess {
        index: told.index,
        name: spec.name.clone(),
        kind_label: spec.kind.label(),
        child,
        exit: None,
        stderr_path,
        fingerprint: spec.kind.fingerprint(),
        hung: false,
        terminated: false,
    })
}

/// Writes a component's parameter file into `dir`; a file that cannot be written (a full
/// disk) is the run's results lost, not the component's failure.
fn write_parameters(spec: &scenario::ComponentSpec, dir: &Path) -> Result<PathBuf, Fault> {
    let path = dir.join(run_folder::params_file_name(&spec.name));
    std::fs::create_dir_all(dir)
        .and_then(|()| params_file::write(&path, &spec.parameters))
        .map_err(|e| Fault {
            component: spec.name.clone(),
            kind: FaultKind::Unwritable,
            detail: format!("cannot write {}: {e}", path.display()),
        })?;
    Ok(path)
}

/// Kills and reaps processes started before the run could begin, each freed from the
/// run's scheduling and CPUs, and the master too before it reaps (see
/// [`Processes::kill_and_reap`]).
fn kill_all(processes: &mut [ComponentProcess]) {
    for p in processes.iter_mut() {
        super::os::release(p.child.id());
        let _ = p.child.kill();
    }
    super::os::release(0);
    for p in processes.iter_mut() {
        let _ = p.child.wait();
    }
}

/// What carries the run's notifications, and why: the config's choice, unless a component
/// is external — iceoryx2's bindings for other languages speak only its `ipc` service,
/// whose events are Unix datagrams.
fn event_flavor(scenario: &Scenario) -> (transport::EventFlavor, String) {
    let external = scenario.components.iter().find(|c| {
        matches!(
            c.kind.process(),
            scenario::kinds::ProcessEntry::Program { .. }
        )
    });
    match external {
        Some(c) => (
            transport::EventFlavor::Datagram,
            format!(
                "external component '{}': iceoryx2's bindings for other languages speak datagram events only",
                c.name
            ),
        ),
        None => (scenario.run.events, "the config".to_string()),
    }
}
