"""`snn-nav analyze BAG --animate FILE`: the run drawn frame by frame from the bag alone."""
import shutil

import pytest
from PIL import Image

from recorded_run import RANGES_M, START_PX, write_run_bag
from snn_nav.bags.animation import FRAME_TOPICS, frames
from snn_nav.bags.recorded import read_session
from snn_nav.cli import main as snn_nav


@pytest.fixture
def run_bag(tmp_path):
    path = tmp_path / 'run.mcap'
    write_run_bag(path, with_scans=True)
    return path


def test_every_stride_th_step_and_each_trial_s_last_is_a_frame(run_bag):
    selected = frames(read_session(run_bag, FRAME_TOPICS), stride=2)
    # steps 0-3 of trial 1 (a collision), 0-2 of trial 2 (an arrival), 0 of trial 3
    assert [frame.caption for frame in selected] == [
        'trial 1/3 (learning), step 0, theta +0.0 deg',
        'trial 1/3 (learning), step 2, theta +5.0 deg',
        'trial 1/3 (learning), step 3, theta -0.5 deg: collision',
        'trial 2/3 (testing), step 0, theta +0.0 deg',
        'trial 2/3 (testing), step 2, theta -20.0 deg: arrival']
    assert [frame.trail_length for frame in selected] == [1, 3, 4, 1, 3]
    last = selected[-1]
    assert last.trail_px[:last.trail_length] == [
        pytest.approx((START_PX[0] + 15.0 * k, START_PX[1])) for k in range(3)]
    assert last.pose_px == pytest.approx((START_PX[0] + 30.0, START_PX[1], 0.0))
    assert last.ranges_px == pytest.approx([100.0 * r for r in RANGES_M])


def test_the_gif_has_one_picture_per_frame_and_the_analysis_is_written_too(run_bag, tmp_path,
                                                                          capsys):
    gif = tmp_path / 'run.gif'
    assert snn_nav(['analyze', str(run_bag), '--out', str(tmp_path / 'out'), '--animate',
                    str(gif), '--stride', '2', '--fps', '5']) == 0
    assert capsys.readouterr().out.splitlines()[-1].endswith(f', {gif}')
    with Image.open(gif) as picture:
        assert picture.n_frames == 5
        assert picture.info['duration'] == 200           # ms: 5 frames per second
    assert (tmp_path / 'out' / 'summary.json').exists()


@pytest.mark.skipif(shutil.which('ffmpeg') is None, reason='an .mp4 needs ffmpeg')
def test_an_mp4_is_written_where_ffmpeg_is_installed(run_bag, tmp_path):
    mp4 = tmp_path / 'run.mp4'
    assert snn_nav(['analyze', str(run_bag), '--out', str(tmp_path / 'out'), '--animate',
                    str(mp4)]) == 0
    assert mp4.read_bytes()[4:8] == b'ftyp'                # an ISO media file


@pytest.mark.parametrize('extra, problem', [
    (['--animate', 'run.png'], '--animate run.png: the picture must be a .gif or an .mp4'),
    (['--animate', 'run.gif', '--stride', '0'],
     '--stride must be at least 1 and --fps positive, got 0 and 20.0'),
])
def test_bad_picture_options_are_one_line_before_any_work(run_bag, tmp_path, capsys, extra,
                                                          problem):
    assert snn_nav(['analyze', str(run_bag), '--out', str(tmp_path / 'out'), *extra]) == 2
    assert capsys.readouterr().err == f'snn-nav analyze: {problem}\n'
    assert not (tmp_path / 'out').exists()


def test_a_bag_without_scans_has_nothing_to_draw_and_says_so(tmp_path, capsys):
    bag = tmp_path / 'no_scans.mcap'
    write_run_bag(bag)
    assert snn_nav(['analyze', str(bag), '--out', str(tmp_path / 'out'), '--animate',
                    str(tmp_path / 'run.gif')]) == 2
    assert 'holds no step to draw (its /odom, /ultrasonic, /trial/outcome of one stamp)' in \
        capsys.readouterr().err
