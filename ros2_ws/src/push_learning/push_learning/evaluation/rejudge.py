"""Stored trials judged again by today's success rule, without rerunning them.

Until 2026-12-24 the harness judged a trial by its final pose alone, so an episode that
ended because the object fell off the table counted as a success when the pose it came
to rest in was within the tolerances of a target near the edge
(closed_loop.judged_success now says no). A stored trial records why its episode ended,
so the rule can be applied to it again: a trial whose `message` says the object fell
off the table is not a success. The file's summary is recomputed from its trials by the
function that wrote it, and its provenance records the re-judgement (rule, trials, the
command, the code) beside the runs that made the trials.

    python -m push_learning.evaluation.rejudge docs/results [--check]

Folders are searched for cell files (reproduce's cells/*.json) and robustness level
files (levels/*.json); other JSON files are left alone. `--check` writes nothing and
exits 1 if any file would change (a test runs that on the committed results).
"""
from __future__ import annotations

import argparse
import json
import pathlib
import sys

from push_learning.evaluation import closed_loop, failures, robustness
from push_learning.evaluation.provenance import code, command_line, now
from push_learning.evaluation.reproduce import dump_cell

MODULE = 'push_learning.evaluation.rejudge'
RULE = 'a trial whose object fell off the table is not a success (closed_loop.judged_success)'


def level_text(document) -> str:
    """A robustness level file's text, as robustness.run_level writes it."""
    return json.dumps(document, indent=1) + '\n'


def writer(document):
    """(the function that wrote the document's summary, the one that wrote its text), of a
    cell or a robustness level; None for any other JSON file."""
    if not isinstance(document, dict) or not isinstance(document.get('trials'), list) or 'summary' not in document:
        return None
    if 'cell' in document:
        return closed_loop.summarise, dump_cell
    if 'factor' in document and 'level' in document:
        return robustness.summarise_level, level_text
    return None


def fall_judged_success(trial) -> bool:
    return bool(trial['success']) and failures.ended_in_fall(trial)


def rejudged(document, summarise, argv):
    """(the document judged again, the trials changed); the document is returned as it is
    when none changes. Refuses (ValueError) a document whose stored summary is not what
    `summarise` computes from its stored trials: its numbers came from elsewhere."""
    if summarise(document['trials']) != document['summary']:
        raise ValueError("its summary is not what today's summary function computes from its trials")
    changed = [trial for trial in document['trials'] if fall_judged_success(trial)]
    if not changed:
        return document, []
    trials = [{**trial, 'success': False} if fall_judged_success(trial) else trial for trial in document['trials']]
    record = {'rule': RULE, 'trials': [[trial['shape'], trial['trial']] for trial in changed],
              'command': command_line(MODULE, argv), 'code': code(), 'at': now()}
    provenance = {**document['provenance'],
                  'rejudged': [*document['provenance'].get('rejudged', []), record]}
    return {**document, 'provenance': provenance, 'summary': summarise(trials), 'trials': trials}, changed


def result_files(paths):
    for path in map(pathlib.Path, paths):
        if path.is_dir():
            yield from sorted(path.rglob('*.json'))
        elif path.is_file():
            yield path
        else:
            raise FileNotFoundError(f'no such file or folder: {path}')


def main(argv=None):
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0],
                                     formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    parser.add_argument('paths', nargs='+', help='result files, or folders to search for them')
    parser.add_argument('--check', action='store_true', help='write nothing; exit 1 if any file would change')
    args = parser.parse_args(argv)
    try:
        files = list(result_files(args.paths))
    except FileNotFoundError as error:
        parser.error(str(error))
    stale, refused, looked_at = 0, 0, 0
    for path in files:
        try:
            document = json.loads(path.read_text())
        except (json.JSONDecodeError, UnicodeDecodeError):
            continue
        kind = writer(document)
        if kind is None:
            continue
        summarise, dump = kind
        looked_at += 1
        try:
            new, changed = rejudged(document, summarise, argv)
        except ValueError as error:
            print(f'left alone: {path}: {error}', file=sys.stderr)
            refused += 1
            continue
        if not changed:
            continue
        stale += 1
        before = sum(t['success'] for t in document['trials'])
        after = sum(t['success'] for t in new['trials'])
        trials = ', '.join(f'{shape} {index}' for shape, index in (([t['shape'], t['trial']] for t in changed)))
        print(f'{"would re-judge" if args.check else "re-judged"} {path}: {trials} '
              f'({before} -> {after} of {len(new["trials"])} successes)')
        if not args.check:
            path.write_text(dump(new))
    print(f'{looked_at} result files, {stale} {"to re-judge" if args.check else "re-judged"}'
          + (f', {refused} left alone' if refused else ''))
    return 1 if (args.check and stale) or refused else 0


if __name__ == '__main__':
    sys.exit(main())
