# The lab's room (../maps/lab.pgm) placed so that the program's stations, (0, 0) and (4, 0),
# lie on the clear row along the bottom of the room: it spans x -2..8 m, y -1..5 m.
image: ../maps/lab.pgm
resolution: 0.05
origin: [-2.0, -1.0, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
mode: trinary
