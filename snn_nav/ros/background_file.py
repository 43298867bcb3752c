"""Whole files written atomically on a thread of their own, so a control loop that saves
(the controller node's checkpoint at each trial end) does not wait for the disk.

The file system's part of a save (~1 ms for the S4 agent's checkpoint here) then
overlaps the loop; the caller only builds the bytes. The thread lives as long as the
writer: starting one per write would make the caller wait until the new thread first
runs, which on a busy machine costs as much as the write.
"""
import os
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path


class BackgroundFileWriter:
    """Writes `path` whole, atomically (a sibling partial file, then os.replace), one
    write at a time: a write waits for the one before it. A failed write is raised by
    the next `write` or by `wait`, as an OSError that names the path."""

    def __init__(self, path):
        self.path = Path(path)
        self.partial = self.path.with_name(f'{self.path.stem}.partial{self.path.suffix}')
        self._worker = ThreadPoolExecutor(max_workers=1,
                                          thread_name_prefix=f'write {self.path.name}')
        self._last = self._worker.submit(lambda: None)       # the thread starts now
        self._last.result()

    def write(self, data):
        """Start writing `data` (bytes); returns at once."""
        self.wait()
        self._last = self._worker.submit(self._write, bytes(data))

    def _write(self, data):
        try:
            self.partial.write_bytes(data)
            os.replace(self.partial, self.path)
        except OSError as error:
            raise OSError(f'could not write {self.path}: {error}') from error

    def wait(self):
        """Return once the last write is on disk (or raise why it is not)."""
        last, self._last = self._last, None
        if last is not None:
            last.result()
