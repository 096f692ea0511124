"""Paper 3.2: latent flow matching over sets of panel tokens.

A garment is a set of panel tokens (:mod:`sewnb.flow.tokens`); a DiT (:mod:`sewnb.models.dit`)
learns the velocity of the straight path from Gaussian noise to a garment's tokens
(:mod:`sewnb.flow.path`: the path, the loss and the ODE samplers); :mod:`sewnb.flow.toy` shows the
same pieces on 2D points.
"""
