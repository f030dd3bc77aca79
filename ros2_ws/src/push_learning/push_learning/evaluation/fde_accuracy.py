"""Paper Fig. 10: FDE's pose-change error with PCOM and with VCOM on a held-out set.

The held-out set is collected afresh by the dataset collector (the training shapes,
the paper's §IV distribution) with its own seed, `HELDOUT_SEED`, so none of its
sequences was trained on. Three series: FDE trained and evaluated with the true PCOM
(`fde.pt`), FDE trained and evaluated with PCOM at VCOM (`fde_vcom.pt`, the paper's
comparison), and `fde.pt` fed VCOM in place of PCOM. Each is stored as its mean and
its percentiles 0..100, in OUT/cells/fig10-fde.json with its provenance.

    python -m push_learning.evaluation.fde_accuracy --out docs/results [--sequences 2000]

`--heldout-seed` draws another stream of scenes: a validation set to choose FDEs on
without looking at Fig. 10's (any seed but the training data's).
"""
from __future__ import annotations

import argparse
import json
import os
import pathlib
import sys
import time

import numpy as np

from push_learning.dataset.collect import collect, slots_done
from push_learning.dataset.format import METADATA_FILE, DatasetReader
from push_learning.dataset.transitions import build_transitions, mask_plane
from push_learning.metrics import fde_error_arrays
from push_planner.models.bundle import default_weights_dir
from push_planner.models.checkpoint import load_model
from push_learning.evaluation.provenance import now, run_record

MODULE = 'push_learning.evaluation.fde_accuracy'
TRAINING_SEED = 0              # `collect`'s default, the shipped weights' dataset
HELDOUT_SEED = 57_001          # another stream of scenes than the training data's
HELDOUT_SEQUENCES = 2000
CELL_KEY = 'fig10-fde'
SERIES = (('fde.pt', 'pcom', 'FDE with PCOM (fde.pt)'),
          ('fde_vcom.pt', 'vcom', 'FDE with VCOM (fde_vcom.pt, trained with PCOM at VCOM)'),
          ('fde.pt', 'vcom', 'fde.pt fed VCOM in place of PCOM'))
PERCENTILES = list(range(101))


def series_stats(values):
    return {'mean': float(np.mean(values)), 'median': float(np.median(values)),
            'percentiles': [float(v) for v in np.percentile(values, PERCENTILES)]}


def heldout_set(data, sequences, seed, processes, progress=True, backend=None) -> DatasetReader:
    """The held-out set under `data`: collected, or resumed, by this code. One whose slots
    are all done is read as it is, whatever commit collected it (the cell records its code
    version), so that a later commit measures on the same scenes; the collector resumes a
    dataset by the code that began it only."""
    if (pathlib.Path(data) / METADATA_FILE).is_file():
        reader = DatasetReader(data)
        stored_seed = reader.metadata.get('seed')
        if stored_seed != seed:
            raise ValueError(f'{data}: the held-out set of seed {stored_seed}, not {seed}: give another --out')
        if slots_done(reader) >= sequences:
            return reader
    collect(data, sequences, seed=seed, processes=processes, progress=progress, backend=backend)
    return DatasetReader(data)


def run(out, sequences=HELDOUT_SEQUENCES, processes=None, weights=None, argv=(), progress=True, record=None,
        backend=None, heldout_seed=HELDOUT_SEED):
    """Collect (or resume) the held-out set under OUT/heldout_data, evaluate, write the cell file.
    `argv`: the command line the provenance records (main's); `record`: the run's
    provenance when the caller took it already (reproduce takes it before it writes any
    result, which would mark the tree dirty); `backend`: where the held-out set is
    collected (push_learning.parallel; default: a local pool); `heldout_seed`: the
    scenes' stream (Fig. 10's by default; a folder holds one seed's)."""
    out = pathlib.Path(out)
    processes = processes or os.cpu_count() or 1
    started = time.monotonic()
    reader = heldout_set(out / 'heldout_data', sequences, heldout_seed, processes, progress, backend)
    # Footprints too, for an FDE that reads them (the extension's; the paper's does not).
    transitions = build_transitions(reader.load_all(), None, footprint_plane=mask_plane(reader.metadata))
    weights_dir = pathlib.Path(weights) if weights else default_weights_dir()
    series = []
    for file, source, label in SERIES:
        if not (weights_dir / file).is_file():
            continue
        model, normalizer, _ = load_model(weights_dir / file)
        position_mm, orientation_deg = fde_error_arrays(model, normalizer, transitions, source)
        series.append({'weights': file, 'pcom_input': source, 'label': label, 'count': int(len(position_mm)),
                       'position_mm': series_stats(position_mm), 'orientation_deg': series_stats(orientation_deg)})
    document = {
        'cell': {'key': CELL_KEY, 'table': 'fig10', 'label': 'FDE pose-change error on a held-out set'},
        'context': {'heldout_seed': heldout_seed, 'sequences': sequences,
                    'stored_sequences': len(reader), 'pushes': int(len(transitions))},
        'provenance': {'runs': [record or run_record(MODULE, list(argv), processes, weights)],
                       'finished': now(), 'seconds': round(time.monotonic() - started, 1),
                       'reproduce_command': f'python -m {MODULE} --sequences {sequences} --out DIR'
                                            + ('' if heldout_seed == HELDOUT_SEED else f' --heldout-seed {heldout_seed}'),
                       'dataset_code_version': reader.metadata.get('code_version')},
        'series': series,
    }
    path = out / 'cells' / f'{CELL_KEY}.json'
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(document, indent=1) + '\n')
    return path


def main(argv=None):
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0],
                                     formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    parser.add_argument('--out', required=True, help='results folder')
    parser.add_argument('--sequences', type=int, default=HELDOUT_SEQUENCES, help='held-out sequences to collect')
    parser.add_argument('--processes', type=int, default=None)
    parser.add_argument('--weights', default=None, help='directory with fde.pt and fde_vcom.pt (default: shipped)')
    parser.add_argument('--heldout-seed', type=int, default=HELDOUT_SEED,
                        help="the held-out scenes' seed: Fig. 10's by default; another one is a validation "
                             f'set to choose on (not {TRAINING_SEED}, the training data\'s)')
    args = parser.parse_args(argv)
    if args.sequences < 1:
        parser.error('--sequences must be >= 1')
    if args.heldout_seed == TRAINING_SEED:
        parser.error(f'--heldout-seed {TRAINING_SEED} is the training data\'s seed: its scenes were trained on')
    try:
        path = run(args.out, args.sequences, args.processes, args.weights, argv, heldout_seed=args.heldout_seed)
    except ValueError as error:     # a folder of another seed, or one another commit began
        print(f'fde_accuracy: {error}', file=sys.stderr)
        return 2
    for row in json.loads(path.read_text())['series']:
        print(f'{row["label"]}: position {row["position_mm"]["mean"]:.2f} mm, orientation '
              f'{row["orientation_deg"]["mean"]:.2f} deg (mean over {row["count"]} pushes)')
    return 0


if __name__ == '__main__':
    sys.exit(main())
