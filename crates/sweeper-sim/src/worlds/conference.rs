//! The conference room the thesis mapped with its TurtleBot, rebuilt at 5 cm.
//!
//! A 10 m × 8 m room (interior) with a 4 m × 1.2 m meeting table in the
//! middle, two side tables along the far wall, chairs along the walls, a
//! cabinet, and a 0.9 m door into a corridor. By default the tables are legs
//! under an overhanging top 0.75 m high, which is what a camera at 0.3 m sees
//! (the thesis's maps show the legs); `solid_tables` makes each a block.
//!
//! The same geometry is stated for people in maps/conference_room.world.yaml;
//! tests/conference_room_description.rs rasterises that file independently
//! and requires this world and maps/conference_room.pgm to match it.

use crate::world::{Canvas, Extent, World, WorldError};
use sweeper_map::{CellState, OccupancyGrid, Pose2};

/// Options for [`conference_room`].
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ConferenceRoomConfig {
    /// Tables as solid blocks down to the floor instead of legs + top.
    pub solid_tables: bool,
}

/// Grid resolution of the built-in worlds, m (the thesis's 5 cm maps).
pub const RESOLUTION_M: f64 = 0.05;

/// Builds the conference room. The grid's origin is (0, 0); the room interior
/// spans x ∈ [0.3, 10.3], y ∈ [2.0, 10.0]; the corridor y ∈ [0.3, 1.8].
pub fn conference_room(cfg: &ConferenceRoomConfig) -> Result<World, WorldError> {
    let (w, h) = (212, 204); // 10.6 m × 10.2 m
    let mut c = Canvas::new(w, h, RESOLUTION_M, Extent::WALL);
    // Room and corridor interiors.
    c.rect(0.3, 2.0, 10.3, 10.0, Extent::EMPTY);
    c.rect(0.3, 0.3, 6.0, 1.8, Extent::EMPTY);
    // The door (0.9 m) through the 0.2 m wall between them.
    c.rect(1.0, 1.75, 1.9, 2.05, Extent::EMPTY);
    let solid = cfg.solid_tables;
    // Meeting table: 4.0 × 1.2 m, 0.75 m high, six legs.
    c.table(5.3, 6.0, 4.0, 1.2, 0.75, 3, solid);
    // Side tables along the far (top) wall, 1.6 × 0.6 m, 0.72 m high.
    c.table(2.6, 9.65, 1.6, 0.6, 0.72, 2, solid);
    c.table(7.6, 9.65, 1.6, 0.6, 0.72, 2, solid);
    // A cabinet on the right wall, 0.5 × 1.2 m, 1.0 m high.
    c.rect(9.8, 3.4, 10.3, 4.6, Extent::block(1.0));
    // Chairs (0.5 m square, seats seen as blocks 0.45 m high) along the walls.
    let chair = Extent::block(0.45);
    for y in [4.2, 5.0, 5.8, 6.6] {
        c.rect(0.35, y, 0.85, y + 0.5, chair);
    }
    for x in [6.4, 7.2, 8.0] {
        c.rect(x, 2.05, x + 0.5, 2.55, chair);
    }
    for y in [6.8, 7.6] {
        c.rect(9.75, y, 10.25, y + 0.5, chair);
    }
    let grid = OccupancyGrid::new(w, h, RESOLUTION_M, Pose2::IDENTITY, CellState::Free)
        .map_err(|e| WorldError::BadParams(e.to_string()))?;
    World::from_extents(grid, c.extents, Some(Pose2::new(1.45, 2.8, 0.0)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn room_has_the_described_layout() {
        let legs = conference_room(&ConferenceRoomConfig::default()).unwrap();
        let solid = conference_room(&ConferenceRoomConfig { solid_tables: true }).unwrap();
        // Under the meeting table's middle: free with legs, blocked when solid.
        let (col, row) = legs.cell_of(5.3, 6.0);
        assert!(!legs.is_blocked(col, row));
        assert!(solid.is_blocked(col, row));
        // The top is there, above the robot.
        let e = legs.extent(col, row).unwrap();
        assert!(e.contains_height(0.73) && !e.contains_height(0.3));
        // The door is open and the walls around it are closed.
        let (dc, dr) = legs.cell_of(1.45, 1.9);
        assert!(!legs.is_blocked(dc, dr));
        let (wc, wr) = legs.cell_of(3.0, 1.9);
        assert!(legs.is_blocked(wc, wr));
        // Room interior 10 × 8 m: free space is most of it.
        let free = legs.blocked().iter().filter(|b| !**b).count() as f64 * 0.0025;
        assert!(free > 70.0 && free < 90.0, "free area {free} m²");
        let s = legs.start().unwrap();
        assert!(legs.disc_is_free(s.x, s.y, 0.177));
    }
}
