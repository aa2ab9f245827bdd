//! The one integration-test binary (one link instead of N on two cores).

// Index loops over samples and joints read like the formulas they check.
#![allow(clippy::needless_range_loop)]

mod setup;
mod util;

mod baseline;

mod candidates;
mod case4;
mod cli;
mod coarse_to_fine;
mod collision_calibrated;
mod collision_geometry;
mod collision_plan;
mod defaults;
mod errors;
mod kinematics;
mod layers;
mod limits;
mod moving_obstacles;
mod omega_floor;
mod online;
mod plot;
mod props;
mod python;
mod resolver;
mod robot;
mod robot_plan;
mod singularity;
mod size;
mod time_optimal;
mod trajectory;
mod uneven;
mod urdf;
mod urdf_collision;
mod urdf_import;
mod velocity;
mod view;
mod view_scene;
