"""Configuration: what a dataset and its label sets are made of, validated before any work.

:mod:`.base` turns plain (YAML) data into frozen dataclasses, naming every problem by its key
path; :mod:`.sections` and :mod:`.dataset` describe a dataset, :mod:`.labelsets` its label
sets (their physics fields taken from the library configs of :mod:`labels`); :mod:`.presets`
reads ``datasets.yaml`` and ``KEY=VALUE`` overrides.
"""

from warehouse_gen.errors import ConfigError

from .base import MAX_NODES, Config, from_dict
from .dataset import DatasetConfig
from .labelsets import (
    LABEL_KINDS,
    HeatLabelConfig,
    LabelSetConfig,
    LightLabelConfig,
    RadioLabelConfig,
    parse_tx,
)
from .layouts import FLOAT_RANGES, INT_RANGES, LayoutsConfig
from .presets import (
    apply_overrides,
    default_presets_path,
    load_presets,
    parse_override,
    resolve_preset,
    resolved_preset_yaml,
)
from .sections import (
    DEFAULT_AREAS,
    DEFAULT_RESOLUTION,
    MAX_RESOLUTION,
    AugmentConfig,
    GoodsConfig,
    ObstacleKindConfig,
    ObstaclesConfig,
    OODConfig,
    RackConfig,
    RenderConfig,
    RoomConfig,
    SequenceConfig,
    StorageConfig,
)

__all__ = [
    "DEFAULT_AREAS",
    "DEFAULT_RESOLUTION",
    "FLOAT_RANGES",
    "INT_RANGES",
    "LABEL_KINDS",
    "MAX_NODES",
    "MAX_RESOLUTION",
    "AugmentConfig",
    "Config",
    "ConfigError",
    "DatasetConfig",
    "GoodsConfig",
    "HeatLabelConfig",
    "LabelSetConfig",
    "LayoutsConfig",
    "LightLabelConfig",
    "OODConfig",
    "ObstacleKindConfig",
    "ObstaclesConfig",
    "RackConfig",
    "RadioLabelConfig",
    "RenderConfig",
    "RoomConfig",
    "SequenceConfig",
    "StorageConfig",
    "apply_overrides",
    "default_presets_path",
    "from_dict",
    "load_presets",
    "parse_override",
    "parse_tx",
    "resolve_preset",
    "resolved_preset_yaml",
]
