//! The one integration-test binary (one link instead of N on two cores).

mod util;

mod cli;
mod errors;
mod kinematics;
mod plot;
mod props;
mod resolver;
mod singularity;
mod trajectory;
mod urdf;
mod velocity;
