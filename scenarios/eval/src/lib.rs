//! Evaluations that reproduce the seeds' experiments in the simulator, and the speed
//! bench: `laser_eval` (seed 000's LaserDoors protocol, data sets, and §6's depth-camera
//! virtual scan), `seed001` (seed 001 §4's 150 traversals: safe passages, clearances,
//! centring, beside the paper's figures), `seed002` (seed 002 §5's door opening), `rgbd`
//! (seed 003's Tables 2–5 on rendered frames; `rgbd_hard`: the hard cases it names), `seed003` (seed 003's recogniser in the
//! loop: passages and gating), `bench` (LiDAR, physics, whole trials, detector, camera);
//! `stats` holds the order statistics they share.

pub mod bench;
pub mod handle_data;
pub mod laser_eval;
pub mod playbot_bench;
pub mod rgbd;
pub mod rgbd_hard;
pub mod seed001;
pub mod seed002;
pub mod seed003;
mod stats;
