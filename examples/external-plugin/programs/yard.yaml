# The yard: a 6 x 4 m room with 0.1 m walls, empty inside (ROS map_server format).
# yard.pgm is 120 x 80 cells of 254 (free) framed by two cells of 0 (occupied).
image: yard.pgm
resolution: 0.05
origin: [0.0, 0.0, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
mode: trinary
