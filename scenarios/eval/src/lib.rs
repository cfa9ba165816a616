//! Evaluations that reproduce the seeds' experiments in the simulator, and the speed
//! bench: `laser_eval` (seed 000's LaserDoors protocol, data sets, and §6's depth-camera
//! virtual scan), `bench` (LiDAR, physics, whole trials, detector, camera).

pub mod bench;
pub mod laser_eval;
