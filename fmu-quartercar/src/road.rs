//! The quarter car's built-in road profiles: the definitions live in the `road-profiles` crate
//! (one copy of each formula, shared with the `road` FMU); re-exported here under their old
//! path.
pub use road_profiles::{Road, RoadKind, RoadSegment};
