//! Resource use of recordings over a long run (its own test binary, so no other test's
//! threads are counted).
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests may panic

use doorsim_record::TrialRecorder;
use doorsim_stack::Pipeline;

fn threads() -> usize {
    std::fs::read_dir("/proc/self/task").map_or(0, |d| d.count())
}

#[test]
fn regression_each_recording_left_two_rerun_threads_running() {
    if threads() == 0 {
        return; // no /proc: not Linux
    }
    let dir = tempfile::tempdir().unwrap();
    let open = |trial: u64, has_camera: bool| {
        TrialRecorder::create(dir.path(), "s", Pipeline::Laser, trial, 7, 1, has_camera).unwrap()
    };
    // The first recording of each layout builds its blueprint (and rerun's leaked stream).
    drop(open(0, false));
    drop(open(1, true));
    let before = threads();
    for trial in 2..22 {
        drop(open(trial, trial % 2 == 0));
    }
    // Dropped streams end their threads asynchronously: give them a moment.
    let mut after = threads();
    for _ in 0..50 {
        if after <= before + 1 {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
        after = threads();
    }
    assert!(
        after <= before + 1,
        "20 recordings left {} threads running",
        after - before
    );
}
