"""Diffusely scattered power on surface patches: the photon map of the final gather.

Every triangle is split into ``G x G`` equal sub-triangles in barycentric coordinates,
``G = ceil(longest edge / PATCH_EDGE_M)``; each sub-triangle has two sides. Forward rays
deposit at every surface they meet the power they would scatter diffusely there (the
effective-roughness share ``S^2 |R|^2`` of their power, whatever branch they go on with), by
the number of surfaces they met before. A Lambertian patch of area ``A`` scattering ``Phi``
has radiance ``L = Phi / (pi A)`` towards every direction of its side (Jensen, "Global
illumination using photon maps", 1996: the density estimate over a fixed patch).
"""

from __future__ import annotations

import numpy as np

#: Largest patch edge (metres, before the barycentric split rounds it down): 2 m keeps the
#: photons per patch high (the map's noise) and the radiance's blur well below the scale over
#: which the scattered field varies in a hall.
PATCH_EDGE_M = 2.0


#: Columns of :attr:`PhotonMap.photons` (one cache line per patch side and depth): the flux,
#: and with channel sums flux x length, flux x length^2 and the shortest length (metres from
#: the transmitter to the patch).
FLUX, FLUX_LENGTH, FLUX_LENGTH2, SHORTEST = range(4)


class PhotonMap:
    """Per patch side and per depth of arrival, the power scattered diffusely.

    Parameters
    ----------
    triangles : (nt, 3, 3) float, metres
    max_depth : int
        Photons arrive after 0 .. max_depth - 1 surfaces (a diffuse event is one more).
    channel : bool
        Also keep, per patch side and depth, the photons' path-length moments and shortest
        length (columns :data:`FLUX_LENGTH`, :data:`FLUX_LENGTH2`, :data:`SHORTEST`), for the
        channel maps (:mod:`labels.radio.channel`).

    Attributes
    ----------
    photons : (max(max_depth, 1), 2 n_patches, 4 or 1) float64, see :data:`FLUX`; after
        :meth:`radiance_table`, that table (built in place: the map is then read-only)
    """

    def __init__(self, triangles, max_depth: int, channel: bool = False):
        tri = np.asarray(triangles, dtype=np.float64)
        edges = np.stack([tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 1], tri[:, 0] - tri[:, 2]], 1)
        longest = np.linalg.norm(edges, axis=2).max(axis=1)
        self.splits = np.maximum(np.ceil(longest / PATCH_EDGE_M), 1).astype(np.int64)
        per_tri = self.splits**2
        self.base = np.concatenate([[0], np.cumsum(per_tri)[:-1]])
        self.n_patches = int(per_tri.sum())
        area_tri = 0.5 * np.linalg.norm(
            np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1
        )
        self.patch_area_m2 = np.repeat(area_tri / per_tri, per_tri)
        self.max_depth = int(max_depth)
        self.photons = self._empty(
            (max(self.max_depth, 1), 2 * self.n_patches, 4 if channel else 1)
        )
        self._is_table = False

    @staticmethod
    def _empty(shape) -> np.ndarray:
        out = np.zeros(shape)
        if shape[2] > SHORTEST:
            out[..., SHORTEST] = np.inf
        return out

    @property
    def channel(self) -> bool:
        return self.photons.shape[2] > SHORTEST

    def empty_like(self) -> PhotonMap:
        """A map of the same patches with no photons (for one chunk of rays)."""
        other = object.__new__(PhotonMap)
        other.__dict__.update(self.__dict__)
        other.photons = self._empty(self.photons.shape)
        other._is_table = False
        return other

    def add(self, other: PhotonMap) -> None:
        """Add the photons of ``other`` (same patches; neither may be a radiance table yet)."""
        self.writable()
        other.writable()
        if self.channel:
            shortest = np.minimum(self.photons[..., SHORTEST], other.photons[..., SHORTEST])
        self.photons += other.photons  # whole rows: a strided sum of three columns is slower
        if self.channel:
            self.photons[..., SHORTEST] = shortest

    def patch_side(self, triangle, u, v, back) -> np.ndarray:
        """Index of the patch side hit at barycentric ``(u, v)`` of ``triangle``; ``back`` where
        the ray came from behind the triangle's normal."""
        g = self.splits[triangle]
        uf = np.clip(u, 0.0, 1.0) * g
        vf = np.clip(v, 0.0, 1.0) * g
        i = np.minimum(np.floor(uf).astype(np.int64), g - 1)
        j = np.minimum(np.floor(vf).astype(np.int64), g - 1)
        # cell (i, j) of the barycentric grid holds an "up" sub-triangle and, where i + j <
        # g - 1, a "down" one (fractional parts summing past 1); both have area A / g^2.
        upper = ((uf - i) + (vf - j) > 1.0) & (i + j < g - 1)
        i = np.minimum(i, g - 1 - j)  # points on the hypotenuse
        # row-major over the g (g + 1) / 2 "up" cells, then the g (g - 1) / 2 "down" ones
        row_start = j * g - (j * (j - 1)) // 2
        up_index = row_start + i
        down_index = g * (g + 1) // 2 + (j * (g - 1) - (j * (j - 1)) // 2) + i
        local = np.where(upper, down_index, up_index)
        return 2 * (self.base[triangle] + local) + np.asarray(back, dtype=np.int64)

    def deposit(self, depth, patch_side, power) -> None:
        """Add diffusely scattered ``power`` at ``patch_side``, arrived after ``depth`` surfaces
        (all the same depth). The compiled forward loop adds to :attr:`photons` directly."""
        self.writable()
        if len(patch_side):
            self.photons[depth, :, FLUX] += np.bincount(patch_side, weights=power,
                                                        minlength=self.photons.shape[1])  # fmt: skip

    def writable(self) -> PhotonMap:
        """``self``, if photons may still be added (not yet turned into its radiance table)."""
        if self._is_table:
            raise RuntimeError("the photon map is already its radiance table: no more photons")
        return self

    def radiance_table(self, max_arrival_depth: int) -> np.ndarray:
        """(max_arrival_depth + 1, 2 n_patches, columns): row ``k`` holds, of the photons that
        arrived after at most ``k`` surfaces, the Lambertian radiance ``Phi / (pi A)`` (per unit
        transmit power; column :data:`FLUX`), with channel sums also radiance x length and x
        length^2 and the shortest length (the columns of :attr:`photons`).

        The first call turns :attr:`photons` into the table in place (a second array of the
        map's size, 80 MB with channel sums on the default warehouse, costs more to allocate
        and fill than the sums themselves); later deposits are refused."""
        if not self._is_table:
            table = self.photons
            if self.channel:
                shortest = np.minimum.accumulate(table[..., SHORTEST], axis=0)
            for k in range(1, table.shape[0]):  # cumulative over depth, as np.cumsum adds
                table[k] += table[k - 1]
            table /= np.pi * np.repeat(self.patch_area_m2, 2)[None, :, None]
            if self.channel:
                table[..., SHORTEST] = shortest
            self._is_table = True
        rows = min(max(max_arrival_depth, 0), self.photons.shape[0] - 1) + 1
        return self.photons[:rows]

    def radiance(self, patch_side, max_arrival_depth: int) -> np.ndarray:
        """Radiance of :meth:`radiance_table` at ``patch_side`` (0 where the depth is negative)."""
        if max_arrival_depth < 0:
            return np.zeros(len(patch_side))
        return self.radiance_table(max_arrival_depth)[-1, patch_side, FLUX]
