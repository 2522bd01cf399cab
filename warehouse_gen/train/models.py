"""Three map-to-map backbones of about 0.6 M trainable parameters (as in the MapViT paper).

All take ``(B, C, H, W)`` maps in [0, 1] (C = input frames) and return ``(B, 1, H, W)``
(sigmoid, so predictions stay in [0, 1]). ``H`` and ``W`` must be multiples of 16.

- ``mlp``: a patch MLP (8 x 8 patches, one MLP shared by all patches, plus a learned position
  embedding): no spatial mixing beyond a patch, the paper's weakest baseline.
- ``cnn``: a U-Net encoder-decoder (3 down/up levels) with skip connections.
- ``vit``: a convolutional stem to 1/8 resolution, a ViT encoder over the 8 x 8 patch tokens,
  and a convolutional decoder that upsamples with skip connections from the stem.
"""

from __future__ import annotations

import torch
from torch import nn

MODELS = ("vit", "cnn", "mlp")


def n_params(model: nn.Module) -> int:
    return sum(p.numel() for p in model.parameters() if p.requires_grad)


def _block(cin, cout):
    return nn.Sequential(
        nn.Conv2d(cin, cout, 3, padding=1), nn.GroupNorm(2, cout), nn.GELU(),
        nn.Conv2d(cout, cout, 3, padding=1), nn.GroupNorm(2, cout), nn.GELU(),
    )  # fmt: skip


class PatchMLP(nn.Module):
    def __init__(self, in_channels=4, size=64, patch=8, hidden=384):
        super().__init__()
        self.patch = patch
        n = (size // patch) ** 2
        d = in_channels * patch * patch
        self.pos = nn.Parameter(torch.zeros(1, n, d))
        self.net = nn.Sequential(
            nn.Linear(d, hidden), nn.GELU(), nn.Linear(hidden, hidden), nn.GELU(),
            nn.Linear(hidden, hidden), nn.GELU(), nn.Linear(hidden, patch * patch),
        )  # fmt: skip

    def forward(self, x):
        b, c, h, w = x.shape
        p = self.patch
        t = x.unfold(2, p, p).unfold(3, p, p)  # b c h/p w/p p p
        t = t.permute(0, 2, 3, 1, 4, 5).reshape(b, (h // p) * (w // p), c * p * p)
        y = self.net(t + self.pos[:, : t.shape[1]])
        y = y.reshape(b, h // p, w // p, p, p).permute(0, 1, 3, 2, 4).reshape(b, 1, h, w)
        return torch.sigmoid(y)


class UNet(nn.Module):
    def __init__(self, in_channels=4, width=24):
        super().__init__()
        w = width
        self.e1, self.e2, self.e3 = _block(in_channels, w), _block(w, 2 * w), _block(2 * w, 4 * w)
        self.mid = _block(4 * w, 8 * w)
        self.pool = nn.MaxPool2d(2)
        self.u3, self.d3 = nn.ConvTranspose2d(8 * w, 4 * w, 2, 2), _block(8 * w, 4 * w)
        self.u2, self.d2 = nn.ConvTranspose2d(4 * w, 2 * w, 2, 2), _block(4 * w, 2 * w)
        self.u1, self.d1 = nn.ConvTranspose2d(2 * w, w, 2, 2), _block(2 * w, w)
        self.out = nn.Conv2d(w, 1, 1)

    def forward(self, x):
        s1 = self.e1(x)
        s2 = self.e2(self.pool(s1))
        s3 = self.e3(self.pool(s2))
        m = self.mid(self.pool(s3))
        y = self.d3(torch.cat([self.u3(m), s3], 1))
        y = self.d2(torch.cat([self.u2(y), s2], 1))
        y = self.d1(torch.cat([self.u1(y), s1], 1))
        return torch.sigmoid(self.out(y))


class ViTUNet(nn.Module):
    def __init__(self, in_channels=4, size=64, dim=128, depth=4, heads=4, width=16):
        super().__init__()
        w = width
        self.s1 = _block(in_channels, w)  # 1/1
        self.s2 = nn.Sequential(nn.MaxPool2d(2), _block(w, 2 * w))  # 1/2
        self.s3 = nn.Sequential(nn.MaxPool2d(2), _block(2 * w, 2 * w))  # 1/4
        self.embed = nn.Conv2d(2 * w, dim, 2, 2)  # 1/8 tokens
        n = (size // 8) ** 2
        self.pos = nn.Parameter(torch.zeros(1, n, dim))
        layer = nn.TransformerEncoderLayer(
            dim, heads, 2 * dim, dropout=0.0, batch_first=True, norm_first=True, activation="gelu"
        )
        self.encoder = nn.TransformerEncoder(layer, depth, enable_nested_tensor=False)
        self.u3, self.d3 = nn.ConvTranspose2d(dim, 2 * w, 2, 2), _block(4 * w, 2 * w)
        self.u2, self.d2 = nn.ConvTranspose2d(2 * w, 2 * w, 2, 2), _block(4 * w, w)
        self.u1, self.d1 = nn.ConvTranspose2d(w, w, 2, 2), _block(2 * w, w)
        self.out = nn.Conv2d(w, 1, 1)

    def forward(self, x):
        a = self.s1(x)
        b = self.s2(a)
        c = self.s3(b)
        t = self.embed(c)
        bsz, d, h, w = t.shape
        t = self.encoder(t.flatten(2).transpose(1, 2) + self.pos[:, : h * w])
        t = t.transpose(1, 2).reshape(bsz, d, h, w)
        y = self.d3(torch.cat([self.u3(t), c], 1))
        y = self.d2(torch.cat([self.u2(y), b], 1))
        y = self.d1(torch.cat([self.u1(y), a], 1))
        return torch.sigmoid(self.out(y))


def output_layer(model: nn.Module) -> nn.Module:
    """The layer that makes the output map's logits: the patch MLP's last linear layer, the
    U-Nets' final 1 x 1 convolution."""
    return model.net[-1] if isinstance(model, PatchMLP) else model.out


def reset_output_layer(model: nn.Module) -> None:
    """Draw the output layer's weights afresh (its own initialisation, from torch's seeded
    generator): fine-tuning then keeps what the backbone learned but not the logits it was
    trained to give for another target (a stage-1 MLP's are about -156 on stage-2 inputs, where
    the sigmoid has no gradient; docs/reproduction.md)."""
    output_layer(model).reset_parameters()


def build_model(name: str, in_channels: int, size: int, width: float = 1.0) -> nn.Module:
    """A backbone by name; ``width`` scales its size (1.0: about 0.6 M parameters)."""
    if name == "mlp":
        return PatchMLP(in_channels, size, hidden=max(8, int(round(460 * width))))
    if name == "cnn":
        return UNet(in_channels, width=max(2, int(round(9 * width)) * 2))
    if name == "vit":
        return ViTUNet(in_channels, size, dim=max(16, int(round(8 * width)) * 16), width=16)
    raise ValueError(f"unknown model {name!r} (choose {', '.join(MODELS)})")
