# A box on goal 3 (1, 5), where r3 drives first, from 1 s to 40 s: r3 cannot reach the goal, its
# plans fail and clear the global costmap, its recovery tree runs; once the box is gone a cleared
# costmap lets it plan again and it reaches the goal, late but in order.
events:
  - at: 1.0
    type: obstacle_add
    id: box
    shape: rect
    min: [0.7, 4.7]
    max: [1.3, 5.3]
  - at: 40.0
    type: obstacle_remove
    id: box
