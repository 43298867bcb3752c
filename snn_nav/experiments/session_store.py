"""Finished sessions kept on disk, keyed by everything that decides them, so that a
sweep stopped early resumes where it stopped.

A session is a pure function of its spec (`sweep`), so its result can be reused by any
later run whose spec decides the same session. The key makes that exact: the scenario
by its validated content (not only its name), the overrides by the merged config they
give (preset with overrides applied), trial counts left at None by the paper's counts,
and the package version. Each result is one JSON file, written to a temporary file and
moved into place with `os.replace`, so a file is either whole or absent however the
run stopped.
"""
import dataclasses
import hashlib
import json
import os
import sys
import tempfile
from pathlib import Path

from sim_node.scenario import load_scenario
from snn_nav import __version__
from snn_nav.experiments.methods import method_config
from snn_nav.experiments.session import scenario_specs, session_phases
from snn_nav.snn.config import to_dict

DIGEST_CHARS = 16
NOT_DECIDING = ('progress',)        # spec keys that change how a run looks, not what it gives


def session_key(spec, scenarios=None):
    """The JSON-ready dict that decides the session of `spec` (a run_session kwargs dict);
    `scenarios`: the loaded rooms of spec['scenario'] (one, or a list), if the caller has
    them. A session of several rooms is keyed by each room's name, content and counts."""
    names = [str(name) for name in scenario_specs(spec['scenario'])]
    scenarios = scenarios or [load_scenario(name) for name in names]
    method = spec['method']
    rooms = []
    for name, scenario in zip(names, scenarios):
        (_, n_learn, _, _), (_, n_test, _, _) = session_phases(
            scenario, method, spec.get('n_learn'), spec.get('n_test'))
        content = {field: value for field, value in dataclasses.asdict(scenario).items()
                   if field != 'source'}          # where the file lies is not what it says
        rooms.append({'scenario': name, 'scenario_content': content,
                      'n_learn': n_learn, 'n_test': n_test})
    key = {name: value for name, value in spec.items()      # probe, figures, out_dir, ...
           if name not in NOT_DECIDING + ('overrides',)}
    key.update(version=__version__, seed=int(spec['seed']),
               config=to_dict(method_config(method, spec.get('overrides'))))
    key.update(rooms[0] if len(rooms) == 1 else {'scenario': names, 'rooms': rooms})
    return key


def canonical(key):
    """The key as JSON text with sorted keys: equal keys give equal text."""
    return json.dumps(key, sort_keys=True, separators=(',', ':'))


class SessionStore:
    """The sessions finished under one folder (`OUT/sessions`), one JSON file each.

    A store serves one sweep: it reads each scenario file once, when a key first needs it.
    """

    def __init__(self, folder):
        self.folder = Path(folder)
        self._scenarios = {}

    def key(self, spec):
        """The session key of `spec` (`session_key`), as it reads back from JSON."""
        names = [str(name) for name in scenario_specs(spec['scenario'])]
        for name in names:
            if name not in self._scenarios:
                self._scenarios[name] = load_scenario(name)
        return json.loads(canonical(session_key(spec, [self._scenarios[n] for n in names])))

    def path(self, spec, key=None):
        """The file of `spec`'s session: its label and its key's digest."""
        key = key or self.key(spec)
        digest = hashlib.sha256(canonical(key).encode()).hexdigest()[:DIGEST_CHARS]
        scenario = '+'.join(Path(str(name)).stem for name in scenario_specs(spec['scenario']))
        return self.folder / f'{spec["method"]}-scenario{scenario}-seed{spec["seed"]}-{digest}.json'

    def get(self, spec):
        """The kept result of `spec`'s session, or None if none is kept under its key."""
        key = self.key(spec)
        path = self.path(spec, key)
        if not path.is_file():
            return None
        try:
            document = json.loads(path.read_text())
        except (OSError, ValueError) as error:
            print(f'{path}: cannot be read ({error}); running its session again',
                  file=sys.stderr)
            return None
        if not isinstance(document, dict) or document.get('key') != key:
            return None          # a digest collision, or a file edited by hand
        return document['result']

    def put(self, spec, result):
        """Keep `result` as `spec`'s session, atomically."""
        key = self.key(spec)
        path = self.path(spec, key)
        self.folder.mkdir(parents=True, exist_ok=True)
        handle, temporary = tempfile.mkstemp(dir=self.folder, prefix=f'.{path.stem}.',
                                             suffix='.tmp')
        try:
            with os.fdopen(handle, 'w') as file:
                file.write(json.dumps({'key': key, 'result': result}))
                file.flush()
                os.fsync(file.fileno())
            os.replace(temporary, path)
        except BaseException:
            os.unlink(temporary)
            raise
