"""A session's trial records rebuilt from its per-step topics (no ROS here).

The conductor feeds it live and analysis feeds it from a bag, so result.json and a
bag's summary.json count trials, paths and steering movements by one rule: a trial
runs from its step 0 to the step whose outcome ends it; its path is the pose of every
step (/odom); every step after the first whose steering angle (recovered from the
odometry's yaw rate) exceeds the threshold is a steering movement, as
`session.run_trial` counts the angles it applies.
"""
from snn_nav.experiments.session import trial_record
from snn_nav.wire import messages as m


class TrialRebuilder:
    """Steps (messages.OdomReading, TrialEvent) in, in stamp order; `add` returns a trial
    when it ends.

    Steps of a trial whose step 0 was not seen (a recording started mid-trial) are
    skipped, so that trial yields no record.
    """

    def __init__(self, period_s, movement_threshold_deg):
        self.period_s = period_s
        self.movement_threshold_deg = movement_threshold_deg
        self.trial = None           # the index of the trial being rebuilt, None between trials
        self._path = []
        self._steering_moves = 0

    def add(self, odom, event):
        """The trial's session.trial_record if this step ends it, else None."""
        if event.step == 0:
            self.trial, self._path, self._steering_moves = event.trial, [], 0
        elif event.trial != self.trial:
            return None
        else:
            theta_deg = m.theta_from_angular_z(odom.angular_z, self.period_s)
            self._steering_moves += abs(theta_deg) > self.movement_threshold_deg
        self._path.append(odom.position_px)
        if event.outcome == 'running':
            return None
        self.trial = None
        return trial_record(event.outcome, event.step, self._steering_moves, self._path)
