"""A tiny regression run used by tests/test_train.py (single process, torchrun, kill + resume).

usage: python train_worker.py OUT_JSON RUN_DIR [--kill-at STEP]
"""
import argparse
import json
import os
import signal

import torch

import sewnb
from sewnb.learn.trainer import TrainConfig, Trainer


class Points(torch.utils.data.Dataset):
    def __init__(self, n=256):
        g = torch.Generator().manual_seed(123)
        self.x = torch.randn(n, 4, generator=g)
        self.y = (self.x @ torch.tensor([1.0, -2.0, 0.5, 3.0]) + 0.1 * torch.randn(n, generator=g)).unsqueeze(1)
        self.epochs_seen = []

    def __len__(self):
        return len(self.x)

    def __getitem__(self, i):
        return self.x[i], self.y[i]

    def set_epoch(self, epoch):
        if not self.epochs_seen or self.epochs_seen[-1] != epoch:
            self.epochs_seen.append(epoch)


def loss_fn(model, batch):
    x, y = batch
    loss = torch.nn.functional.mse_loss(model(x), y)
    return loss, {"mse": loss.detach()}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("out")
    ap.add_argument("run_dir")
    ap.add_argument("--kill-at", type=int, default=0)
    a = ap.parse_args()
    sewnb.setup(0, verbose=False)
    torch.set_num_threads(1)
    model = torch.nn.Sequential(torch.nn.Linear(4, 16), torch.nn.Tanh(), torch.nn.Linear(16, 1))
    cfg = TrainConfig(steps=40, batch_size=32, lr=3e-2, lr_schedule="cosine", warmup=4, log_every=1,
                      ckpt_every=5, val_every=10, seed=7)
    data = Points()

    def kill(trainer, step):
        if a.kill_at and step == a.kill_at:
            os.kill(os.getpid(), signal.SIGKILL)

    tr = Trainer(model, loss_fn, data, cfg, val_set=Points(64), run_dir=a.run_dir, callbacks=[kill], progress=False)
    hist = tr.fit()
    if tr.rank == 0:
        params = [p.detach().flatten().tolist() for p in model.parameters()]
        with open(a.out, "w") as f:
            json.dump({"loss": hist["loss"], "step": hist["step"], "val": hist["val"], "params": params,
                       "world": tr.world}, f)


if __name__ == "__main__":
    main()
