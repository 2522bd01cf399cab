"""The shard store: every HDF5 file and the manifest of a dataset directory.

Nothing outside this package (and the loader, which reads shards with h5py alone) touches
HDF5: ruff's banned-API rule enforces it. :mod:`.schema` describes the format once;
:mod:`.writer` writes scene and label shards through the one atomic protocol of :mod:`.files`;
:mod:`.reader` reads them back; :mod:`.manifest` keeps the records and the journal;
:mod:`.directory` claims an output directory; :mod:`.verify` checks a dataset end to end.
"""

from .directory import claim_output, previous_manifest
from .files import (
    check_output_file,
    ensure_parent,
    file_matches,
    remove_temp_files,
    replaced_atomically,
    sha256_file,
    write_bytes_atomic,
)
from .manifest import (
    LabelRecord,
    ShardRecord,
    append_journal,
    build_manifest,
    carry_labels,
    config_digest,
    locate_sample,
    plain_label_record,
    plain_shard_name,
    read_journal,
    read_manifest,
    require_dataset_dir,
    stale_label_sets,
    write_json_atomic,
)
from .reader import check_shard, read_draws, read_grid_and_index, read_rows, read_scenes
from .schema import (
    DEFAULT_TARGET,
    DRAW_FIELDS,
    DRAWS_GROUP,
    IMPORT_UNITS,
    JOURNAL,
    LABEL_FIELDS,
    LABEL_NAME,
    LABELS_DIR,
    MANIFEST,
    SCENE_UNITS,
    SCHEMA_VERSION,
    TMP_NAME,
    draw_fields,
    draw_units,
    entry_has_channel,
    entry_placements,
    label_fields,
    label_file,
    label_units,
    shard_name,
)
from .verify import verify_dataset
from .writer import write_label_shard, write_scene_shard

__all__ = [
    "DEFAULT_TARGET",
    "DRAWS_GROUP",
    "DRAW_FIELDS",
    "draw_units",
    "IMPORT_UNITS",
    "JOURNAL",
    "LABELS_DIR",
    "LABEL_FIELDS",
    "LABEL_NAME",
    "MANIFEST",
    "SCENE_UNITS",
    "SCHEMA_VERSION",
    "TMP_NAME",
    "LabelRecord",
    "ShardRecord",
    "append_journal",
    "build_manifest",
    "carry_labels",
    "check_output_file",
    "check_shard",
    "claim_output",
    "config_digest",
    "draw_fields",
    "ensure_parent",
    "file_matches",
    "label_file",
    "entry_has_channel",
    "entry_placements",
    "label_fields",
    "label_units",
    "plain_label_record",
    "plain_shard_name",
    "locate_sample",
    "previous_manifest",
    "read_draws",
    "read_grid_and_index",
    "read_journal",
    "read_manifest",
    "read_rows",
    "read_scenes",
    "remove_temp_files",
    "replaced_atomically",
    "require_dataset_dir",
    "sha256_file",
    "shard_name",
    "stale_label_sets",
    "verify_dataset",
    "write_bytes_atomic",
    "write_json_atomic",
    "write_label_shard",
    "write_scene_shard",
]
