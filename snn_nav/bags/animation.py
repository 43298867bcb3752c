"""`snn-nav analyze BAG --animate FILE.gif` (or .mp4): the run as a moving picture.

Drawn from the bag alone. A frame is one step (every `stride`-th, and the last of each
trial, so every outcome shows): the arena as the sim latched it (/scenario/map), the
robot at its /odom pose with its heading, its five beams as /ultrasonic read them
(orange to the echo, grey where there was none), the trial's trail so far, and a
caption with the trial, its phase (/trial/state), the step and theta, the steering
angle that led to this step (from the odometry's yaw rate, as trial rebuilding reads
it). The figure is drawn once; each frame moves its few changing artists. GIFs are
written by Pillow, MP4s by ffmpeg where it is installed (matplotlib's writers), with a
progress bar. A GIF holds its frames in memory until it is written: for a long run, a
--stride or an .mp4.
"""
import math
import shutil
from pathlib import Path
from typing import NamedTuple

from matplotlib import animation, patches
from matplotlib.collections import LineCollection
from tqdm import tqdm

from sim_node.observation import PX_PER_M, ULTRASONIC_RANGE_PX
from sim_node.sensors import beam_segments_px
from snn_nav.bags.recorded import (AnalysisError, control_period_s, matched_steps,
                                   recorded_scenario, trial_states)
from snn_nav.experiments.plots import draw_scenario, plt
from snn_nav.wire import markers, messages as m

# What a frame needs of each step: the pose, the beams, the trial event.
FRAME_PARTS = (m.TRIAL_RECORD_PARTS[0], m.STEP_PARTS[0], m.STEP_PARTS[-1])
FRAME_TOPICS = (m.SCENARIO_MAP, m.TRIAL_STATE) + tuple(part.topic for part in FRAME_PARTS)
FIGURE_SIZE_IN = (5.0, 4.2)
DPI = 80


class Frame(NamedTuple):
    pose_px: tuple              # (x_px, y_px, heading_rad)
    ranges_px: tuple            # right to left; ULTRASONIC_RANGE_PX: no echo
    trail_px: list              # the trial's positions (shared by its frames) ...
    trail_length: int           # ... of which the first trail_length are drawn
    caption: str


def animation_writer(path, stride, fps):
    """matplotlib's writer for `path` (.gif: Pillow; .mp4: ffmpeg), or a ValueError
    naming what is wrong with the options or missing here."""
    if stride < 1 or not fps > 0:
        raise ValueError(f'--stride must be at least 1 and --fps positive, got {stride} '
                         f'and {fps}')
    suffix = Path(path).suffix.lower()
    if suffix == '.gif':
        return animation.PillowWriter(fps=fps)
    if suffix == '.mp4':
        if shutil.which('ffmpeg') is None:
            raise ValueError(f'--animate {path}: an .mp4 needs ffmpeg, which is not '
                             'installed here (write a .gif)')
        return animation.FFMpegWriter(fps=fps)
    raise ValueError(f'--animate {path}: the picture must be a .gif or an .mp4')


def frames(bag, stride):
    """The Frames of a bag: every `stride`-th step, and the last step of each trial."""
    steps = matched_steps(bag, FRAME_PARTS)
    if not steps:
        topics = ', '.join(m.topic_text(part.topic) for part in FRAME_PARTS)
        raise AnalysisError(f'bag {bag.path} holds no step to draw (its {topics} of one stamp)')
    period_s = control_period_s([stamp for stamp, _ in steps]) or 1.0
    states = trial_states(bag)
    selected, trail = [], []
    for index, (_, parts) in enumerate(steps):
        odom, event = parts['odom'], parts['event']
        if event.step == 0:
            trail = []
        trail.append(odom.position_px)
        if index % stride and event.outcome == 'running':
            continue
        state = states.get(event.trial, {})
        of_trials = f'/{state["trials"]}' if 'trials' in state else ''
        caption = (f'trial {event.trial}{of_trials} ({state.get("phase", "phase unknown")}), '
                   f'step {event.step}, theta '
                   f'{m.theta_from_angular_z(odom.angular_z, period_s):+.1f} deg')
        if event.outcome != 'running':
            caption += f': {event.outcome}'
        selected.append(Frame((*odom.position_px, odom.heading_rad),
                              tuple(float(r) * PX_PER_M for r in parts['scan']), trail,
                              len(trail), caption))
    return selected


class RunPicture:
    """One figure of the arena whose robot, beams, trail and caption each frame moves."""

    def __init__(self, scenario):
        self.radius_px = scenario.robot_radius_px
        self.figure, ax = plt.subplots(figsize=FIGURE_SIZE_IN)
        draw_scenario(ax, scenario)
        ax.set_xlabel('')
        ax.set_ylabel('')
        ax.tick_params(labelsize=7)
        self.trail, = ax.plot([], [], color='tab:purple', linewidth=1.2)
        self.beams = LineCollection([], linewidths=1.2, zorder=3)
        ax.add_collection(self.beams)
        self.body = patches.Circle((0.0, 0.0), self.radius_px, facecolor=markers.ROBOT_COLOUR,
                                   edgecolor='black', linewidth=0.8, zorder=4)
        ax.add_patch(self.body)
        self.heading, = ax.plot([], [], color='black', linewidth=1.2, zorder=5)
        self.caption = ax.set_title('', fontsize=9)
        self.figure.tight_layout()

    def show(self, frame):
        x_px, y_px, heading_rad = frame.pose_px
        segments = beam_segments_px(x_px, y_px, heading_rad, frame.ranges_px, self.radius_px)
        self.beams.set_segments(segments)
        self.beams.set_color([markers.ECHO_COLOUR if r < ULTRASONIC_RANGE_PX
                              else markers.NO_ECHO_COLOUR for r in frame.ranges_px])
        self.body.center = (x_px, y_px)
        self.heading.set_data([x_px, x_px + self.radius_px * math.cos(heading_rad)],
                              [y_px, y_px + self.radius_px * math.sin(heading_rad)])
        self.trail.set_data(*zip(*frame.trail_px[:frame.trail_length]))
        self.caption.set_text(frame.caption)


def animate(bag, path, writer, stride=1, progress=True):
    """Draw the run of `bag` (a reader.Bag holding FRAME_TOPICS) into `path` with
    `writer` (animation_writer); the number of frames. AnalysisError for a bag with
    nothing to draw."""
    scenario = recorded_scenario(bag)
    selected = frames(bag, stride)
    picture = RunPicture(scenario)
    try:
        with writer.saving(picture.figure, str(path), DPI):
            for frame in tqdm(selected, desc=f'animate {Path(path).name}', unit='frame',
                              disable=not progress):
                picture.show(frame)
                writer.grab_frame()
    finally:
        plt.close(picture.figure)
    return len(selected)
