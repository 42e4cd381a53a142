//! The report's sections, one file each, in the order the report gives them.

pub(crate) mod calibration;
pub(crate) mod comparison;
pub(crate) mod depth_time;
pub(crate) mod experiments;
pub(crate) mod new_target;
pub(crate) mod provenance;
pub(crate) mod speed;
pub(crate) mod sph_target;
pub(crate) mod user_bands;
pub(crate) mod user_coverage;
pub(crate) mod user_histories;
pub(crate) mod user_laws;
