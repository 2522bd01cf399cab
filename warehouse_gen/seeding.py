"""Every random draw in whgen comes from a Generator derived here from the root seed.

Streams are separated by the first element of the SeedSequence spawn key, so that adding a new
kind of draw never shifts existing ones. Nothing depends on worker count or scheduling order.
"""

from __future__ import annotations

import numpy as np

#: Spawn-key streams; the numbers are part of the reproducibility contract.
STREAM_SCENE = 0  # base scene b: layout draws, goods phases and materials, obstacles
STREAM_VARIANT = 1  # augmentation variant v of base scene b
STREAM_SAMPLE = 2  # per-frame draws of global sample i (fill noise)
STREAM_LABEL = 3  # label draws of global sample i (the SBR ray-lattice rotation)
STREAM_LAYOUT = 4  # layout draws of base scene b (the ``layouts`` section; diverse presets)
STREAM_DRAWS = 5  # per-scene draws of sequence (b, v): transmitter, lamps, heat sources


def seed_sequence(root_seed: int, *key: int) -> np.random.SeedSequence:
    return np.random.SeedSequence(int(root_seed), spawn_key=tuple(int(k) for k in key))


def scene_rng(root_seed: int, base: int) -> np.random.Generator:
    """Generator of base scene ``base``."""
    return np.random.default_rng(seed_sequence(root_seed, STREAM_SCENE, base))


def variant_rng(root_seed: int, base: int, variant: int) -> np.random.Generator:
    """Generator of augmentation variant ``variant`` (>= 1) of base scene ``base``."""
    return np.random.default_rng(seed_sequence(root_seed, STREAM_VARIANT, base, variant))


def sample_rng(root_seed: int, sample_index: int) -> np.random.Generator:
    """Generator of the per-frame draws of global sample ``sample_index``."""
    return np.random.default_rng(seed_sequence(root_seed, STREAM_SAMPLE, sample_index))


def sample_seed(root_seed: int, sample_index: int) -> np.uint64:
    """The 64-bit seed word recorded with each sample (first state word of its SeedSequence)."""
    return seed_sequence(root_seed, STREAM_SAMPLE, sample_index).generate_state(1, np.uint64)[0]


def label_rng(root_seed: int, sample_index: int) -> np.random.Generator:
    """Generator of the label draws (Monte-Carlo parts) of global sample ``sample_index``."""
    return np.random.default_rng(seed_sequence(root_seed, STREAM_LABEL, sample_index))


def layout_rng(root_seed: int, base: int) -> np.random.Generator:
    """Generator of the layout draws of base scene ``base`` (``layouts`` section)."""
    return np.random.default_rng(seed_sequence(root_seed, STREAM_LAYOUT, base))


#: Sub-streams of :data:`STREAM_DRAWS`: one per kind of draw, so that switching one kind on or
#: off never changes the draws of another.
DRAW_KINDS = {"tx": 0, "lamps": 1, "heat_sources": 2}


def draws_rng(root_seed: int, base: int, variant: int, kind: str) -> np.random.Generator:
    """Generator of the per-scene draws of ``kind`` (a key of :data:`DRAW_KINDS`) of variant
    ``variant`` of base scene ``base`` (the ``draws`` section)."""
    key = (STREAM_DRAWS, base, variant, DRAW_KINDS[kind])
    return np.random.default_rng(seed_sequence(root_seed, *key))
