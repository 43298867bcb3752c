# Scenario 2 (paper Figs. 11-12): obstacles of varying shapes; trials start from the left
# and the right circle; the SNN's learning trials alternate between them (10 + 10).
# Frame: px (1 px = 1 cm), origin bottom-left, x right, y up; angles counter-clockwise.
name: scenario2
description: Obstacles of varying shapes between two start circles and a target at the top.
arena: {width_px: 800, height_px: 600}
obstacles:
  - {type: polygon, vertices_px: [[200, 350], [300, 350], [250, 440]]}
  - {type: box, center_px: [432, 370], size_px: [100, 30]}
  - {type: circle, center_px: [625, 455], radius_px: 40}
  - {type: polygon, vertices_px: [[400, 130], [457, 171], [435, 239], [365, 239], [343, 171]]}
  - {type: box, center_px: [190, 170], size_px: [130, 30], angle_deg: 30}
  - {type: circle, center_px: [620, 170], radius_px: 40}
target: {center_px: [400, 515], size_px: [30, 30]}
start_circles:
  - {center_px: [90, 300], radius_px: 40}
  - {center_px: [710, 300], radius_px: 40}
learning_schedule: alternate
trials:
  snn: {learning: 20, testing: 20}
  qlearning: {learning: 2000, testing: 100}
