//! Built-in worlds: the thesis's conference room and a random indoor world
//! generator; and obstacles hidden in a world after it was mapped.

mod conference;
mod hidden;
mod random;

pub use conference::{conference_room, ConferenceRoomConfig};
pub use hidden::{place_hidden, HiddenConfig, HiddenKind, HiddenObstacle, HiddenWorld};
pub use random::{random_indoor, RandomWorldConfig};

use crate::world::{World, WorldError};

/// Names of the built-in worlds with one line on each.
pub const BUILTIN: &[(&str, &str)] = &[
    (
        "conference_room",
        "the thesis's conference room: 10 m × 8 m, a long meeting table (seen as legs), tables and chairs along the walls, a door to a corridor",
    ),
    (
        "conference_room_solid",
        "the same room with every table a solid block down to the floor",
    ),
    (
        "random-SEED",
        "a random indoor world (rooms, a corridor, doors, furniture) from the integer SEED, e.g. random-7",
    ),
];

/// A built-in world by name (see [`BUILTIN`]).
pub fn builtin(name: &str) -> Result<World, WorldError> {
    match name {
        "conference_room" => conference_room(&ConferenceRoomConfig::default()),
        "conference_room_solid" => conference_room(&ConferenceRoomConfig { solid_tables: true }),
        _ => {
            if let Some(seed) = name.strip_prefix("random-") {
                let seed: u64 = seed
                    .parse()
                    .map_err(|_| WorldError::UnknownWorld(name.to_string()))?;
                random_indoor(&RandomWorldConfig::default(), seed)
            } else {
                Err(WorldError::UnknownWorld(name.to_string()))
            }
        }
    }
}
