"""Train PPE: weighted MSE of PCOM over each sequence (paper Eq. 6). Paper defaults: Adam, batch 64, lr 1e-3.

The mask encoder comes from a trained CAP checkpoint (`--cap`) and stays frozen, as the
paper fixes its feature extractor; its features are computed once before training.

    python -m push_learning.training.train_ppe --data DIR --cap cap.pt --out ppe.pt
"""
from __future__ import annotations

import pathlib

from torch.utils.data import TensorDataset

from push_learning.metrics import ppe_error_by_step
from push_planner.models.checkpoint import load_checkpoint
from push_planner.models.inputs import PPE_FIELDS, fit_normalizer, ppe_sequences
from push_planner.models.ppe import PhysicalPropertyEstimator, ppe_weighted_mse
from push_learning.training.data import load_split_transitions
from push_learning.training.loop import (TrainConfig, TrainResult, common_parser, config_from_args,
                                         seed_everything, train_and_save)


def ppe_loss(model: PhysicalPropertyEstimator, batch):
    inputs, targets, lengths = batch
    return ppe_weighted_mse(model(inputs), targets, lengths)


def ppe_with_cap_encoder(cap_path, model_config: dict | None = None) -> PhysicalPropertyEstimator:
    """A PPE whose (frozen) encoder has the architecture and weights of a CAP checkpoint's,
    or of a PPE checkpoint's frozen copy (so that a PPE can be retrained on the encoder of
    one already shipped, after CAP was retrained)."""
    source = load_checkpoint(cap_path)
    if source["model_kind"] not in ("cap", "ppe"):
        raise ValueError(f"--cap {cap_path}: a {source['model_kind']!r} checkpoint, expected 'cap' (or 'ppe')")
    model = PhysicalPropertyEstimator(encoder=source["model_config"]["encoder"], **(model_config or {}))
    prefix = "encoder."
    weights = {k[len(prefix):]: v for k, v in source["model_state_dict"].items() if k.startswith(prefix)}
    model.encoder.load_state_dict(weights)
    return model


def train_ppe(data_dir, cap_path, out, config: TrainConfig | None = None, *, val_fraction: float = 0.1,
              model_config: dict | None = None, crop_fn=None) -> TrainResult:
    config = config or TrainConfig(batch_size=64, lr=1e-3)
    train, val, dataset_info = load_split_transitions(data_dir, val_fraction, config.seed, crop_fn)
    normalizer = fit_normalizer(train, PPE_FIELDS)
    seed_everything(config.seed, config.threads)   # the initial weights: from the seed, not the process
    model = ppe_with_cap_encoder(cap_path, model_config)
    max_len = int(max(train.step.max(), val.step.max())) + 1
    train_set = TensorDataset(*ppe_sequences(train, normalizer, model, max_len))
    val_set = TensorDataset(*ppe_sequences(val, normalizer, model, max_len))
    return train_and_save(model, normalizer, train_set, val_set, ppe_loss, config, out, dataset_info=dataset_info,
                          extra={"cap_checkpoint": str(pathlib.Path(cap_path).resolve())}, description="PPE",
                          final_metrics=lambda best: ppe_error_by_step(best, normalizer, val))


def main(argv=None) -> TrainResult:
    parser = common_parser("Train the Physical Property Estimator (PPE).", batch_size=64, lr=1e-3)
    parser.add_argument("--cap", required=True, help="CAP checkpoint whose encoder PPE reuses, frozen (or a PPE "
                                                     "checkpoint: its frozen copy of the encoder it was trained on)")
    args = parser.parse_args(argv)
    return train_ppe(args.data, args.cap, args.out, config_from_args(args), val_fraction=args.val_fraction)


if __name__ == "__main__":
    main()
