//! Model Exchange instances of the Reference FMUs: the state machine (Event Mode after
//! initialisation, Continuous-Time Mode after the event iteration), the continuous part
//! read and set, and the calls each mode forbids refused before they reach the FMU.

mod common;

use common::fmu_path;
use fmi::{Experiment, Fmu, FmuError, InstanceState, Interface};

fn experiment() -> Experiment {
    Experiment {
        start_time: 0.0,
        stop_time: None,
        tolerance: None,
    }
}

#[test]
fn bouncing_ball_through_the_model_exchange_calls_fmi_2_and_3() {
    for version in ["fmi2", "fmi3"] {
        let fmu = Fmu::unpack(fmu_path(version, "BouncingBall")).expect("unpack");
        let mut ball = fmu.instantiate_model_exchange("ball", |_| {}).expect("ME");
        assert_eq!(ball.interface(), Interface::ModelExchange);
        assert_eq!(ball.model_exchange_sizes().expect("sizes"), (2, 1));
        ball.enter_initialization_mode(&experiment())
            .expect("enter");
        ball.exit_initialization_mode().expect("exit");
        assert_eq!(ball.state(), InstanceState::EventMode, "{version}");
        // Continuous-Time Mode calls are refused in Event Mode, without the FMU.
        assert!(matches!(
            ball.set_time(0.0),
            Err(FmuError::InvalidState { .. })
        ));
        assert!(matches!(
            ball.do_step(0.0, 0.1),
            Err(FmuError::InvalidState { .. })
        ));
        let update = ball.update_discrete_states().expect("update");
        assert!(!update.discrete_states_need_update && !update.terminate_simulation);
        assert_eq!(update.next_event_time, None);
        ball.enter_continuous_time_mode().expect("continuous");

        let (mut x, mut dx, mut z) = ([0.0; 2], [0.0; 2], [0.0; 1]);
        ball.get_continuous_states(&mut x).expect("states");
        assert_eq!(x, [1.0, 0.0], "{version}: h, v");
        ball.get_derivatives(&mut dx).expect("derivatives");
        assert_eq!(dx, [0.0, -9.81], "{version}: v, g");
        ball.set_time(0.5).expect("time");
        ball.set_continuous_states(&[-0.1, -4.9]).expect("set");
        ball.get_event_indicators(&mut z).expect("indicators");
        assert_eq!(z, [-0.1], "{version}: the height is the indicator");
        let step = ball.completed_integrator_step().expect("completed");
        assert!(!step.terminate_simulation);

        // The bounce: Event Mode, the update reverses the speed.
        ball.enter_event_mode().expect("event mode");
        let update = ball.update_discrete_states().expect("update");
        assert!(update.values_of_continuous_states_changed, "{version}");
        ball.get_continuous_states(&mut x).expect("states");
        assert!(
            x[0] >= 0.0 && (x[1] - 4.9 * 0.7).abs() < 1e-12,
            "{version}: {x:?}"
        );
        ball.enter_continuous_time_mode().expect("continuous");
        ball.terminate().expect("terminate");
    }
}

#[test]
fn a_co_simulation_instance_has_no_model_exchange_calls() {
    let fmu = Fmu::unpack(fmu_path("fmi3", "Dahlquist")).expect("unpack");
    let mut cs = fmu.instantiate("cs", |_| {}).expect("CS");
    assert_eq!(cs.interface(), Interface::CoSimulation);
    let mut x = [0.0];
    match cs.get_continuous_states(&mut x) {
        Err(error @ FmuError::InvalidState { .. }) => {
            assert!(error.to_string().contains("not Model Exchange"), "{error}")
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn stair_announces_its_time_events_and_asks_to_end() {
    for version in ["fmi2", "fmi3"] {
        let fmu = Fmu::unpack(fmu_path(version, "Stair")).expect("unpack");
        let mut stair = fmu.instantiate_model_exchange("stair", |_| {}).expect("ME");
        stair
            .enter_initialization_mode(&experiment())
            .expect("enter");
        stair.exit_initialization_mode().expect("exit");
        let update = stair.update_discrete_states().expect("update");
        assert_eq!(update.next_event_time, Some(1.0), "{version}");
        stair.enter_continuous_time_mode().expect("continuous");
        let mut terminated_at = None;
        for second in 1..=12 {
            let t = f64::from(second);
            stair.set_time(t).expect("time");
            stair.enter_event_mode().expect("event mode");
            let update = stair.update_discrete_states().expect("update");
            if update.terminate_simulation {
                terminated_at = Some(t);
                break;
            }
            assert_eq!(update.next_event_time, Some(t + 1.0), "{version}");
            stair.enter_continuous_time_mode().expect("continuous");
        }
        assert_eq!(terminated_at, Some(9.0), "{version}");
        assert!(matches!(
            stair.enter_continuous_time_mode(),
            Err(FmuError::InvalidState { .. })
        ));
        stair.terminate().expect("terminate after the request");
    }
}
