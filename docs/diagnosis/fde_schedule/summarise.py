"""summary.json of the FDE training runs of this folder (validation split only), read from
their checkpoints in the folder they were trained in:

    python docs/diagnosis/fde_schedule/summarise.py --runs DIR > docs/diagnosis/fde_schedule/summary.json
"""
import argparse
import json
import pathlib
import sys
from push_planner.models.checkpoint import load_model

RUNS = [
    ("A", "push frame + footprint, 256 256, constant rate, 40 epochs (the earlier extension's recipe)", "A_const40.pt",
     "--frame push --footprint --hidden 256 256 --lr 0.001 --epochs 40"),
    ("B", "the same, cosine rate", "B_cos40.pt",
     "--frame push --footprint --hidden 256 256 --lr 0.001 --epochs 40 --lr-schedule cosine"),
    ("D", "256 256, cosine, yaw weight 3", "D_cos40_yaw3.pt",
     "--frame push --footprint --hidden 256 256 --lr 0.001 --epochs 40 --lr-schedule cosine --yaw-weight 3"),
    ("E", "256 256, cosine, yaw weight 10", "E_cos40_yaw10.pt",
     "--frame push --footprint --hidden 256 256 --lr 0.001 --epochs 40 --lr-schedule cosine --yaw-weight 10"),
    ("C", "512 512, cosine, 60 epochs", "C_512_cos60.pt",
     "--frame push --footprint --hidden 512 512 --lr 0.001 --epochs 60 --lr-schedule cosine"),
    ("F", "512 512, cosine, 60 epochs, yaw weight 3", "F_512_cos60_yaw3.pt",
     "--frame push --footprint --hidden 512 512 --lr 0.001 --epochs 60 --lr-schedule cosine --yaw-weight 3"),
    ("G", "512 512, cosine over 120 epochs, yaw weight 3, patience 30", "G_512_cos120_yaw3.pt",
     "--frame push --footprint --hidden 512 512 --lr 0.001 --epochs 120 --patience 30 --lr-schedule cosine --yaw-weight 3"),
    ("F_vcom", "F trained with PCOM at VCOM (Fig. 10's VCOM row)", "F_vcom_512_cos60_yaw3.pt",
     "--pcom-source vcom --frame push --footprint --hidden 512 512 --lr 0.001 --epochs 60 --lr-schedule cosine --yaw-weight 3"),
]
parser = argparse.ArgumentParser(description="summary.json of this folder's FDE training runs")
parser.add_argument("--runs", required=True, help="the folder the runs wrote their checkpoints to")
folder = pathlib.Path(parser.parse_args().runs)
runs = []
for key, name, path, options in RUNS:
    try:
        _, _, info = load_model(folder / path)
    except FileNotFoundError:
        continue
    metrics = info["metrics"]
    runs.append({"run": key, "name": name,
                 "command": f"python -m push_learning.training.train_fde --data /work/push_data/paper --out {path} "
                            f"{options} --threads 1 --no-progress",
                 "code_version": info["code_version"], "model_config": info["model_config"],
                 "train_config": metrics["train_config"], "extra": info["extra"],
                 "best_epoch": metrics["best_epoch"], "epochs_run": metrics["epochs_run"],
                 "seconds": metrics["seconds"], "best_val_loss": metrics["best_val_loss"],
                 "validation": metrics["validation"]})
summary = {
    "what": "FDE (push frame + footprint, the earlier extension of docs/diagnosis/fde_footprint) trained "
            "with a cosine rate, a heavier yaw term and wider: held-out metrics on the training set's own "
            "validation split (10 % of whole sequences, split seed 0). Chosen on these only; nothing from "
            "Fig. 10's held-out set or the test split.",
    "dataset": "/work/push_data/paper, `python -m push_learning.dataset.collect --out /work/push_data/paper "
               "--sequences 57000 --processes 2` at 83bbbc4 (seed 0; 57,000 sequences, 313,034 pushes, 1,502 s); "
               "not committed (49 MB)",
    "machine": "AMD EPYC, 2 cores, one torch thread a run, two runs at a time",
    "runs": runs,
}
json.dump(summary, sys.stdout, indent=1)
print()
