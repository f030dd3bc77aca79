"""ppe_accuracy: a PPE's held-out PCOM error, split by the length of the first push."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

from learning_support import SMALL_ENCODER

from push_learning.dataset.collect import CollectionConfig, collect
from push_learning.evaluation import ppe_accuracy
from push_learning.training import train_cap, train_ppe
from push_learning.training.loop import TrainConfig

VAL_FRACTION = 0.5


@pytest.fixture(scope="module")
def long_push_run(tmp_path_factory):
    """A dataset with 2.5 cm and 5-9 cm pushes, and a tiny CAP and PPE trained on it."""
    root = tmp_path_factory.mktemp("long_pushes")
    data = root / "data"
    collect(data, sequences=12, processes=1, progress=False,
            config=CollectionConfig(long_push_range=(0.05, 0.09), long_push_share=0.5))
    train_cap.train_cap(data, root / "cap.pt", TrainConfig(epochs=1, max_steps=2, batch_size=32, progress=False),
                        val_fraction=VAL_FRACTION, model_config={"encoder": SMALL_ENCODER, "num_components": 2})
    train_ppe.main(["--data", str(data), "--cap", str(root / "cap.pt"), "--out", str(root / "ppe.pt"),
                    "--epochs", "1", "--max-steps", "2", "--threads", "1", "--no-progress",
                    "--val-fraction", str(VAL_FRACTION)])
    return root


def test_the_groups_split_the_held_out_sequences_by_their_first_push(long_push_run, tmp_path, capsys):
    out = tmp_path / "ppe_accuracy.json"
    assert ppe_accuracy.main(["--data", str(long_push_run / "data"), "--ppe", str(long_push_run / "ppe.pt"),
                              "--val-fraction", str(VAL_FRACTION), "--out", str(out)]) == 0
    record = json.loads(out.read_text())
    counts = record["sequences"]
    short, long = counts["first push 2.5 cm"], counts["first push over 3 cm"]
    # Every first push is 2.5 cm or 5-9 cm, so the two groups are all the held-out sequences.
    assert short + long == counts["all"] >= 4 and short and long
    groups = record["results"][str(long_push_run / "ppe.pt")]
    first = {name: metrics["pcom_mm_by_interaction"][0] for name, metrics in groups.items()}
    assert all(math.isfinite(value) and value > 0 for value in first.values())
    # After push 1 every sequence counts once: the whole is the groups' weighted mean.
    assert first["all"] == pytest.approx((short * first["first push 2.5 cm"] + long * first["first push over 3 cm"])
                                         / (short + long), rel=1e-5)
    assert len(record["ppe_sha256"][str(long_push_run / "ppe.pt")]) == 64 and record["code"]["version"]
    assert "| all (" in capsys.readouterr().out


def test_a_checkpoint_that_is_not_a_ppe_is_refused(long_push_run):
    with pytest.raises(ValueError, match="expected a PPE"):
        ppe_accuracy.measure(long_push_run / "data", [long_push_run / "cap.pt"], val_fraction=VAL_FRACTION)


def test_a_missing_checkpoint_is_refused_before_loading(tmp_path, capsys):
    with pytest.raises(SystemExit) as exit_info:
        ppe_accuracy.main(["--data", str(tmp_path), "--ppe", str(tmp_path / "none.pt")])
    assert exit_info.value.code == 2 and "no such file" in capsys.readouterr().err


def test_first_push_lengths_are_read_from_the_actions():
    class Transitions:      # two sequences: a 2.5 cm then a 6 cm first push
        step = np.array([0, 1, 0])
        sequence = np.array([3, 3, 7])
        action_rel = np.array([[0, 0, 0.025, 0], [0, 0, 0.01, 0], [0.01, 0.01, 0.01, 0.07]])
    assert ppe_accuracy.first_push_lengths(Transitions) == pytest.approx({3: 0.025, 7: 0.06})
