#![allow(clippy::unwrap_used)]
use super::*;

#[test]
fn a_python_pipeline_is_named_python_module_class() {
    let c = PythonController::parse("python:pkg.door_pursuit:DoorPursuit")
        .unwrap()
        .unwrap();
    assert_eq!(c.name(), "python:pkg.door_pursuit:DoorPursuit");
    assert_eq!(c.parts(), ("pkg.door_pursuit", "DoorPursuit"));
    assert!(PythonController::parse("laser").is_none());
    for bad in [
        "python:",
        "python:mod",
        "python:mod:",
        "python::Class",
        "python:1mod:Class",
        "python:mod.:Class",
        "python:mod:Cl-ass",
        "python:a:b:c",
    ] {
        let err = PythonController::parse(bad).unwrap().unwrap_err();
        assert!(err.contains("python:MODULE:CLASS"), "{bad}: {err}");
    }
}

#[test]
fn parsing_a_name_twice_gives_the_same_handle_and_one_interned_string() {
    let a = PythonController::parse("python:m:A").unwrap().unwrap();
    let b = PythonController::parse("python:m:A").unwrap().unwrap();
    assert_eq!(a, b);
    assert!(std::ptr::eq(a.name(), b.name()));
}

#[test]
fn numbers_reach_python_bit_for_bit_and_non_finite_ones_as_its_json_reads_them() {
    let mut line = String::new();
    list(
        &mut line,
        &[-0.0, 0.1, 1e-7, f64::INFINITY, f64::NEG_INFINITY],
        |l, &v| number(l, v),
    );
    assert_eq!(line, "[-0.0,0.1,1e-7,Infinity,-Infinity]");
    for v in [0.1_f64, 1.0 / 3.0, -2.5e-300, 123456.789] {
        let mut s = String::new();
        number(&mut s, v);
        assert_eq!(s.parse::<f64>().unwrap().to_bits(), v.to_bits(), "{s}");
    }
}

#[test]
fn an_answer_is_a_twist_clipped_to_the_environments_bounds_and_an_optional_stage() {
    let (twist, stage) = parse_answer("[0.25, -0.5]\n").unwrap();
    assert_eq!((twist.v_mps, twist.omega_radps, stage), (0.25, -0.5, None));
    let (twist, stage) = parse_answer("[9.0, -9.0, \"pass\"]").unwrap();
    assert_eq!(twist.v_mps, PYTHON_MAX_SPEED_MPS);
    assert_eq!(twist.omega_radps, -PYTHON_MAX_YAW_RATE_RADPS);
    assert_eq!(stage, Some(StageName::Pass));
    assert_eq!(
        parse_answer("[0, 0, \"done\"]").unwrap().1,
        Some(StageName::Done)
    );
}

#[test]
fn a_malformed_answer_is_an_error_that_quotes_it() {
    for bad in [
        "",
        "0.3",
        "[0.3]",
        "[\"a\", 0]",
        "[0, 0, \"flying\"]",
        "[0, 0, \"pass\", 1]",
    ] {
        let err = parse_answer(bad).unwrap_err();
        assert!(err.contains("the controller answered"), "{bad}: {err}");
    }
}

#[test]
fn a_stack_whose_interpreter_cannot_start_fails_its_first_tick_as_controller_failed() {
    let mut stack = PythonStack {
        controller: PythonController::parse("python:m:C").unwrap().unwrap(),
        host: Err("cannot start python3: not found".into()),
        scan: Vec::new(),
        stage: StageName::Detect,
        status: StageStatus::Running,
    };
    assert_eq!(stack.status().status, StageStatus::Running);
    let observations = {
        use crate::door_stack::tests::{observations, two_metres_before_the_door};
        observations(&two_metres_before_the_door(), false)
    };
    assert_eq!(stack.tick(&observations), Commands::default());
    assert_eq!(
        stack.status().status,
        StageStatus::Failed(StageFailure::ControllerFailed(StageName::Detect))
    );
}
