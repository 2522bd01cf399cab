"""Static warehouse structure: shell, rack bays, uprights, beams, goods slots and lanes.

A :class:`Layout` is fixed for one sequence. Bays are indexed ``(row, half, bay)``; a bay can
be absent (removed by augmentation or an out-of-distribution edit) and every row can be shifted
in y. Geometry is produced as arrays of boxes, vectorised over bays.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from warehouse_gen.config import DatasetConfig
from warehouse_gen.scene import CONTACT_GAP_M, KINDS, MATERIALS, Scene, make_boxes


@dataclass(frozen=True, eq=False)
class Lane:
    """A straight, obstacle-free strip an obstacle travels along.

    ``axis`` 0 runs along x, 1 along y. The strip spans ``[start_m, end_m]`` along the axis and
    ``[low_m, high_m]`` across it.
    """

    axis: int
    start_m: float
    end_m: float
    low_m: float
    high_m: float


@dataclass(frozen=True, eq=False)
class Layout:
    """Rack geometry of one sequence.

    Attributes
    ----------
    row_y0_m : (rows,) float64
        y of each row's front (low-y) face after shifting.
    half_x0_m : (2,) float64
        x of the first upright line of each half-row.
    present : (rows, 2, bays) bool
        Which bays exist.
    """

    config: DatasetConfig
    row_y0_m: np.ndarray
    half_x0_m: np.ndarray
    present: np.ndarray

    @property
    def racks(self):
        return self.config.racks

    def shell(self) -> Scene:
        """Floor, four walls and ceiling, all outside the interior."""
        room = self.config.room
        sx, sy, sz, w = room.size_x_m, room.size_y_m, room.height_m, room.wall_thickness_m
        lo = [
            (-w, -w, -w),  # floor slab
            (-w, -w, 0.0),  # wall y = 0
            (-w, sy, 0.0),  # wall y = sy
            (-w, 0.0, 0.0),  # wall x = 0
            (sx, 0.0, 0.0),  # wall x = sx
            (-w, -w, sz),  # ceiling slab
        ]
        hi = [
            (sx + w, sy + w, 0.0),
            (sx + w, 0.0, sz),
            (sx + w, sy + w, sz),
            (0.0, sy, sz),
            (sx + w, sy, sz),
            (sx + w, sy + w, sz + w),
        ]
        kind = [KINDS["floor"]] + [KINDS["wall"]] * 4 + [KINDS["ceiling"]]
        mats = [room.floor_material] + [room.wall_material] * 4 + [room.ceiling_material]
        return Scene(make_boxes(lo, hi), kind, [MATERIALS[m] for m in mats], self.room_size_m)

    @property
    def room_size_m(self):
        room = self.config.room
        return (room.size_x_m, room.size_y_m, room.height_m)

    def bay_x_m(self) -> np.ndarray:
        """(2, bays + 1) float64: x of the upright lines of each half-row."""
        r = self.racks
        return self.half_x0_m[:, None] + r.bay_width_m * np.arange(r.bays + 1)[None, :]

    def bay_footprints(self) -> np.ndarray:
        """(rows, 2, bays, 2, 2) float64: ``[..., 0, :]`` min (x, y), ``[..., 1, :]`` max."""
        r = self.racks
        bx = self.bay_x_m()
        x0 = np.broadcast_to(bx[None, :, :-1], self.present.shape)
        x1 = np.broadcast_to(bx[None, :, 1:], self.present.shape)
        y0 = np.broadcast_to(self.row_y0_m[:, None, None], self.present.shape)
        lo = np.stack([x0, y0], axis=-1)
        hi = np.stack([x1, y0 + r.depth_m], axis=-1)
        return np.stack([lo, hi], axis=-2)

    def rack_scene(self) -> Scene:
        """Uprights and beams of every present bay (beams merged over runs of present bays)."""
        r = self.racks
        if r.rows == 0 or not self.present.any():
            return _empty(self.room_size_m)
        u = r.upright_size_m
        side_depth = r.depth_m / r.sides
        # y of each side frame's front and back faces: (rows, sides, 2)
        side_y0 = self.row_y0_m[:, None] + side_depth * np.arange(r.sides)[None, :]
        frame_y = np.stack([side_y0, side_y0 + side_depth], axis=-1)
        # Uprights: on each upright line touching a present bay, at both faces of each side.
        pad = np.pad(self.present, ((0, 0), (0, 0), (1, 1)))
        line_used = pad[:, :, :-1] | pad[:, :, 1:]  # (rows, 2, bays + 1)
        ri, hi, li = np.nonzero(line_used)
        x = self.bay_x_m()[hi, li]
        lo_list, hi_list = [], []
        for s in range(r.sides):
            for face, inset in ((0, 0.0), (1, -u)):
                y = frame_y[ri, s, face] + inset
                lo_list.append(np.stack([x - u / 2, y, np.full_like(x, CONTACT_GAP_M)], axis=1))
                hi_list.append(np.stack([x + u / 2, y + u, np.full_like(x, r.height_m)], axis=1))
        upright_lo, upright_hi = np.concatenate(lo_list), np.concatenate(hi_list)
        # Beams: per run of consecutive present bays, per level >= 1, per side, per face.
        runs = _runs(self.present)  # (n, 4): row, half, first bay, last bay + 1
        bx = self.bay_x_m()
        beam_lo, beam_hi = [], []
        d = r.beam_depth_m
        for level in range(1, r.levels):
            z1 = level * r.level_height_m
            z0 = z1 - r.beam_height_m
            for s in range(r.sides):
                for face, inset in ((0, 0.0), (1, -d)):
                    y = frame_y[runs[:, 0], s, face] + inset
                    xa = bx[runs[:, 1], runs[:, 2]] + u / 2 + CONTACT_GAP_M
                    xb = bx[runs[:, 1], runs[:, 3]] - u / 2 - CONTACT_GAP_M
                    beam_lo.append(np.stack([xa, y, np.full_like(y, z0)], axis=1))
                    beam_hi.append(np.stack([xb, y + d, np.full_like(y, z1)], axis=1))
        parts_lo = [upright_lo] + beam_lo
        parts_hi = [upright_hi] + beam_hi
        kinds = np.concatenate(
            [np.full(len(upright_lo), KINDS["rack_upright"])]
            + [np.full(len(b), KINDS["rack_beam"]) for b in beam_lo]
        )
        boxes = make_boxes(np.concatenate(parts_lo), np.concatenate(parts_hi))
        mat = np.full(len(boxes), MATERIALS[r.material])
        return Scene(boxes, kinds, mat, self.room_size_m)

    def slot_positions(self) -> np.ndarray:
        """(rows, 2, bays, levels, sides, positions, 2, 3) float64 goods boxes at full height.

        Absent bays are included (callers mask them with :attr:`present`).
        """
        r, g = self.racks, self.config.goods
        u = r.upright_size_m
        bx = self.bay_x_m()  # (2, bays + 1)
        clear_x0 = bx[:, :-1] + u / 2
        pitch = (r.bay_width_m - u) / g.positions
        # centre of each position along x: (2, bays, positions)
        cx = clear_x0[:, :, None] + pitch * (np.arange(g.positions) + 0.5)[None, None, :]
        side_depth = r.depth_m / r.sides
        cy = (
            self.row_y0_m[:, None] + side_depth * (np.arange(r.sides) + 0.5)[None, :]
        )  # (rows, sides)
        z0 = r.level_height_m * np.arange(r.levels) + CONTACT_GAP_M  # on the floor or beams
        shape = (r.rows, 2, r.bays, r.levels, r.sides, g.positions)
        CX = np.broadcast_to(cx[None, :, :, None, None, :], shape)
        CY = np.broadcast_to(cy[:, None, None, None, :, None], shape)
        Z0 = np.broadcast_to(z0[None, None, None, :, None, None], shape)
        lo = np.stack([CX - g.box_width_m / 2, CY - g.box_depth_m / 2, Z0], axis=-1)
        hi = np.stack([CX + g.box_width_m / 2, CY + g.box_depth_m / 2, Z0 + g.max_height_m], -1)
        return np.stack([lo, hi], axis=-2)

    def lanes(self) -> list[Lane]:
        """Free strips: aisles between rows, the two perimeter aisles in y and in x, and the
        central corridor."""
        r = self.racks
        room = self.config.room
        sx, sy = room.size_x_m, room.size_y_m
        lanes = []
        if r.rows == 0:
            return [Lane(0, 0.0, sx, 0.0, sy)]
        y_edges = [0.0]
        for y0 in self.row_y0_m:
            y_edges += [float(y0), float(y0 + r.depth_m)]
        y_edges.append(sy)
        for a, b in zip(y_edges[0::2], y_edges[1::2]):
            lanes.append(Lane(0, 0.0, sx, a, b))  # along x, full length
        x_lo = float(self.half_x0_m[0]) - r.upright_size_m / 2
        x_hi = float(self.half_x0_m[1] + r.bays * r.bay_width_m) + r.upright_size_m / 2
        corridor_a = float(self.half_x0_m[0] + r.bays * r.bay_width_m) + r.upright_size_m / 2
        corridor_b = float(self.half_x0_m[1]) - r.upright_size_m / 2
        for a, b in ((0.0, x_lo), (corridor_a, corridor_b), (x_hi, sx)):
            lanes.append(Lane(1, 0.0, sy, a, b))
        return lanes


def _empty(room_size_m) -> Scene:
    return Scene(np.zeros((0, 2, 3), np.float32), [], [], room_size_m)


def _runs(present: np.ndarray) -> np.ndarray:
    """(n, 4) int: ``(row, half, first, stop)`` of each maximal run of present bays."""
    pad = np.pad(present.astype(np.int8), ((0, 0), (0, 0), (1, 1)))
    step = np.diff(pad, axis=2)
    r0, h0, starts = np.nonzero(step == 1)
    r1, h1, stops = np.nonzero(step == -1)
    # np.nonzero orders by (row, half, index) in both, so starts and stops pair up.
    return np.stack([r0, h0, starts, stops], axis=1).astype(np.int64)


def base_layout(config: DatasetConfig, block_start_m=None) -> Layout:
    """The unshifted layout with every bay present: racks centred in the room, or with the
    block's low (x, y) corner at ``block_start_m`` [m]."""
    r, room = config.racks, config.room
    if block_start_m is None:
        x_start = (room.size_x_m - r.block_x_m) / 2
        y_start = (room.size_y_m - r.block_y_m) / 2
    else:
        x_start, y_start = block_start_m
    row_y0 = y_start + (r.depth_m + r.aisle_width_m) * np.arange(r.rows)
    half_len = r.bays * r.bay_width_m
    half_x0 = np.array([x_start, x_start + half_len + r.corridor_width_m])
    present = np.ones((r.rows, 2, r.bays), dtype=bool)
    return Layout(config, row_y0.astype(np.float64), half_x0, present)
