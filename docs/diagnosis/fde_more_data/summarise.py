"""summary.json of this folder's FDE trained on twice the data: its training record, read
from its checkpoint, beside the validation stream's errors of every FDE compared (read
from validation/*/cells/fig10-fde.json):

    python docs/diagnosis/fde_more_data/summarise.py --checkpoint F2.pt > docs/diagnosis/fde_more_data/summary.json
"""
import argparse
import json
import pathlib
import sys

from push_planner.models.checkpoint import load_model

HERE = pathlib.Path(__file__).resolve().parent
DATASET = "/work/push_data/paper114"
TRAINED_AS = "/work/fde14/F2_114k_512_cos60_yaw3.pt"
OPTIONS = ("--frame push --footprint --hidden 512 512 --lr 0.001 --epochs 60 --lr-schedule cosine "
           "--yaw-weight 3 --threads 1 --no-progress")
#: the folders of validation/, each an FDE measured on the same stream
COMPARED = {
    "paper_fde": "the shipped weights (the paper's FDE, 57,000 sequences)",
    "footprint_fde": "docs/diagnosis/fde_footprint/weights (push frame + footprint, 256 wide, 57,000 sequences)",
    "schedule_fde": "docs/diagnosis/fde_schedule/weights (F: 512 wide, cosine, yaw weight 3, 57,000 sequences)",
    "more_data_fde": "weights/ of this folder (F's recipe on 114,000 sequences)",
}

parser = argparse.ArgumentParser(description="summary.json of this folder's runs")
parser.add_argument("--checkpoint", required=True, help="the FDE trained on the 114,000 sequences")
checkpoint = pathlib.Path(parser.parse_args().checkpoint)
_, _, info = load_model(checkpoint)
metrics = info["metrics"]
validation = {}
for name, what in COMPARED.items():
    cell = json.loads((HERE / "validation" / name / "cells" / "fig10-fde.json").read_text())
    validation[name] = {"what": what, "weights_sha256": cell["provenance"]["runs"][0]["weights_sha256"],
                        "pushes": cell["context"]["pushes"],
                        "series": {f'{row["weights"]} {row["pcom_input"]}': {
                            "position_mm": round(row["position_mm"]["mean"], 3),
                            "orientation_deg": round(row["orientation_deg"]["mean"], 3)} for row in cell["series"]}}
summary = {
    "what": "F's recipe (docs/diagnosis/fde_schedule) trained on twice the sequences. Chosen on the validation "
            "stream (fde_accuracy --heldout-seed 57002, 4,000 sequences), which none of the FDEs trained on and "
            "whose own validation splits differ; nothing from Fig. 10's held-out set or the test split.",
    "dataset": f"{DATASET}: /work/push_data/paper (57,000 sequences at 83bbbc4) copied and resumed to 114,000 "
               "slots by the code at 83bbbc4 (a worktree; the collector resumes by the commit that began a dataset "
               "only, and no collection code changed since): `python -m push_learning.dataset.collect --out "
               f"{DATASET} --sequences 114000 --processes 2`, 2,552 s for the second half beside the test suite; "
               "not committed",
    "run": {"command": f"python -m push_learning.training.train_fde --data {DATASET} --out {TRAINED_AS} {OPTIONS}",
            "copied_to": "docs/diagnosis/fde_more_data/weights/fde.pt",
            "code_version": info["code_version"], "dataset_counts": info["dataset_info"]["counts"],
            "train_pushes": info["dataset_info"]["train_pushes"], "val_pushes": info["dataset_info"]["val_pushes"],
            "model_config": info["model_config"], "train_config": metrics["train_config"], "extra": info["extra"],
            "best_epoch": metrics["best_epoch"], "epochs_run": metrics["epochs_run"], "seconds": metrics["seconds"],
            "own_validation_split": metrics["validation"]},
    "validation_stream": validation,
    "machine": "AMD EPYC, 2 cores, one torch thread, beside the test suite's 10-run loop",
}
json.dump(summary, sys.stdout, indent=1)
print()
