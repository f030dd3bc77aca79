"""The table of README.md in this folder, from the cell files beside it.

    python docs/diagnosis/stage1_face_pushes/summarise.py

Each run is the dev split's full task (Table I protocol, N = 50), paired trial by trial
with the paper's stage 1 (`base`): 100 trials per shape (700), and for the 8 cm runs
(50 per shape) the same first 50 trials per shape of `base` (350).
"""
import json
import statistics
from pathlib import Path

HERE = Path(__file__).parent
RUNS = {'base': "the paper's stage 1 (through PCOM toward the target)",
        'face30': 'face pushes, stage1_face_turn_deg 30', 'face45': 'face pushes, stage1_face_turn_deg 45'}
LONG_RUNS = {'base': "the paper's stage 1, 5 cm", 'base_t08': "the paper's stage 1, 8 cm (stage1_max_travel 0.08)",
             'face45_t08': 'face pushes (45), 8 cm'}


def trials(run):
    cell = json.loads((HERE / run / 'cells' / 'full-proposed-n50.json').read_text())
    return {(t['shape'], t['trial']): t for t in cell['trials']}


def table(runs, per_shape):
    base = {key: t for key, t in trials('base').items() if key[1] < per_shape}
    print('| run | success | stage-1 pushes, mean | stage-2 pushes of successes, median | fell off | 20 stage-2 pushes used up | against base: won / lost |')
    print('| --- | --- | --- | --- | --- | --- | --- |')
    for run, label in runs.items():
        results = {key: t for key, t in trials(run).items() if key[1] < per_shape}
        assert results.keys() == base.keys(), run
        wins = [t for t in results.values() if t['success']]
        won = sum(results[k]['success'] and not base[k]['success'] for k in base)
        lost = sum(base[k]['success'] and not results[k]['success'] for k in base)
        print(f"| {label} | {len(wins)}/{len(results)} = {len(wins) / len(results):.3f} "
              f"| {statistics.mean(t['stage1_steps'] for t in results.values()):.2f} "
              f"| {statistics.median(t['stage2_steps'] for t in wins):g} "
              f"| {sum('fell off' in t['message'] for t in results.values())} "
              f"| {sum('after 20 stage-2' in t['message'] for t in results.values())} | {won} / {lost} |")


def main():
    table(RUNS, 100)
    print()
    table(LONG_RUNS, 50)


if __name__ == '__main__':
    main()
