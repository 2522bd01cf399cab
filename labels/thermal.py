"""Steady-state heat diffusion on the map grid: ``-div(k grad T) = q``.

Finite volumes on the ``(ny, nx)`` cells (5-point stencil, harmonic-mean face conductivities,
so an insulating cell really insulates), solved with a sparse direct factorisation (SuperLU).
Boundaries (the room's walls): fixed temperature (Dirichlet, half a cell from the centres),
convective (``-k dT/dn = h (T - T_amb)``) or insulated. Cells can also be held at a fixed
temperature (``fixed``). Cells that no conducting path joins to a wall or a fixed cell have no
determined temperature and take a given value; a source among them is refused. The model is
2-D: powers are per metre of height [W/m], conductivities [W/(m K)], so temperatures are those
of a horizontal slice.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np

from raytrace import GridSpec

from .errors import LabelInputError, Validated, is_finite_number, position_problem
from .geometry import LabelScene, receiver_points

BOUNDARY_KINDS = ("fixed", "convective", "insulated")


@dataclass(frozen=True)
class HeatSource(Validated):
    """A source of ``power_w_per_m`` [W per metre of height] in the cell containing (x, y)."""

    position_m: tuple[float, float]
    power_w_per_m: float = 50.0

    def _normalise(self):
        object.__setattr__(self, "position_m", tuple(float(v) for v in self.position_m[:2]))

    def _problems(self):
        if (
            problem := position_problem(self.position_m, 2, "(x, y) metres", exact=False)
        ) is not None:
            yield problem
        if not is_finite_number(self.power_w_per_m):
            yield "power_w_per_m", f"must be finite, got {self.power_w_per_m!r}"


@dataclass(frozen=True)
class ThermalConfig(Validated):
    """Material and boundary settings of the heat label.

    ``k_air_w_m_k`` is an effective conductivity of the free space (conduction plus mixing);
    obstacles (solids at ``evaluation_height_m``) get ``k_obstacle_w_m_k`` (0 = perfect insulator).
    """

    evaluation_height_m: float = 1.0
    ambient_c: float = 20.0
    k_air_w_m_k: float = 1.0
    k_obstacle_w_m_k: float = 0.05
    boundary: str = "fixed"
    h_convective_w_m2_k: float = 5.0
    delta_max_k: float = 40.0

    def _problems(self):
        for name in ("evaluation_height_m", "k_air_w_m_k", "h_convective_w_m2_k", "delta_max_k"):
            if not getattr(self, name) > 0:
                yield name, f"must be > 0, got {getattr(self, name)!r}"
        if not self.k_obstacle_w_m_k >= 0:
            yield "k_obstacle_w_m_k", f"must be >= 0, got {self.k_obstacle_w_m_k!r}"
        if self.boundary not in BOUNDARY_KINDS:
            yield "boundary", f"must be one of {', '.join(BOUNDARY_KINDS)}, got {self.boundary!r}"


@dataclass(frozen=True)
class Boundary:
    """One side of the grid: ``kind`` fixed (``value`` = temperature), convective (``value`` =
    ambient, ``h`` = coefficient [W/(m^2 K)]) or insulated."""

    kind: str = "fixed"
    value: float = 0.0
    h: float = 0.0


class EnclosedSource(LabelInputError):
    """A heat source in cells that no conducting path joins to a heat sink (no steady state);
    ``cell`` is its ``(row, column)``."""

    def __reduce__(self):  # rebuilt from the cell, not the message (pickled out of a worker)
        return (EnclosedSource, (self.cell,))

    def __init__(self, cell):
        self.cell = cell
        super().__init__(
            f"the heat source in cell (row {cell[0]}, column {cell[1]}) has no steady state: no "
            "path of non-zero conductivity joins it to a fixed or convective wall or a fixed cell"
        )


def solve_steady_heat(k, q, cell_size_m, boundaries, fixed=None, fixed_value=None,
                      floating_value=np.nan):  # fmt: skip
    """Solve ``-div(k grad T) = q`` on a ``(ny, nx)`` grid.

    Parameters
    ----------
    k : (ny, nx) float, W/(m K)
        Conductivity per cell (0 allowed: no flux through that cell's faces).
    q : (ny, nx) float, W/m
        Source power in each cell (per metre of height).
    cell_size_m : float
    boundaries : dict with keys "x0", "x1", "y0", "y1" -> Boundary
    fixed : (ny, nx) bool, optional
        Cells held at ``fixed_value`` (Dirichlet cells inside the domain).
    floating_value : float, same unit as the boundary values (default NaN)
        Temperature of the *floating* cells: those that no path of non-zero face conductance
        joins to a fixed or convective wall or to a fixed cell (a zero-k cell, a pocket walled
        in by zero-k cells, a room with insulated walls). Any constant solves their equations,
        so they get this one. A source among them has no steady state: :class:`EnclosedSource`.
        (Only k = 0 exactly disconnects: a pocket walled in by k = 1e-12 is solved, and a source
        in it comes out enormously hot.)

    Returns
    -------
    T : (ny, nx) float64
        Floating cells hold ``floating_value``, fixed cells ``fixed_value``.
    """
    # scipy.sparse is imported here, not with the module: every whgen command imports the label
    # configs, and only a heat label solves (about 0.35 s of each command's start-up)
    import scipy.sparse as sp

    k = np.asarray(k, dtype=np.float64)
    q = np.asarray(q, dtype=np.float64)
    ny, nx = k.shape
    n = nx * ny
    h = float(cell_size_m)
    idx = np.arange(n).reshape(ny, nx)
    diag = np.zeros((ny, nx))
    rhs = q.copy()  # W/m; the equation is written per cell: sum of face conductances (T - T_nb)
    rows, cols, vals = [], [], []

    def harmonic(a, b):
        s = a + b
        return np.where(s > 0, 2.0 * a * b / np.where(s > 0, s, 1.0), 0.0)

    # interior faces: conductance G = k_face * (face length h) / (distance h) = k_face
    for axis in (0, 1):
        a = k[:, :-1] if axis == 1 else k[:-1, :]
        b = k[:, 1:] if axis == 1 else k[1:, :]
        g = harmonic(a, b)
        ia = idx[:, :-1] if axis == 1 else idx[:-1, :]
        ib = idx[:, 1:] if axis == 1 else idx[1:, :]
        rows += [ia.ravel(), ib.ravel()]
        cols += [ib.ravel(), ia.ravel()]
        vals += [-g.ravel(), -g.ravel()]
        if axis == 1:
            diag[:, :-1] += g
            diag[:, 1:] += g
        else:
            diag[:-1, :] += g
            diag[1:, :] += g
    # boundary faces
    sides = {
        "x0": (slice(None), 0),
        "x1": (slice(None), nx - 1),
        "y0": (0, slice(None)),
        "y1": (ny - 1, slice(None)),
    }
    sinks = np.zeros((ny, nx), dtype=bool)  # cells with a conductance to a wall
    for name, sel in sides.items():
        bnd = boundaries.get(name, Boundary("insulated"))
        kk = k[sel]
        if bnd.kind == "fixed":
            g = 2.0 * kk  # half a cell to the wall: k * h / (h / 2)
        elif bnd.kind == "convective":
            with np.errstate(divide="ignore"):
                g = np.where(
                    kk > 0, 1.0 / (1.0 / (2.0 * np.where(kk > 0, kk, 1.0)) + 1.0 / (bnd.h * h)), 0.0
                )
        elif bnd.kind == "insulated":
            continue
        else:
            raise ValueError(f"unknown boundary kind {bnd.kind!r}")
        diag[sel] += g
        rhs[sel] += g * bnd.value
        sinks[sel] |= g > 0
    A = sp.csr_matrix(
        (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(n, n)
    ) + sp.diags(diag.ravel())
    b = rhs.ravel()
    held = np.zeros(n, dtype=bool) if fixed is None else np.asarray(fixed, dtype=bool).ravel()
    value = np.zeros(n)
    if held.any():
        value[:] = np.broadcast_to(np.asarray(fixed_value, dtype=np.float64), (ny, nx)).ravel()
    floating = _floating(A, sinks.ravel() | held)
    if floating.any():
        if (q.ravel()[floating] != 0).any():
            first = int(np.flatnonzero(floating & (q.ravel() != 0))[0])
            raise EnclosedSource(divmod(first, nx))
        value[floating] = floating_value
        held = held | floating
    if held.any():
        free = ~held
        A_ff = A[free][:, free]
        b_f = b[free] - A[free][:, held] @ value[held]
        T = value.copy()
        T[free] = _solve(A_ff, b_f)
        return T.reshape(ny, nx)
    return _solve(A, b).reshape(ny, nx)


def _floating(A, anchored) -> np.ndarray:
    """(n,) bool: cells in no connected component (links: non-zero off-diagonal conductances of
    ``A``) that holds an ``anchored`` cell (a heat sink: a wall or a fixed temperature)."""
    from scipy.sparse.csgraph import connected_components

    links = A.tocsr(copy=True)
    links.eliminate_zeros()  # a zero conductance is stored, but it is no link
    _, component = connected_components(links, directed=False)
    return ~np.isin(component, component[anchored])


def _solve(A, b):
    import scipy.sparse.linalg as spla

    # SuperLU, as documented (spsolve would take UMFPACK where scikit-umfpack is installed)
    return spla.spsolve(A.tocsc(), b, permc_spec="COLAMD", use_umfpack=False)


@dataclass(frozen=True, eq=False)
class TemperatureMap:
    """``temperature_c`` (ny, nx) float32 (NaN inside obstacles), ``normalised`` float32
    ``clip((T - ambient) / delta_max, 0, 1)``, ``valid`` bool (free cells), and the settings."""

    grid: GridSpec
    temperature_c: np.ndarray
    valid: np.ndarray
    normalised: np.ndarray
    ambient_c: float
    delta_max_k: float
    settings: dict = field(default_factory=dict)


def label_temperature(
    scene: LabelScene, sources, grid: GridSpec, config: ThermalConfig | None = None
):
    """Temperature map of ``scene`` on ``grid`` (stages: obstacles at the evaluation height ->
    conductivity and sources -> sparse solve -> normalise). Walls are the grid's edges."""
    config = config or ThermalConfig()
    sources = [sources] if isinstance(sources, HeatSource) else list(sources)
    pts = receiver_points(grid, config.evaluation_height_m)
    # obstacles: cells inside a solid, and cells an open sheet (a scanned wall) passes through
    solid = scene.inside_solid(pts).reshape(grid.shape) | scene.sheet_cells(
        grid, config.evaluation_height_m
    )
    k = np.where(solid, config.k_obstacle_w_m_k, config.k_air_w_m_k)
    q = np.zeros(grid.shape)
    cells = []
    for s in sources:
        col = int(np.floor((s.position_m[0] - grid.x_min_m) / grid.cell_size_m))
        row = int(np.floor((s.position_m[1] - grid.y_min_m) / grid.cell_size_m))
        if not (0 <= col < grid.nx and 0 <= row < grid.ny):
            raise LabelInputError(f"heat source at {s.position_m} m is outside the grid")
        q[row, col] += s.power_w_per_m
        cells.append((row, col))
    if config.boundary == "insulated" and q.any():
        raise LabelInputError("an insulated room with heat sources has no steady state")
    wall = Boundary(config.boundary, config.ambient_c, config.h_convective_w_m2_k)
    try:  # cells that no conducting path joins to the walls (walled in by k = 0) stay at ambient
        T = solve_steady_heat(k, q, grid.cell_size_m, dict.fromkeys(("x0", "x1", "y0", "y1"), wall),
                              floating_value=config.ambient_c)  # fmt: skip
    except EnclosedSource as e:
        s = next(s for s, cell in zip(sources, cells) if cell == e.cell)
        raise LabelInputError(
            f"heat source at {s.position_m} m has no steady state: it lies in an obstacle that "
            f"conducts nothing (k_obstacle_w_m_k = {config.k_obstacle_w_m_k:g}) or in free space "
            "walled in by such obstacles"
        ) from None
    valid = ~solid
    norm = np.clip((T - config.ambient_c) / config.delta_max_k, 0.0, 1.0)
    return TemperatureMap(
        grid=grid,
        temperature_c=np.where(valid, T, np.nan).astype(np.float32),
        valid=valid,
        normalised=np.where(valid, norm, 0.0).astype(np.float32),
        ambient_c=config.ambient_c,
        delta_max_k=config.delta_max_k,
        settings={
            "config": dataclasses.asdict(config),
            "sources": [dataclasses.asdict(s) for s in sources],
        },
    )
