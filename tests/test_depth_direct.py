"""Tier 3: the depth path through Embree called directly (:mod:`raytrace.embree_direct`: imported
surfaces, and the reference that tests/test_box_tops.py checks the boxes' exact path against)
against the embreex caster it replaced.

Tolerance: none. Distances, triangle ids and depth maps must be equal bit for bit.
"""

import os

import numpy as np
import pytest

from raytrace import EmbreeCaster, TriangleMesh, check_rays, embree_direct, height_below
from raytrace.heightmap import mesh_height_below
from warehouse_gen.config import DatasetConfig, RenderConfig
from warehouse_gen.generation import sequence_spec
from warehouse_gen.geometry import RAY_START_ABOVE_M, depth_mesh, render_depth_mesh
from warehouse_gen.seeding import sample_rng

pytestmark = pytest.mark.skipif(not embree_direct.available(), reason="no libembree4 to call")


def embreex_depth(scene, grid):
    """Today's depth map through embreex: ``EmbreeCaster`` + ``height_below``."""
    h = scene.room_size_m[2]
    height = height_below(EmbreeCaster(depth_mesh(scene)), grid, h + RAY_START_ABOVE_M)
    return np.clip(height / h, 0.0, 1.0).astype(np.float32)


@pytest.mark.parametrize("resolution", [64, 128])
def test_default_warehouse_depth_mesh_is_embreex_bit_for_bit(resolution):
    config = DatasetConfig(render=RenderConfig(resolution=resolution))
    grid = config.grid_spec()
    for base in (0, 1):
        spec = sequence_spec(config, base)
        for frame in (0, 7, 19):
            scene = spec.scene_at(spec.time_s(frame), sample_rng(config.seed, 31 * base + frame))
            h = scene.room_size_m[2]
            new, old = render_depth_mesh(depth_mesh(scene), grid, h), embreex_depth(scene, grid)
            assert new.dtype == old.dtype == np.float32
            assert new.tobytes() == old.tobytes(), (base, frame)


def test_random_triangles_and_rays_match_embreex():
    rng = np.random.default_rng(3)
    n_tri = 300
    centres = rng.uniform(0, 10, (n_tri, 1, 3))
    mesh = TriangleMesh(
        (centres + rng.normal(0, 0.7, (n_tri, 3, 3))).reshape(-1, 3),
        np.arange(3 * n_tri).reshape(-1, 3),
        np.zeros(n_tri, np.int16),
        np.full(n_tri, -1),
    )
    origins = rng.uniform(-2, 12, (4000, 3))
    directions = rng.normal(size=(4000, 3))
    limit = rng.uniform(0.5, 20, 4000)
    limit[::3] = np.inf  # unbounded rays too
    caster = EmbreeCaster(mesh)
    o32, d32, t32 = caster.prepare(*check_rays(origins, directions, limit))
    ref = caster.raw_first_hit(o32, d32, t32)
    offset, vertices32 = embree_direct.mesh_local_frame(mesh)
    assert np.array_equal(offset, caster.local_origin_m)
    dist, tri = embree_direct.DirectEmbreeScene(vertices32, mesh.faces).intersect(o32, d32, t32)
    assert (tri >= 0).sum() > 500 and (tri == -1).sum() > 500  # hits and misses both tested
    assert np.array_equal(tri, ref["primID"])
    assert dist.tobytes() == ref["tfar"].tobytes()


def test_empty_mesh_and_fallback_give_the_same_heights(monkeypatch):
    config = DatasetConfig(render=RenderConfig(resolution=32))
    grid, z = config.grid_spec(), config.room.height_m + RAY_START_ABOVE_M
    empty = TriangleMesh(
        np.zeros((0, 3)), np.zeros((0, 3), int), np.zeros(0, np.int16), np.zeros(0)
    )
    assert not mesh_height_below(empty, grid, z).any()
    spec = sequence_spec(config, 0)
    mesh = depth_mesh(spec.scene_at(spec.time_s(0)))
    direct = mesh_height_below(mesh, grid, z)
    monkeypatch.setattr(embree_direct, "available", lambda: False)  # embreex path
    assert mesh_height_below(mesh, grid, z).tobytes() == direct.tobytes()
    assert direct.tobytes() == height_below(EmbreeCaster(mesh), grid, z).tobytes()


def _depth_bytes(resolution):
    config = DatasetConfig(render=RenderConfig(resolution=resolution))
    spec = sequence_spec(config, 0)
    mesh = depth_mesh(
        spec.scene_at(spec.time_s(3))
    )  # cast with Embree (the boxes' own path casts none)
    return render_depth_mesh(mesh, config.grid_spec(), config.room.height_m).tobytes()


# slow tier, in one process: forked after other tests built Embree scenes on several TBB
# threads (an xdist worker), the child can hang in oneTBB (docs/performance.md)
@pytest.mark.slow
def test_a_forked_child_renders_with_its_own_device():
    import multiprocessing

    here = _depth_bytes(32)  # the parent's device exists now
    parent_device = embree_direct._device
    with multiprocessing.get_context("fork").Pool(1) as pool:
        child, device_pid, child_pid = pool.apply(_child_render, (32,))
    assert child == here
    assert device_pid == child_pid != os.getpid()  # the child made its own device
    assert embree_direct._device == parent_device


def _child_render(resolution):
    out = _depth_bytes(resolution)
    return out, embree_direct._device_pid, os.getpid()
