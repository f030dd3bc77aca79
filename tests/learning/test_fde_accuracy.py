"""fde_accuracy: Fig. 10's held-out errors, and another seed's stream as a validation set."""
from __future__ import annotations

import json
import shutil

import pytest

from push_learning.evaluation import fde_accuracy
from push_learning.training.loop import TrainConfig
from push_learning.training.train_fde import train_fde

VALIDATION_SEED = 57_002
SEQUENCES = 3


@pytest.fixture(scope="module")
def fde_weights(dataset_dir, tmp_path_factory):
    """A folder with a barely trained fde.pt (no fde_vcom.pt: its series is left out)."""
    weights = tmp_path_factory.mktemp("fde_weights")
    train_fde(dataset_dir, weights / "fde.pt", TrainConfig(epochs=1, max_steps=2, batch_size=32, progress=False),
              val_fraction=0.5)
    return weights


@pytest.fixture(scope="module")
def validation_run(fde_weights, tmp_path_factory):
    out = tmp_path_factory.mktemp("validation")
    assert fde_accuracy.main(["--out", str(out), "--sequences", str(SEQUENCES), "--processes", "1",
                              "--weights", str(fde_weights), "--heldout-seed", str(VALIDATION_SEED)]) == 0
    return out


def test_another_seed_collects_its_own_stream_and_says_so(validation_run):
    document = json.loads((validation_run / "cells" / "fig10-fde.json").read_text())
    metadata = json.loads((validation_run / "heldout_data" / "metadata.json").read_text())
    assert metadata["seed"] == VALIDATION_SEED
    assert document["context"]["heldout_seed"] == VALIDATION_SEED
    assert document["provenance"]["reproduce_command"].endswith(f"--heldout-seed {VALIDATION_SEED}")
    run = document["provenance"]["runs"][0]
    assert run["argv"][-2:] == ["--heldout-seed", str(VALIDATION_SEED)]     # the command as typed
    assert run["command"].startswith("python -m push_learning.evaluation.fde_accuracy --out ")
    assert [row["weights"] for row in document["series"]] == ["fde.pt", "fde.pt"]   # PCOM, then fed VCOM
    assert all(row["count"] == document["context"]["pushes"] > 0 for row in document["series"])


def test_a_folder_is_not_resumed_with_another_seed(validation_run, fde_weights):
    with pytest.raises(ValueError, match=f"seed {VALIDATION_SEED}, not {fde_accuracy.HELDOUT_SEED}"):
        fde_accuracy.run(validation_run, SEQUENCES, processes=1, weights=fde_weights, progress=False)


def test_the_command_says_why_it_refuses_a_folder(validation_run, capsys):
    assert fde_accuracy.main(["--out", str(validation_run), "--sequences", str(SEQUENCES), "--processes", "1"]) == 2
    assert f"the held-out set of seed {VALIDATION_SEED}, not {fde_accuracy.HELDOUT_SEED}" in capsys.readouterr().err


def test_a_complete_set_is_read_whatever_commit_collected_it(validation_run, fde_weights, tmp_path):
    """A later commit measures on the same scenes (the collector itself refuses to resume
    a dataset another commit began); the cell says which code collected them."""
    out = tmp_path / "later_commit"
    shutil.copytree(validation_run / "heldout_data", out / "heldout_data")
    metadata_file = out / "heldout_data" / "metadata.json"
    metadata = json.loads(metadata_file.read_text())
    metadata["code_version"] = "0.1.0+g0000000"
    metadata_file.write_text(json.dumps(metadata))
    path = fde_accuracy.run(out, SEQUENCES, processes=1, weights=fde_weights, progress=False,
                            heldout_seed=VALIDATION_SEED)
    document = json.loads(path.read_text())
    assert document["provenance"]["dataset_code_version"] == "0.1.0+g0000000"
    reference = json.loads((validation_run / "cells" / "fig10-fde.json").read_text())
    assert [row["orientation_deg"]["mean"] for row in document["series"]] == \
        [row["orientation_deg"]["mean"] for row in reference["series"]]
    with pytest.raises(ValueError, match="metadata differs"):    # more slots: the collector refuses
        fde_accuracy.run(out, SEQUENCES + 1, processes=1, weights=fde_weights, progress=False,
                         heldout_seed=VALIDATION_SEED)


def test_the_training_seed_is_refused(tmp_path, capsys):
    with pytest.raises(SystemExit):
        fde_accuracy.main(["--out", str(tmp_path), "--heldout-seed", str(fde_accuracy.TRAINING_SEED)])
    assert "training data's seed" in capsys.readouterr().err
    assert not (tmp_path / "heldout_data").exists()
