"""Slim training module (extra ``[train]``, PyTorch): three backbones, the two-stage scheme of
the MapViT paper (self-supervised next-depth-map pre-training, then supervised fine-tuning on a
label map), metrics per evaluation area, checkpoints."""
