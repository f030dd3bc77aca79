"""Write the model card of a weights directory from what its checkpoints record.

Dataset, seeds, the commands that produced the weights (training_log.json written by
train_all), training times, the held-out metrics stored in each checkpoint, and the
closed-loop results of push_planner.evaluation.closed_loop --out (JSON), if given.

    python -m push_planner.evaluation.model_card --weights DIR [--closed-loop results.json]
"""
import argparse
import json
import pathlib
import sys

from push_planner.models.checkpoint import load_checkpoint


def _fde_row(label, block):
    return (f'| {label} | {block["position_mm_mean"]:.2f} | {block["position_mm_median"]:.2f} | '
            f'{block["orientation_deg_mean"]:.2f} | {block["orientation_deg_median"]:.2f} | {block["count"]} |')


def model_card(weights, closed_loop=()):
    weights = pathlib.Path(weights)
    checkpoints = {name: load_checkpoint(weights / f'{name}.pt')
                   for name in ('cap', 'ppe', 'fde', 'fde_vcom') if (weights / f'{name}.pt').is_file()}
    log = json.loads((weights / 'training_log.json').read_text()) if (weights / 'training_log.json').is_file() else {}
    cap = checkpoints['cap']
    data = cap['dataset_info']
    counts = data.get('counts', {})
    lines = [
        '# Model card: the shipped CAP, PPE and FDE', '',
        'Models of "A 2-Stage Framework for Learning to Push Unknown Objects" (paper §III), trained by the '
        'commands below on the paper-scale simulated dataset (paper §IV). The mask encoder is a small CNN '
        'trained with CAP (no ImageNet weights can be fetched here; paper: a frozen ImageNet ResNet) and '
        'frozen for PPE.', '',
        '## Data', '',
        f'- dataset: `{pathlib.Path(data["path"]).name}`, {counts.get("sequences", "?")} sequences, '
        f'{counts.get("pushes", "?")} pushes, collection seed {data.get("dataset_seed")}, '
        f'code {data.get("dataset_code_version")}',
        f'- split by whole sequences (seed {data["split_seed"]}): {data["train_sequences"]} train / '
        f'{data["val_sequences"]} validation sequences ({data["train_pushes"]} / {data["val_pushes"]} pushes); '
        'the 7 novel shapes are never collected',
        f'- crops: {data["crop"]["width_m"]} m of table around VCOM at {data["crop"]["size"]} px', '',
        '## Commands', '', '```',
        f'python -m push_planner.dataset.collect --out data/paper --sequences {counts.get("sequences", 57000)}',
        *[entry['command'] for entry in log.values()],
        '# then copied to ros2_ws/src/push_planner/weights/, and the closed-loop figures below:',
        'python -m push_planner.evaluation.closed_loop --experiment full --samples 50 --trials 20 --seed S '
        '--out weights/closed_loop_full_n50_seedS.json',
        'python -m push_planner.evaluation.model_card --weights ros2_ws/src/push_planner/weights '
        '--closed-loop ros2_ws/src/push_planner/weights/closed_loop_*.json', '```', '',
        '## Training', '', '| model | epochs | best epoch | steps | time | code version |', '| --- | --- | --- | --- | --- | --- |',
    ]
    for name, checkpoint in checkpoints.items():
        m = checkpoint['metrics']
        lines.append(f'| {name} | {m["epochs_run"]} | {m["best_epoch"]} | {m["steps"]} | '
                     f'{m["seconds"] / 60:.1f} min | {checkpoint["code_version"]} |')
    lines += ['', '## Held-out metrics', '',
              f'- CAP validation NLL: {cap["metrics"]["validation"]["nll_normalised"]:.3f} (normalised actions), '
              f'{cap["metrics"]["validation"]["nll_metres"]:.2f} (actions in metres)']
    ppe = checkpoints['ppe']['metrics']['validation']
    lines.append('- PPE PCOM error by interaction index (mm): '
                 + ', '.join(f'{i + 1}: {e:.1f}' for i, e in enumerate(ppe['pcom_mm_by_interaction']))
                 + f' (mean {ppe["pcom_mm_mean"]:.1f})')
    lines += ['', 'FDE pose-change prediction error (paper Fig. 10: 6.29 mm / 3.03 deg with PCOM, '
              '6.30 mm / 3.77 deg with VCOM):', '',
              '| FDE input | position mean (mm) | median | orientation mean (deg) | median | pushes |',
              '| --- | --- | --- | --- | --- | --- |',
              _fde_row('PCOM (fde.pt)', checkpoints['fde']['metrics']['validation']['pcom'])]
    if 'fde_vcom' in checkpoints:
        lines.append(_fde_row('VCOM (fde_vcom.pt)', checkpoints['fde_vcom']['metrics']['validation']['vcom']))
    if closed_loop:
        lines += ['', '## Closed loop (novel shapes, ground-truth success within 5 cm and 10 deg)', '']
    for path in closed_loop:
        report = json.loads(pathlib.Path(path).read_text())
        for key, block in report.items():
            lines += [f'`{key}` from `{pathlib.Path(path).name}` ({block["seconds"]:.0f} s):', '',
                      '| shape | trials | success | stage-2 pushes p10/median/p90 | stage-1 pushes (mean) |',
                      '| --- | --- | --- | --- | --- |']
            for shape, row in block['table'].items():
                steps = ('-' if row['stage2_steps_median'] is None else
                         f'{row["stage2_steps_p10"]:.0f}/{row["stage2_steps_median"]:.0f}/{row["stage2_steps_p90"]:.0f}')
                lines.append(f'| {shape} | {row["trials"]} | {row["success_rate"]:.2f} | {steps} | '
                             f'{row["stage1_steps_mean"]:.1f} |')
            lines.append('')
    return '\n'.join(lines) + '\n'


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--weights', required=True)
    parser.add_argument('--closed-loop', nargs='*', default=[], help='JSON files written by closed_loop --out')
    parser.add_argument('--out', default=None, help='default: WEIGHTS/MODEL_CARD.md')
    args = parser.parse_args(argv)
    out = pathlib.Path(args.out or pathlib.Path(args.weights) / 'MODEL_CARD.md')
    out.write_text(model_card(args.weights, args.closed_loop))
    print(f'model card: {out}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
