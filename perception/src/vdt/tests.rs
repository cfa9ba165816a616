//! Unit tests of the VDT estimator on synthetic images.
