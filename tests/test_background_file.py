"""BackgroundFileWriter: whole files, atomically, off the caller's thread."""
import pytest

from snn_nav.ros.background_file import BackgroundFileWriter


def test_each_write_replaces_the_file_whole_and_leaves_no_partial(tmp_path):
    writer = BackgroundFileWriter(tmp_path / 'agent.npz')
    for k in range(5):
        writer.write(bytes([k]) * (100_000 + k))
    writer.wait()
    assert (tmp_path / 'agent.npz').read_bytes() == bytes([4]) * 100_004
    assert sorted(path.name for path in tmp_path.iterdir()) == ['agent.npz']


def test_a_failed_write_is_raised_naming_the_file_and_the_writer_goes_on(tmp_path):
    target = tmp_path / 'gone' / 'agent.npz'
    writer = BackgroundFileWriter(target)
    writer.write(b'lost')
    with pytest.raises(OSError, match=f'could not write {target}'):
        writer.wait()
    target.parent.mkdir()
    writer.write(b'kept')
    writer.wait()
    assert target.read_bytes() == b'kept'


def test_a_failed_write_is_raised_by_the_next_write_too(tmp_path):
    writer = BackgroundFileWriter(tmp_path / 'gone' / 'agent.npz')
    writer.write(b'lost')
    with pytest.raises(OSError, match='could not write'):
        writer.write(b'next')
