"""executed_pushes.json: FDE's error on the stage-2 pushes the planner chose and executed, and
how far those pushes turned the object, from `diagnose` files (one per FDE, the same trials):

    python docs/diagnosis/fde_more_data/executed_pushes.py shipped=diagnose/rotate_dev_shipped.json.gz \\
        F=diagnose/rotate_dev_F.json.gz F2=diagnose/rotate_dev_F2.json.gz > docs/diagnosis/fde_more_data/executed_pushes.json

Paths are relative to this folder. "barely turned": a push that turned the object less than
BARELY_TURNED_DEG, a fifth of the 17 deg sub-goal step, by the simulator's truth.
"""
import gzip
import json
import pathlib
import sys

import numpy as np

HERE = pathlib.Path(__file__).resolve().parent
BARELY_TURNED_DEG = 3.0
LARGE_ERROR_DEG = (10.0, 15.0)


def stage2_pushes(episodes):
    return [push for episode in episodes for push in episode['pushes'] if push['stage'] == 2]


def push_summary(pushes):
    error = np.array([push['fde_planned_orientation_deg'] for push in pushes])
    turned = np.array([push['turned_deg'] for push in pushes])
    return {'pushes': len(pushes),
            'orientation_error_deg': {'median': round(float(np.median(error)), 2), 'mean': round(float(error.mean()), 2),
                                      'p90': round(float(np.percentile(error, 90)), 2),
                                      **{f'share_over_{limit:g}': round(float((error > limit).mean()), 4)
                                         for limit in LARGE_ERROR_DEG}},
            'share_barely_turned': round(float((turned < BARELY_TURNED_DEG).mean()), 4)}


def summary(path):
    document = json.loads(gzip.decompress((HERE / path).read_bytes()))     # diagnose's file, gzipped
    episodes = document['episodes']
    failed = [episode for episode in episodes if not episode['success']]
    by_shape = {}
    for episode in episodes:
        by_shape.setdefault(episode['shape'], []).append(episode)
    return {'file': path, 'command': document['provenance']['command'], 'code': document['provenance']['code'],
            'weights_sha256': document['provenance']['weights_sha256'],
            'episodes': len(episodes), 'successes': sum(episode['success'] for episode in episodes),
            'all': push_summary(stage2_pushes(episodes)), 'failed_episodes': push_summary(stage2_pushes(failed)),
            'by_shape': {shape: {'successes': sum(e['success'] for e in group), **push_summary(stage2_pushes(group))}
                         for shape, group in sorted(by_shape.items())}}


runs = dict(argument.split('=', 1) for argument in sys.argv[1:])
if not runs:
    sys.exit('usage: executed_pushes.py NAME=DIAGNOSE_FILE ... (paths relative to this folder)')
json.dump({'what': __doc__.split('\n\n')[0].replace('\n', ' '), 'barely_turned_deg': BARELY_TURNED_DEG,
           'command': 'python docs/diagnosis/fde_more_data/executed_pushes.py ' + ' '.join(sys.argv[1:]),
           'runs': {name: summary(path) for name, path in runs.items()}}, sys.stdout, indent=1)
print()
