# Scenario 1 (paper Figs. 9-10): the target in the centre of a closed arena; each trial
# starts at a random point of the left or the right circle (the circle drawn at random).
# Frame: px (1 px = 1 cm), origin bottom-left, x right, y up; angles counter-clockwise.
name: scenario1
description: Target in the centre; a few obstacles between the two start circles and it.
arena: {width_px: 800, height_px: 600}
obstacles:
  - {type: box, center_px: [235, 300], size_px: [30, 130]}
  - {type: circle, center_px: [565, 190], radius_px: 40}
  - {type: box, center_px: [575, 410], size_px: [30, 120]}
  - {type: box, center_px: [400, 470], size_px: [150, 30]}
  - {type: circle, center_px: [400, 125], radius_px: 35}
target: {center_px: [400, 300], size_px: [30, 30]}
start_circles:
  - {center_px: [90, 300], radius_px: 40}
  - {center_px: [710, 300], radius_px: 40}
learning_schedule: random
trials:
  snn: {learning: 20, testing: 30}
  qlearning: {learning: 2000, testing: 100}
