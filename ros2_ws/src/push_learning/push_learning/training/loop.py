"""The training loop all three models share: epochs, validation, early stopping, best checkpoint.

Each trainer supplies tensors (a `TensorDataset` for train and validation), a loss
function `loss_fn(model, batch) -> scalar tensor`, and a `save_best(metrics)` callback;
the loop does the rest the same way for CAP, FDE and PPE.
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import math
import random
import time
from typing import Callable, Sequence

import numpy as np
import torch
from torch import nn
from torch.utils.data import DataLoader, TensorDataset
from tqdm import tqdm

LossFn = Callable[[nn.Module, Sequence[torch.Tensor]], torch.Tensor]
LR_SCHEDULES = ("constant", "cosine")


@dataclasses.dataclass
class TrainConfig:
    """Optimisation settings; paper defaults differ per model (see each train_*.py)."""

    epochs: int = 100
    batch_size: int = 64
    lr: float = 1e-3
    patience: int = 10           # epochs without a validation improvement before stopping
    max_steps: int | None = None  # optimiser steps in all, a cap for smoke runs
    seed: int = 0
    threads: int = 1
    grad_clip: float | None = 5.0  # guards the MDN against rare huge NLL gradients
    min_delta: float = 0.0       # an improvement must beat the best by more than this
    progress: bool = True        # tqdm bars (the per-epoch summary line is printed either way)
    # "constant" (the paper's Adam at one rate) or "cosine": the rate falls along half a
    # cosine from `lr` to 0 over the run's optimiser steps (`epochs` x batches, or
    # `max_steps`), so the last epochs average out the noise of a constant rate's steps.
    lr_schedule: str = "constant"

    def __post_init__(self):
        for name in ("epochs", "batch_size", "patience", "threads"):
            if getattr(self, name) < 1:
                raise ValueError(f"TrainConfig.{name}: {getattr(self, name)}, must be >= 1")
        if self.max_steps is not None and self.max_steps < 1:
            raise ValueError(f"TrainConfig.max_steps: {self.max_steps}, must be >= 1 or None")
        if not self.lr > 0:
            raise ValueError(f"TrainConfig.lr: {self.lr}, must be > 0")
        if self.lr_schedule not in LR_SCHEDULES:
            raise ValueError(f"TrainConfig.lr_schedule: {self.lr_schedule!r}, must be one of {LR_SCHEDULES}")


@dataclasses.dataclass
class TrainResult:
    best_val_loss: float
    best_epoch: int
    epochs_run: int
    steps: int
    stopped_early: bool
    history: list[dict]
    seconds: float

    def as_metrics(self) -> dict:
        return {"best_val_loss": self.best_val_loss, "best_epoch": self.best_epoch, "epochs_run": self.epochs_run,
                "steps": self.steps, "stopped_early": self.stopped_early, "seconds": self.seconds,
                "history": self.history}


def seed_everything(seed: int, threads: int) -> torch.Generator:
    """Seed Python, numpy and torch, set torch's CPU threads; returns a generator for shuffling."""
    random.seed(seed)
    np.random.seed(seed)
    torch.manual_seed(seed)
    torch.set_num_threads(threads)
    return torch.Generator().manual_seed(seed)


@torch.no_grad()
def evaluate(model: nn.Module, dataset: TensorDataset, loss_fn: LossFn, batch_size: int) -> float:
    """Mean loss over a dataset, in eval mode (no dropout), weighted by batch size."""
    model.eval()
    total, count = 0.0, 0
    for batch in DataLoader(dataset, batch_size=batch_size, shuffle=False):
        rows = len(batch[0])
        total += float(loss_fn(model, batch)) * rows
        count += rows
    return total / max(count, 1)


def train(model: nn.Module, train_set: TensorDataset, val_set: TensorDataset, loss_fn: LossFn,
          config: TrainConfig, save_best: Callable[[dict], None] | None = None,
          parameters=None, description: str = "train") -> TrainResult:
    """Adam on `parameters` (default: those requiring grad); keeps the best validation epoch.

    `save_best(metrics)` is called whenever validation improves, with the metrics so far,
    so the checkpoint on disk is always the best model seen (and survives a crash).
    """
    if len(train_set) == 0 or len(val_set) == 0:
        raise ValueError(f"train: empty {'training' if len(train_set) == 0 else 'validation'} set")
    generator = seed_everything(config.seed, config.threads)
    parameters = [p for p in (parameters or model.parameters()) if p.requires_grad]
    optimiser = torch.optim.Adam(parameters, lr=config.lr)
    loader = DataLoader(train_set, batch_size=config.batch_size, shuffle=True, generator=generator)
    scheduler = None
    if config.lr_schedule == "cosine":
        total_steps = config.epochs * len(loader)
        if config.max_steps is not None:
            total_steps = min(total_steps, config.max_steps)
        scheduler = torch.optim.lr_scheduler.CosineAnnealingLR(optimiser, T_max=max(total_steps, 1))
    best, best_epoch, bad_epochs, steps, history = math.inf, -1, 0, 0, []
    start, stopped_early = time.monotonic(), False
    for epoch in range(config.epochs):
        model.train()
        running, seen = 0.0, 0
        bar = tqdm(loader, desc=f"{description} epoch {epoch}", leave=False, disable=not config.progress)
        for batch in bar:
            loss = loss_fn(model, batch)
            if not torch.isfinite(loss):
                raise FloatingPointError(f"{description}: loss became {float(loss)} at step {steps}")
            optimiser.zero_grad(set_to_none=True)
            loss.backward()
            if config.grad_clip is not None:
                nn.utils.clip_grad_norm_(parameters, config.grad_clip)
            optimiser.step()
            if scheduler is not None:
                scheduler.step()
            steps += 1
            running += float(loss.detach()) * len(batch[0])
            seen += len(batch[0])
            bar.set_postfix(loss=f"{running / seen:.4f}")
            if config.max_steps is not None and steps >= config.max_steps:
                break
        val_loss = evaluate(model, val_set, loss_fn, config.batch_size)
        history.append({"epoch": epoch, "train_loss": running / max(seen, 1), "val_loss": val_loss, "steps": steps,
                        "lr": optimiser.param_groups[0]["lr"]})
        tqdm.write(f"{description} epoch {epoch}: train {running / max(seen, 1):.4f}  val {val_loss:.4f}  "
                   f"steps {steps}")
        if val_loss < best - config.min_delta:
            best, best_epoch, bad_epochs = val_loss, epoch, 0
            if save_best is not None:
                save_best({"best_val_loss": best, "best_epoch": epoch, "steps": steps, "history": list(history)})
        else:
            bad_epochs += 1
        if config.max_steps is not None and steps >= config.max_steps:
            break
        if bad_epochs >= config.patience:
            stopped_early = True
            break
    return TrainResult(best, best_epoch, len(history), steps, stopped_early, history, time.monotonic() - start)


def common_parser(description: str, batch_size: int, lr: float) -> argparse.ArgumentParser:
    """The CLI arguments every trainer takes, with that model's paper defaults."""
    parser = argparse.ArgumentParser(description=description)
    parser.add_argument("--data", required=True, help="dataset directory (DatasetWriter output)")
    parser.add_argument("--out", required=True, help="checkpoint file to write (best validation epoch)")
    parser.add_argument("--epochs", type=int, default=100)
    parser.add_argument("--patience", type=int, default=10, help="epochs without improvement before stopping")
    parser.add_argument("--max-steps", type=int, default=None, help="stop after this many optimiser steps")
    parser.add_argument("--batch-size", type=int, default=batch_size)
    parser.add_argument("--lr", type=float, default=lr)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--threads", type=int, default=1, help="torch CPU threads")
    parser.add_argument("--val-fraction", type=float, default=0.1, help="fraction of whole sequences held out")
    parser.add_argument("--lr-schedule", choices=LR_SCHEDULES, default="constant",
                        help="constant (paper) or cosine: the rate falls from --lr to 0 over the run")
    parser.add_argument("--no-progress", action="store_true", help="no tqdm bars (logs, CI)")
    return parser


def config_from_args(args: argparse.Namespace) -> TrainConfig:
    return TrainConfig(epochs=args.epochs, batch_size=args.batch_size, lr=args.lr, patience=args.patience,
                       max_steps=args.max_steps, seed=args.seed, threads=args.threads,
                       progress=not args.no_progress, lr_schedule=args.lr_schedule)


def train_and_save(model: nn.Module, normalizer, train_set: TensorDataset, val_set: TensorDataset, loss_fn: LossFn,
                   config: TrainConfig, out, *, dataset_info: dict, extra: dict | None = None,
                   final_metrics: Callable[[nn.Module], dict] | None = None, description: str = "train") -> TrainResult:
    """`train`, keeping the best epoch in checkpoint `out`; then evaluate that best model with
    `final_metrics(model)` (held-out metrics in physical units) and store them in the checkpoint."""
    # Imported here: checkpoint imports every model, which the generic loop does not need.
    from push_planner.models.checkpoint import load_model, save_checkpoint

    settings = dataclasses.asdict(config)

    def save_best(metrics: dict) -> None:
        save_checkpoint(out, model, normalizer, dataset_info=dataset_info, metrics={**metrics, "train_config": settings},
                        extra=extra)

    result = train(model, train_set, val_set, loss_fn, config, save_best, description=description)
    best_model, _, info = load_model(out)
    metrics = {**info["metrics"], **result.as_metrics(), "train_config": settings}
    if final_metrics is not None:
        metrics["validation"] = final_metrics(best_model)
    save_checkpoint(out, best_model, normalizer, dataset_info=dataset_info, metrics=metrics, extra=extra)
    summary = {"checkpoint": str(out), "best_epoch": result.best_epoch, "best_val_loss": result.best_val_loss,
               "validation": metrics.get("validation")}
    tqdm.write(f"{description} done: {json.dumps(summary)}")
    return result
