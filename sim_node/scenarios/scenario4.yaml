# Scenario 4 (not in the paper): the target on the right behind a wall segment; trials
# start at a random point of the top-left or the bottom-left circle. A scenario none of
# the paper's tuning saw, for judging how a preset generalises.
# Frame: px (1 px = 1 cm), origin bottom-left, x right, y up; angles counter-clockwise.
name: scenario4
description: Target on the right behind a wall segment; starts top-left or bottom-left.
arena: {width_px: 800, height_px: 600}
obstacles:
  - {type: box, center_px: [470, 300], size_px: [30, 170]}
  - {type: circle, center_px: [280, 430], radius_px: 35}
  - {type: circle, center_px: [290, 170], radius_px: 45}
  - {type: box, center_px: [600, 470], size_px: [130, 30], angle_deg: 20}
  - {type: polygon, vertices_px: [[560, 90], [660, 110], [600, 180]]}
target: {center_px: [690, 300], size_px: [30, 30]}
start_circles:
  - {center_px: [100, 480], radius_px: 40}
  - {center_px: [100, 120], radius_px: 40}
learning_schedule: random
trials:
  snn: {learning: 20, testing: 20}
  qlearning: {learning: 2000, testing: 100}
