"""Train FDE: MSE of the normalised pose change (dx, dy, dyaw). Paper defaults: Adam, batch 200, lr 1e-4.

    python -m push_learning.training.train_fde --data DIR --out fde.pt [--pcom-source vcom]
        [--hidden 64 64] [--dropout 0.1] [--frame push] [--footprint] [--yaw-weight 1]
        [--lr-schedule cosine]

`--hidden` and `--dropout` change the network (paper: 64, 64 and 0.1); the checkpoint
records them, so the planner rebuilds whatever was trained. `--frame push` and
`--footprint` train the extension of `push_planner.models.fde` (the push's frame; the
top face's second moments as three more inputs), never the paper's model. `--yaw-weight`
and `--lr-schedule` change the training only (the paper: plain MSE, one Adam rate).

`--pcom-source vcom` trains the "PCOM assumed at VCOM" baseline (pcom_rel = 0), for the
paper's Fig. 10 comparison with a model that was trained the way it is evaluated.
"""
from __future__ import annotations

import torch
from torch.nn import functional as F
from torch.utils.data import TensorDataset

from push_learning.metrics import fde_pcom_vs_vcom
from push_planner.models.fde import ForwardDynamicsEstimator
from push_planner.models.fde import FRAMES
from push_planner.models.inputs import PCOM_SOURCES, fde_batch, fit_fde_normalizer
from push_learning.training.data import load_split_transitions
from push_learning.training.loop import (TrainConfig, TrainResult, common_parser, config_from_args,
                                         seed_everything, train_and_save)


def fde_loss(model: ForwardDynamicsEstimator, batch):
    x, target = batch
    return F.mse_loss(model(x), target)


def weighted_fde_loss(yaw_weight: float):
    """MSE with the normalised dyaw term weighted `yaw_weight` against dx and dy's 1 (mean
    over the three weights, so 1 is the paper's plain MSE): trades position accuracy,
    which the paper's Fig. 10 bound leaves far behind, for orientation."""
    if yaw_weight == 1.0:
        return fde_loss
    weights = torch.tensor([1.0, 1.0, yaw_weight])

    def loss(model: ForwardDynamicsEstimator, batch):
        x, target = batch
        return ((model(x) - target) ** 2 * weights).sum(dim=1).mean() / weights.sum()

    return loss


def train_fde(data_dir, out, config: TrainConfig | None = None, *, val_fraction: float = 0.1,
              model_config: dict | None = None, pcom_source: str = "pcom", yaw_weight: float = 1.0) -> TrainResult:
    config = config or TrainConfig(batch_size=200, lr=1e-4)
    seed_everything(config.seed, config.threads)   # the initial weights: from the seed, not the process
    model = ForwardDynamicsEstimator(**(model_config or {}))
    # FDE sees no masks (paper Eq. 3): skip cutting crops (the footprint extension reads
    # their second moments only).
    train, val, dataset_info = load_split_transitions(data_dir, val_fraction, config.seed, with_crops=False,
                                                      with_footprint=model.config.get("footprint", False))
    normalizer = fit_fde_normalizer(train, model)
    return train_and_save(model, normalizer,
                          TensorDataset(*fde_batch(train, normalizer, pcom_source=pcom_source, model=model)),
                          TensorDataset(*fde_batch(val, normalizer, pcom_source=pcom_source, model=model)),
                          weighted_fde_loss(yaw_weight), config, out, dataset_info=dataset_info,
                          extra={"pcom_source": pcom_source, **({"yaw_weight": yaw_weight} if yaw_weight != 1.0 else {})},
                          description="FDE",
                          final_metrics=lambda best: fde_pcom_vs_vcom(best, normalizer, val))


def main(argv=None) -> TrainResult:
    parser = common_parser("Train the Forward Dynamics Estimator (FDE).", batch_size=200, lr=1e-4)
    parser.add_argument("--pcom-source", choices=PCOM_SOURCES, default="pcom",
                        help="PCOM input: ground truth, or VCOM (pcom_rel = 0) for the baseline")
    parser.add_argument("--hidden", type=int, nargs="+", default=[64, 64], metavar="WIDTH",
                        help="hidden layer widths (paper: 64 64)")
    parser.add_argument("--dropout", type=float, default=0.1, help="before the output layer (paper: 0.1)")
    parser.add_argument("--frame", choices=FRAMES, default="table",
                        help="axes of the vectors in and out: the table's (paper) or each push's (extension)")
    parser.add_argument("--footprint", action="store_true",
                        help="extension: the top face's second moments as three more inputs")
    parser.add_argument("--yaw-weight", type=float, default=1.0,
                        help="weight of the normalised dyaw error in the loss, dx and dy weigh 1 (paper: 1)")
    args = parser.parse_args(argv)
    if not args.yaw_weight > 0:
        parser.error(f"--yaw-weight: must be > 0, got {args.yaw_weight}")
    if any(width < 1 for width in args.hidden):
        parser.error(f"--hidden: widths must be >= 1, got {args.hidden}")
    if not 0.0 <= args.dropout < 1.0:
        parser.error(f"--dropout: must be in [0, 1), got {args.dropout}")
    return train_fde(args.data, args.out, config_from_args(args), val_fraction=args.val_fraction,
                     model_config={"hidden": tuple(args.hidden), "dropout": args.dropout, "frame": args.frame,
                                   "footprint": args.footprint},
                     pcom_source=args.pcom_source, yaw_weight=args.yaw_weight)


if __name__ == "__main__":
    main()
