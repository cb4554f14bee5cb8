//! Path following for the differential drive.

mod regulated_pure_pursuit;

pub use regulated_pure_pursuit::{
    cross_track_error_m, ControlOutput, ControlState, CrossTrackStats, RegulatedPurePursuit,
    RppConfig,
};
