"""`snn-nav recover`: a bag without its summary written again whole, message for message."""
from rosbags.highlevel import AnyReader

from recorded_run import write_run_bag
from snn_nav.bags.reader import read_bag
from snn_nav.cli import main as snn_nav


def cut_bag(tmp_path):
    """The hand-made run's bag with its summary and footer cut off."""
    whole, cut = tmp_path / 'whole.mcap', tmp_path / 'cut.mcap'
    write_run_bag(whole)
    cut.write_bytes(whole.read_bytes()[:-200])
    return whole, cut


def test_a_cut_bag_is_written_again_with_its_schemas_metadata_and_times(tmp_path, capsys):
    whole, cut = cut_bag(tmp_path)
    out = tmp_path / 'recovered.mcap'
    assert snn_nav(['recover', str(cut), str(out)]) == 0
    original, recovered = read_bag(whole), read_bag(out)
    assert recovered.complete and not read_bag(cut).complete
    assert recovered.messages == original.messages
    assert recovered.metadata == original.metadata
    assert {t: recovered.definition(t) for t in recovered.topics.values()} == \
        {t: original.definition(t) for t in original.topics.values()}
    assert capsys.readouterr().out == (
        f'recovered {len(original.messages)} messages on {len(original.topics)} topics from '
        f'{cut} (it had no summary: the recording was cut short) into {out}, with its '
        'summary, indexes and statistics\n')
    with AnyReader([out]) as reader:
        assert sum(c.msgcount for c in reader.connections) == len(original.messages)


def test_analyze_names_the_command_that_makes_a_cut_bag_whole(tmp_path, capsys):
    _, cut = cut_bag(tmp_path)
    assert snn_nav(['analyze', str(cut), '--out', str(tmp_path / 'analysis')]) == 0
    assert (f'Other MCAP tools need it whole: snn-nav recover {cut} '
            f'{tmp_path / "cut.recovered.mcap"}') in capsys.readouterr().out


def test_what_cannot_be_recovered_is_one_line_and_the_input_is_kept(tmp_path, capsys):
    _, cut = cut_bag(tmp_path)
    size = cut.stat().st_size
    assert snn_nav(['recover', str(cut), str(cut)]) == 2
    assert capsys.readouterr().err == (f'snn-nav recover: {cut} is the bag being recovered: '
                                       'write the whole bag to another file\n')
    assert cut.stat().st_size == size
    notes = tmp_path / 'notes.mcap'
    notes.write_text('not a bag')
    assert snn_nav(['recover', str(notes), str(tmp_path / 'out.mcap')]) == 2
    assert capsys.readouterr().err == f'snn-nav recover: bag {notes}: not an MCAP file\n'
