# S3x (beyond the paper, model.md section 10): S3 (A-RM-STDP) with the goal-seeking
# departures, so the extended rows compare the two rules as the paper's rows do.
extends: [S3, goal_seeking]
