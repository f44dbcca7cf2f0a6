"""A small VAE embedding (Kingma and Welling 2014), DemInf's choice of embedding for its KSG estimate.

Encoder and decoder are two-hidden-layer MLPs (`learned.MLPEnsemble` with one
member) on z-scored columns; the decoder is Gaussian with unit variance, the
prior N(0, I), the loss the negative ELBO with weight `beta` on the KL term.
The embedding of a row is its posterior mean. Trained by AdamW on minibatches
for `Training.steps` steps, all randomness under the caller's seed.
"""

from __future__ import annotations

import numpy as np
import torch

from study.metrics import learned
from study.metrics.base import MetricError

VAE_TRAINING = learned.Training(hidden=64, epochs=10.0, max_steps=2000, batch_size=512, lr=1e-3)
BETA = 1.0  # the plain ELBO: no reweighting of the KL term


def vae_embedding(
    data: np.ndarray, latent_dim: int, seed: int, metric: str, training: learned.Training = VAE_TRAINING
) -> np.ndarray:
    """(N, latent_dim) posterior means of a VAE fitted to the z-scored rows of `data`."""
    z = (data - data.mean(axis=0)) / np.maximum(data.std(axis=0), learned.STD_FLOOR)
    x = torch.as_tensor(z, dtype=torch.float32)[None]  # (1, N, d): one member
    d = x.shape[2]
    with learned.seeded(seed):
        encoder = learned.MLPEnsemble(1, d, 2 * latent_dim, training.hidden)
        decoder = learned.MLPEnsemble(1, latent_dim, d, training.hidden)
        params = [*encoder.parameters(), *decoder.parameters()]
        optimiser = torch.optim.AdamW(params, lr=training.lr, weight_decay=training.weight_decay)
        batch = min(training.batch_size, x.shape[1])
        for step in range(training.steps(x.shape[1])):
            xb = x[:, torch.randint(0, x.shape[1], (batch,))]
            mean, log_var = encoder(xb).chunk(2, dim=-1)
            log_var = log_var.clamp(-10.0, 10.0)
            sample = mean + torch.randn_like(mean) * torch.exp(0.5 * log_var)
            reconstruction = 0.5 * ((decoder(sample) - xb) ** 2).sum(-1)
            kl = 0.5 * (mean**2 + log_var.exp() - 1.0 - log_var).sum(-1)
            loss = (reconstruction + BETA * kl).mean()
            if not torch.isfinite(loss):
                raise MetricError(
                    f"metric {metric!r}: VAE loss became {loss.item()} at step {step}; it diverges"
                )
            optimiser.zero_grad(set_to_none=True)
            loss.backward()
            optimiser.step()
    with torch.no_grad():
        out = np.concatenate(
            [
                encoder(x[:, i : i + learned.PREDICT_CHUNK]).chunk(2, dim=-1)[0][0].numpy()
                for i in range(0, x.shape[1], learned.PREDICT_CHUNK)
            ]
        )
    return out.astype(np.float64)
