"""Temporally coloured Gaussian noise for acting: a sequence whose power falls as 1 / f^beta.

beta = 0 is white noise (independent draws, TQC's own sampling), beta = 1 pink, beta = 2 red
(a random walk). Pink action noise explores off-policy continuous-control learners better than
white (Eberhard et al., "Pink Noise Is All You Need", ICLR 2023): on an acceleration interface
such as the S_R policy's, white noise partly averages out, while pink noise holds a direction long
enough to reach a different pose. Only the acting noise changes; the learner's
updates keep their own independent samples.
"""
from __future__ import annotations

import torch


def colored_noise(beta: float, length: int, dim: int) -> torch.Tensor:
    """[length, dim] samples, each coordinate N(0, 1) over sequences, with power spectrum 1 / f^beta,
    drawn from torch's global generator.

    Spectral synthesis: Gaussian Fourier coefficients scaled by f^(-beta / 2), the frequencies
    below 1 / length held at it (the sequence cannot carry them), then the inverse real FFT,
    divided by the standard deviation that scaling gives each sample.
    """
    if length < 1 or dim < 1:
        raise ValueError(f"colored noise needs length >= 1 and dim >= 1, got {length} and {dim}")
    if beta < 0:
        raise ValueError(f"noise beta must be >= 0 (0 white, 1 pink), got {beta}")
    f = torch.fft.rfftfreq(length, dtype=torch.float64)
    f[0] = 1.0 / length
    scale = f.pow(-beta / 2.0)
    real = torch.randn(dim, f.numel(), dtype=torch.float64) * scale
    imag = torch.randn(dim, f.numel(), dtype=torch.float64) * scale
    imag[:, 0] = 0.0  # the mean term is real
    weights = scale.pow(2) * 4.0  # variance each frequency adds to a sample, in units of 1 / length^2
    weights[0] = scale[0] ** 2
    if length % 2 == 0:  # the Nyquist term is real too
        imag[:, -1] = 0.0
        weights[-1] = scale[-1] ** 2
    series = torch.fft.irfft(torch.complex(real, imag), n=length, dim=-1)
    std = weights.sum().sqrt() / length
    return (series / std).T.to(torch.float32).contiguous()


class NoiseStream:
    """Per-step coloured acting noise (beta > 0) for one episode (`TQCAgent.start_episode` makes a
    new stream at each reset): one sequence of `length` steps; a longer episode continues on a
    fresh one."""

    def __init__(self, beta: float, dim: int, length: int):
        if beta <= 0:
            raise ValueError(f"a noise stream is for coloured noise, beta > 0; got {beta} (white noise: sample)")
        self.beta, self.dim, self.length = beta, dim, length
        self._sequence: torch.Tensor | None = None
        self._t = 0

    def next(self) -> torch.Tensor:
        """[dim] noise for this step, from torch's global generator (saved with a checkpoint)."""
        if self._sequence is None or self._t >= self.length:
            self._sequence, self._t = colored_noise(self.beta, self.length, self.dim), 0
        self._t += 1
        return self._sequence[self._t - 1]
