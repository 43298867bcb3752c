# Scenario 3 (paper Figs. 13-14): every trial starts at a random point of one circle in
# the bottom-right corner; the target sits in the top-left, obstacles in the way.
# Frame: px (1 px = 1 cm), origin bottom-left, x right, y up; angles counter-clockwise.
name: scenario3
description: One start circle in the bottom-right corner, the target top-left, obstacles between.
arena: {width_px: 800, height_px: 600}
obstacles:
  - {type: circle, center_px: [560, 230], radius_px: 50}
  - {type: box, center_px: [400, 400], size_px: [150, 30], angle_deg: -35}
  - {type: polygon, vertices_px: [[140, 300], [220, 270], [240, 340], [160, 370]]}
  - {type: box, center_px: [330, 160], size_px: [40, 140]}
  - {type: circle, center_px: [640, 470], radius_px: 40}
target: {center_px: [110, 500], size_px: [30, 30]}
start_circles:
  - {center_px: [700, 90], radius_px: 40}
learning_schedule: random
trials:
  snn: {learning: 20, testing: 20}
  qlearning: {learning: 2000, testing: 100}
