"""`snn-nav recover IN OUT`: a bag cut short (SIGKILL, a full disk) made whole again.

Such a bag keeps every chunk flushed before the cut, but has no summary, no indexes
and no footer: `rosbags` refuses it ("File end magic is invalid") and the `mcap`
library's seeking readers find no message in it. The project's reader streams it front
to back (`reader.read_bag`); every message found there is written again, with its
topic's recorded schema text, channel metadata (QoS profiles, type hash) and its log and
publish times, into a bag that `BagWriter` closes properly: chunks, indexes,
statistics, summary and footer.
"""
import os
import sys
from pathlib import Path

from snn_nav.bags.reader import BagReadError, read_bag
from snn_nav.bags.writer import BagWriteError, BagWriter


def recover(source, target):
    """Write every message readable from the bag at `source` into a whole bag at
    `target`; returns the source Bag. BagReadError / BagWriteError name the problem;
    `target` may not be `source`."""
    source, target = Path(source), Path(target)
    if target.exists() and source.exists() and os.path.samefile(source, target):
        raise BagWriteError(f'{target} is the bag being recovered: write the whole bag '
                            'to another file')
    bag = read_bag(source)
    with BagWriter(target) as whole:
        for topic, type_name in bag.topics.items():
            whole.add_channel(topic, type_name, bag.metadata[topic], bag.definition(type_name))
        for message in bag.messages:
            whole.write(message.topic, message.data, message.log_time_ns,
                        message.publish_time_ns)
    return bag


def cli_recover(args):
    """`snn-nav recover IN OUT`: 0 once OUT is written, 2 on a bag that cannot be."""
    try:
        bag = recover(args.bag, args.out)
    except (BagReadError, BagWriteError) as error:
        print(f'snn-nav recover: {error}', file=sys.stderr)
        return 2
    state = ('it was whole already' if bag.complete else
             'it had no summary: the recording was cut short')
    print(f'recovered {len(bag.messages)} messages on {len(bag.topics)} topics from '
          f'{args.bag} ({state}) into {args.out}, with its summary, indexes and statistics')
    return 0
