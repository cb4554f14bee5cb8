# The conference room: sweeper's built-in world `conference_room` (and
# maps/conference_room.yaml / .pgm, the map of it), stated as geometry.
#
# Read from the world generator (crates/sweeper-sim/src/worlds/conference.rs)
# and checked against it and against the shipped map by
# crates/sweeper-sim/tests/conference_room_description.rs, which rasterises
# this file with its own code. Change the room here and there together.
#
# Frame: x to the right, y up (ROS map frame), metres; the grid's origin
# (0, 0) is its lower-left corner. Every box is [x0, x1] × [y0, y1]; a cell
# of the 5 cm grid belongs to a box when the cell's centre lies in the box.

resolution_m: 0.05
# 212 × 204 cells.
size_m: [10.6, 10.2]
# The default pose of the robot (x, y in metres, yaw in radians): in the
# room, just inside the door.
start: [1.45, 2.8, 0.0]

# Everything that is not listed under `free` is wall, floor to ceiling.
free:
  # 10 m × 8 m
  - { name: room, x: [0.3, 10.3], y: [2.0, 10.0] }
  # 5.7 m × 1.5 m, below the room
  - { name: corridor, x: [0.3, 6.0], y: [0.3, 1.8] }
  # 0.9 m wide, through the 0.2 m wall between corridor and room
  - { name: door, x: [1.0, 1.9], y: [1.75, 2.05] }

# Furniture, each a box from bottom_m to top_m above the floor. Listed in
# drawing order: a later box replaces an earlier one in the cells they share
# (the legs stand under the table tops).
furniture:
  # Meeting table, 4.0 m × 1.2 m centred at (5.3, 6.0), 0.75 m high: a top
  # 4 cm thick over six legs 0.1 m square, 8 cm in from the top's edges.
  - { name: meeting table top, x: [3.3, 7.3], y: [5.4, 6.6], bottom_m: 0.71, top_m: 0.75 }
  - { name: meeting table leg, x: [3.38, 3.48], y: [5.48, 5.58], bottom_m: 0.0, top_m: 0.75 }
  - { name: meeting table leg, x: [3.38, 3.48], y: [6.42, 6.52], bottom_m: 0.0, top_m: 0.75 }
  - { name: meeting table leg, x: [5.25, 5.35], y: [5.48, 5.58], bottom_m: 0.0, top_m: 0.75 }
  - { name: meeting table leg, x: [5.25, 5.35], y: [6.42, 6.52], bottom_m: 0.0, top_m: 0.75 }
  - { name: meeting table leg, x: [7.12, 7.22], y: [5.48, 5.58], bottom_m: 0.0, top_m: 0.75 }
  - { name: meeting table leg, x: [7.12, 7.22], y: [6.42, 6.52], bottom_m: 0.0, top_m: 0.75 }
  # Two side tables along the top wall, 1.6 m × 0.6 m, 0.72 m high, four legs each.
  - { name: left side table top, x: [1.8, 3.4], y: [9.35, 9.95], bottom_m: 0.68, top_m: 0.72 }
  - { name: left side table leg, x: [1.88, 1.98], y: [9.43, 9.53], bottom_m: 0.0, top_m: 0.72 }
  - { name: left side table leg, x: [1.88, 1.98], y: [9.77, 9.87], bottom_m: 0.0, top_m: 0.72 }
  - { name: left side table leg, x: [3.22, 3.32], y: [9.43, 9.53], bottom_m: 0.0, top_m: 0.72 }
  - { name: left side table leg, x: [3.22, 3.32], y: [9.77, 9.87], bottom_m: 0.0, top_m: 0.72 }
  - { name: right side table top, x: [6.8, 8.4], y: [9.35, 9.95], bottom_m: 0.68, top_m: 0.72 }
  - { name: right side table leg, x: [6.88, 6.98], y: [9.43, 9.53], bottom_m: 0.0, top_m: 0.72 }
  - { name: right side table leg, x: [6.88, 6.98], y: [9.77, 9.87], bottom_m: 0.0, top_m: 0.72 }
  - { name: right side table leg, x: [8.22, 8.32], y: [9.43, 9.53], bottom_m: 0.0, top_m: 0.72 }
  - { name: right side table leg, x: [8.22, 8.32], y: [9.77, 9.87], bottom_m: 0.0, top_m: 0.72 }
  # A cabinet against the right wall, 0.5 m × 1.2 m, 1.0 m high.
  - { name: cabinet, x: [9.8, 10.3], y: [3.4, 4.6], bottom_m: 0.0, top_m: 1.0 }
  # Chairs, 0.5 m square; a seat is seen as a block 0.45 m high.
  - { name: chair (left wall), x: [0.35, 0.85], y: [4.2, 4.7], bottom_m: 0.0, top_m: 0.45 }
  - { name: chair (left wall), x: [0.35, 0.85], y: [5.0, 5.5], bottom_m: 0.0, top_m: 0.45 }
  - { name: chair (left wall), x: [0.35, 0.85], y: [5.8, 6.3], bottom_m: 0.0, top_m: 0.45 }
  - { name: chair (left wall), x: [0.35, 0.85], y: [6.6, 7.1], bottom_m: 0.0, top_m: 0.45 }
  - { name: chair (bottom wall), x: [6.4, 6.9], y: [2.05, 2.55], bottom_m: 0.0, top_m: 0.45 }
  - { name: chair (bottom wall), x: [7.2, 7.7], y: [2.05, 2.55], bottom_m: 0.0, top_m: 0.45 }
  - { name: chair (bottom wall), x: [8.0, 8.5], y: [2.05, 2.55], bottom_m: 0.0, top_m: 0.45 }
  - { name: chair (right wall), x: [9.75, 10.25], y: [6.8, 7.3], bottom_m: 0.0, top_m: 0.45 }
  - { name: chair (right wall), x: [9.75, 10.25], y: [7.6, 8.1], bottom_m: 0.0, top_m: 0.45 }
