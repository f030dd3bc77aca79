"""Train CAP: NLL of the recorded push under the predicted mixture (paper Eq. 5).

The encoder is trained jointly here (no ImageNet weights are available) and reused,
frozen, by PPE through this checkpoint. Paper defaults: Adam, batch 64, lr 1e-3.

    python -m push_learning.training.train_cap --data DIR --out cap.pt [--components 8]
"""
from __future__ import annotations

from torch.utils.data import TensorDataset

from push_learning.metrics import cap_nll
from push_planner.models.cap import CoarseActionPredictor
from push_planner.models.inputs import CAP_FIELDS, cap_batch, crops_tensor, fit_normalizer
from push_planner.models.mdn import kmeans_centres
from push_learning.training.data import load_split_transitions
from push_learning.training.loop import (TrainConfig, TrainResult, common_parser, config_from_args,
                                         seed_everything, train_and_save)

KMEANS_MAX_POINTS = 20000  # k-means of a random subset is enough to spread the initial means


def cap_loss(model: CoarseActionPredictor, batch):
    crops, pcom, action = batch
    return model(crops_tensor(crops), pcom).nll(action)


def train_cap(data_dir, out, config: TrainConfig | None = None, *, val_fraction: float = 0.1,
              model_config: dict | None = None, crop_fn=None) -> TrainResult:
    config = config or TrainConfig(batch_size=64, lr=1e-3)
    train, val, dataset_info = load_split_transitions(data_dir, val_fraction, config.seed, crop_fn)
    normalizer = fit_normalizer(train, CAP_FIELDS)
    seed_everything(config.seed, config.threads)   # the initial weights: from the seed, not the process
    model = CoarseActionPredictor(**(model_config or {}))
    train_batch, val_batch = cap_batch(train, normalizer), cap_batch(val, normalizer)
    actions = train_batch[2].numpy()
    subset = actions[:KMEANS_MAX_POINTS]
    if len(subset) >= model.config["num_components"]:
        model.head.init_means_(kmeans_centres(subset, model.config["num_components"], seed=config.seed))
    return train_and_save(model, normalizer, TensorDataset(*train_batch), TensorDataset(*val_batch), cap_loss, config,
                          out, dataset_info=dataset_info, description="CAP",
                          final_metrics=lambda best: cap_nll(best, normalizer, val))


def main(argv=None) -> TrainResult:
    parser = common_parser("Train the Coarse Action Predictor (CAP).", batch_size=64, lr=1e-3)
    parser.add_argument("--components", type=int, default=8, help="mixture components C")
    parser.add_argument("--encoder", choices=("small", "resnet18"), default="small")
    parser.add_argument("--feature-dim", type=int, default=128, help="encoder feature size")
    parser.add_argument("--encoder-channels", type=int, nargs="+", default=None, metavar="C",
                        help="conv widths of the small encoder, one per layer (default: MaskEncoder's, "
                             "32 64 64 128); fewer or narrower layers make a decision faster")
    args = parser.parse_args(argv)
    encoder = {"arch": args.encoder, "feature_dim": args.feature_dim}
    if args.encoder_channels is not None:
        if args.encoder != "small":
            parser.error("--encoder-channels sets the small encoder's widths; --encoder resnet18 has its own")
        if any(width < 1 for width in args.encoder_channels):
            parser.error(f"--encoder-channels: widths must be >= 1, got {args.encoder_channels}")
        encoder["channels"] = args.encoder_channels
    model_config = {"num_components": args.components, "encoder": encoder}
    return train_cap(args.data, args.out, config_from_args(args), val_fraction=args.val_fraction,
                     model_config=model_config)


if __name__ == "__main__":
    main()
