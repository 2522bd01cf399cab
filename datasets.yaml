# whgen dataset presets.
#
# Every preset is a partial DatasetConfig (warehouse_gen/config/): keys left out take the
# defaults, which describe the MapViT paper's 50 m x 50 m x 8 m warehouse (8 rows of
# back-to-back steel racks, 2 x 7 bays, 4 levels, 3.5 m aisles, a 4 m central cross corridor,
# goods of cardboard/wood/metal whose fill follows a 60 s sinusoid, people, AGVs and forklifts).
# Override any key on the command line: `whgen scenes --preset quickstart racks.rows=6`.
# `labels` name the label sets `whgen label DIR` builds when run without options (radio:
# transmitters `corner` = (1, 1) m or `center`, 0.5 m under the ceiling, 5 dBm, 3.5 GHz;
# light: four lamps along the central corridor; heat: three sources; see docs/light-heat.md).
# `whgen presets` lists these with their descriptions. Loaded with yaml.safe_load only.

presets:
  quickstart:
    description: "300 frames at 128 px (5 scenes x 2 variants x 30 frames); seconds on a laptop"
    seed: 0
    sequences: {scenes: 5, frames: 30, dt_s: 1.0, test_fraction: 0.2}
    augment: {variants: 1}
    render: {resolution: 128, dtype: float16}
    storage: {samples_per_shard: 60}
    labels:
      tx-corner: {tx: [corner]}
      light: {kind: light}
      heat: {kind: heat}

  mapvit-stage1:
    description: "paper stage 1: 10k linked frames (50 sequences x 200 frames, 1 s apart), 9:1 split by sequence"
    seed: 1
    sequences: {scenes: 50, frames: 200, dt_s: 1.0, test_fraction: 0.1}
    goods: {noise_std: 0.01}
    render: {resolution: 128, dtype: float16}
    storage: {samples_per_shard: 500}

  mapvit-stage2: &stage2
    description: "paper stage 2: 1k independent scenes (one frame each) to be labelled, 9:1 split"
    seed: 2
    sequences: {scenes: 1000, frames: 1, test_fraction: 0.1}
    render: {resolution: 128, dtype: float16}
    storage: {samples_per_shard: 100}
    labels:
      tx-corner: {tx: [corner]}
      tx-center: {tx: [center]}
      light: {kind: light}
      heat: {kind: heat}

  mapvit-ood:
    <<: *stage2
    description: "paper OOD test: like mapvit-stage2 (other scenes) with every rack in areas 1 and 4 removed"
    seed: 3
    ood: {remove_racks_in: [area1, area4]}
    labels:
      tx-corner: {tx: [corner]}

  mapvit-stage2-diverse:
    <<: *stage2
    description: "diverse layouts: like mapvit-stage2, but every base scene draws its rack rows, bays, levels, row direction (x or y), aisle and corridor widths, block (and corridor) position and rack material, and every scene its transmitter, lamps and heat sources (with powers) in free space, which its label sets use"
    seed: 5
    layouts: &diverse
      rows: [3, 9]
      bays: [3, 7]
      levels: [2, 5]
      aisle_width_m: [2.5, 5.0]
      corridor_width_m: [3.0, 7.0]
      orientations: [x, y]
      rack_materials: [metal, wood]
      shift_block: true
    draws: &draws
      tx: {height_m: [3.0, 7.5]}
      lamps: {count: [2, 6], below_ceiling_m: 0.5}
      heat_sources: {count: [1, 4], power_w_per_m: [20.0, 100.0]}
    labels:
      tx-scene: {tx: [scene], antenna: isotropic}
      light: {kind: light, lights: scene}
      heat: {kind: heat, sources: scene}

  mapvit-stage1-diverse:
    description: "stage-1 sequences on the layouts (and per-scene draws) of mapvit-stage2-diverse (50 sequences x 200 frames), 9:1 split by sequence"
    seed: 6
    sequences: {scenes: 50, frames: 200, dt_s: 1.0, test_fraction: 0.1}
    goods: {noise_std: 0.01}
    render: {resolution: 128, dtype: float16}
    storage: {samples_per_shard: 500}
    layouts: *diverse
    draws: *draws

  fewshot:
    description: "transfer experiments: 60 independent scenes (50 train + 10 test), as in the paper's 50-sample runs"
    seed: 4
    sequences: {scenes: 60, frames: 1, test_fraction: 0.166667}
    render: {resolution: 128, dtype: float16}
    storage: {samples_per_shard: 60}
    labels:
      tx-corner: {tx: [corner]}
      light: {kind: light}
      heat: {kind: heat}
