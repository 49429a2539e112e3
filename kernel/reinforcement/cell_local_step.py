"""Per-cell local step of the rib optimization (thesis 003 §3.7.1): the lightest critically stressed blocks.

A triangular cell carries one block per side, of width ``w_i`` and thickness
``h_i``; its volume is (3.1) under the non-overlap constraints (3.2). Holding
each block's forces (3.15) fixed and making every block critically stressed
eliminates the widths, ``w = (g^t z + 6 g^b z^2) / sigma_0`` in ``z = 1 / h``
(3.17; (3.16) misprints ``6 g^b / h^3``), so the local problem (3.16) is a
minimum over the thicknesses alone. By Proposition 1 (extended to a minimum
thickness) a minimizer is a corner of the box or lies on the filled face
``sum y_i = 1``: the candidates are those corners and the vertices, edges,
creases and interior of that face (up to 37 per cell), the feasible ones
sorted by volume. A cell overfilled even at ``h_max`` comes back full, every
block overstressed by the same factor. The proof, the enumeration and what
random searches found: ``docs/notes/reinforcement.md``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit, prange

from kernel.core.tbb_order import prefer_bundled_tbb

prefer_bundled_tbb()  # lagrange's TBB before this module's parallel loops first run: see kernel.core.tbb_order

FEASIBILITY_SLACK = 1e-12
"""Slack on ``sum y <= 1`` and on the thickness bounds (relative). Filled
candidates solve (3.18) in closed form, so they miss it by rounding only
(~1e-16); the slack admits them and nothing that visibly overlaps."""
REPEAT_TOLERANCE = 1e-7
"""Two candidates whose ``z = 1/h`` agree to this share of the largest are the
same configuration (a golden-section search that ends at its bracket's end
lands within ~1e-10 of the vertex candidate there)."""
CURVE_SAMPLES = 24
"""Samples along each one-parameter family before golden-section refinement."""
GOLDEN_STEPS = 48
"""Golden-section steps: they shrink a two-sample bracket by 0.618^48 ~ 1e-10."""
FACE_SAMPLES = 12
"""Lattice size per parameter on the filled face (case 2)."""
COMPASS_STEPS = 160
"""Largest number of compass-search evaluations refining the face lattice's best point."""
_MAX_CANDIDATES = 37
_GOLDEN = 0.5 * (np.sqrt(5.0) - 1.0)


# --------------------------------------------------------------------------- compiled cell solver


@njit(cache=True, inline="always")
def _normalized_width(alpha, beta, z):
    """``y = alpha z + beta z^2`` (3.17), with the block at infinite z (zero thickness)
    as wide as it gets: infinitely, or not at all when unloaded."""
    if z == np.inf:
        return np.inf if alpha + beta > 0.0 else 0.0
    return z * (alpha + beta * z)


@njit(cache=True, inline="always")
def _root(alpha, beta, width):
    """Smallest z >= 0 with ``alpha z + beta z^2 = width`` (0 for width <= 0, inf if none)."""
    if width <= 0.0:
        return 0.0
    denominator = alpha + np.sqrt(alpha * alpha + 4.0 * beta * width)
    if denominator <= 0.0:
        return np.inf
    return 2.0 * width / denominator


@njit(cache=True)
def _unit_volume(z0, z1, z2, alpha, beta):
    """V / A (3.1), mm, for inverse thicknesses z (1/mm), sorting the blocks thickest first."""
    if z0 <= z1:
        if z1 <= z2:
            a, b, c = 0, 1, 2
        elif z0 <= z2:
            a, b, c = 0, 2, 1
        else:
            a, b, c = 2, 0, 1
    else:
        if z0 <= z2:
            a, b, c = 1, 0, 2
        elif z1 <= z2:
            a, b, c = 1, 2, 0
        else:
            a, b, c = 2, 1, 0
    z = (z0, z1, z2)
    za, zb, zc = z[a], z[b], z[c]
    # y h = alpha + beta z for each block.
    qa, qb, qc = alpha[a] + beta[a] * za, alpha[b] + beta[b] * zb, alpha[c] + beta[c] * zc
    ya, yb, yc = za * qa, zb * qb, zc * qc
    return qa * (2.0 - ya) + qb * (2.0 - 2.0 * ya - yb) + qc * (2.0 - 2.0 * ya - 2.0 * yb - yc)


@njit(cache=True)
def _add(candidates, volumes, count, z0, z1, z2, alpha, beta, low, high):
    """Append the configuration z if it satisfies (3.16); return the new count."""
    z = np.empty(3)
    z[0], z[1], z[2] = z0, z1, z2
    filled = 0.0
    for i in range(3):
        if not np.isfinite(z[i]) or z[i] < low * (1.0 - FEASIBILITY_SLACK) or z[i] > high * (1.0 + FEASIBILITY_SLACK):
            return count
        z[i] = min(max(z[i], low), high)
        filled += z[i] * (alpha[i] + beta[i] * z[i])
    if filled > 1.0 + FEASIBILITY_SLACK:
        return count
    candidates[count, 0], candidates[count, 1], candidates[count, 2] = z[0], z[1], z[2]
    volumes[count] = _unit_volume(z[0], z[1], z[2], alpha, beta)
    return count + 1


@njit(cache=True)
def _family_point(kind, i, j, k, bound, u, alpha, beta, z):
    """Write into z the filled configuration of a one-parameter family at parameter u.

    kind 0: block k at ``bound``, z_i = u, z_j solves (3.18).
    kind 1: z_i = z_j = u, z_k solves (3.18).
    """
    if kind == 0:
        z[k] = bound
        z[i] = u
        rest = 1.0 - _normalized_width(alpha[k], beta[k], bound) - _normalized_width(alpha[i], beta[i], u)
        z[j] = _root(alpha[j], beta[j], rest)
    else:
        z[i] = u
        z[j] = u
        rest = 1.0 - _normalized_width(alpha[i] + alpha[j], beta[i] + beta[j], u)
        z[k] = _root(alpha[k], beta[k], rest)


@njit(cache=True)
def _family_volume(kind, i, j, k, bound, u, alpha, beta, z):
    _family_point(kind, i, j, k, bound, u, alpha, beta, z)
    return _unit_volume(z[0], z[1], z[2], alpha, beta)


@njit(cache=True)
def _minimize_family(kind, i, j, k, bound, start, stop, alpha, beta, z):
    """Minimize V along a family over u in [start, stop]: samples, then golden section
    around the best one. Writes the best configuration into z."""
    best_u, best_v = start, np.inf
    step = (stop - start) / (CURVE_SAMPLES - 1)
    best_index = 0
    for index in range(CURVE_SAMPLES):
        u = start + index * step if index < CURVE_SAMPLES - 1 else stop
        v = _family_volume(kind, i, j, k, bound, u, alpha, beta, z)
        if v < best_v:
            best_u, best_v, best_index = u, v, index
    left = start + max(best_index - 1, 0) * step
    right = min(start + (best_index + 1) * step, stop)
    inner_left = right - _GOLDEN * (right - left)
    inner_right = left + _GOLDEN * (right - left)
    value_left = _family_volume(kind, i, j, k, bound, inner_left, alpha, beta, z)
    value_right = _family_volume(kind, i, j, k, bound, inner_right, alpha, beta, z)
    for _ in range(GOLDEN_STEPS):
        if value_left <= value_right:
            right, inner_right, value_right = inner_right, inner_left, value_left
            inner_left = right - _GOLDEN * (right - left)
            value_left = _family_volume(kind, i, j, k, bound, inner_left, alpha, beta, z)
        else:
            left, inner_left, value_left = inner_left, inner_right, value_right
            inner_right = left + _GOLDEN * (right - left)
            value_right = _family_volume(kind, i, j, k, bound, inner_right, alpha, beta, z)
    if value_left < best_v:
        best_u, best_v = inner_left, value_left
    if value_right < best_v:
        best_u, best_v = inner_right, value_right
    _family_point(kind, i, j, k, bound, best_u, alpha, beta, z)


@njit(cache=True)
def _face_point(s, t, alpha, beta, low, high, widest, z):
    """The point of the filled face at lattice parameters (s, t) in [0, 1]^2: z_0 from s
    over its range, z_1 from t over its range given z_0, z_2 from (3.18)."""
    start = max(low, _root(alpha[0], beta[0], 1.0 - widest[1] - widest[2]))
    stop = min(high, _root(alpha[0], beta[0], 1.0 - _normalized_width(alpha[1], beta[1], low) - _normalized_width(alpha[2], beta[2], low)))
    z[0] = start + s * (stop - start)
    rest = 1.0 - _normalized_width(alpha[0], beta[0], z[0])
    start = max(low, _root(alpha[1], beta[1], rest - widest[2]))
    stop = min(high, _root(alpha[1], beta[1], rest - _normalized_width(alpha[2], beta[2], low)))
    z[1] = start + t * (stop - start)
    z[2] = _root(alpha[2], beta[2], rest - _normalized_width(alpha[1], beta[1], z[1]))
    return _unit_volume(z[0], z[1], z[2], alpha, beta)


@njit(cache=True)
def _minimize_face(alpha, beta, low, high, widest, z):
    """Minimize V over the filled face (case 2): a lattice, then compass search."""
    best_s, best_t, best_v = 0.0, 0.0, np.inf
    for a in range(FACE_SAMPLES):
        for b in range(FACE_SAMPLES):
            s, t = a / (FACE_SAMPLES - 1), b / (FACE_SAMPLES - 1)
            v = _face_point(s, t, alpha, beta, low, high, widest, z)
            if v < best_v:
                best_s, best_t, best_v = s, t, v
    step = 0.5 / (FACE_SAMPLES - 1)
    evaluations = 0
    while step > 1e-10 and evaluations < COMPASS_STEPS:
        moved = False
        for direction in range(4):
            s = best_s + (step if direction == 0 else (-step if direction == 1 else 0.0))
            t = best_t + (step if direction == 2 else (-step if direction == 3 else 0.0))
            if s < 0.0 or s > 1.0 or t < 0.0 or t > 1.0:
                continue
            v = _face_point(s, t, alpha, beta, low, high, widest, z)
            evaluations += 1
            if v < best_v:
                best_s, best_t, best_v = s, t, v
                moved = True
                break
        if not moved:
            step *= 0.5
    _face_point(best_s, best_t, alpha, beta, low, high, widest, z)


@njit(cache=True)
def _cell_candidates(alpha, beta, low, high, candidates, volumes):
    """All candidate configurations of one cell (see the module docstring); returns their count."""
    count = 0
    z = np.empty(3)
    bounds = np.array([low, high]) if np.isfinite(high) else np.array([low])
    loaded = np.empty(3, dtype=np.bool_)
    narrowest = np.empty(3)
    widest = np.empty(3)
    for i in range(3):
        loaded[i] = alpha[i] + beta[i] > 0.0
        narrowest[i] = _normalized_width(alpha[i], beta[i], low)
        widest[i] = _normalized_width(alpha[i], beta[i], high)
    # Corners of the box (case 1 and its z_max relatives).
    for b0 in bounds:
        for b1 in bounds:
            for b2 in bounds:
                count = _add(candidates, volumes, count, b0, b1, b2, alpha, beta, low, high)
    for k in range(3):
        i, j = (k + 1) % 3, (k + 2) % 3
        # Filled vertices: blocks i, j at bounds, block k solves (3.18).
        for bi in bounds:
            for bj in bounds:
                z[i], z[j] = bi, bj
                z[k] = _root(alpha[k], beta[k], 1.0 - _normalized_width(alpha[i], beta[i], bi) - _normalized_width(alpha[j], beta[j], bj))
                count = _add(candidates, volumes, count, z[0], z[1], z[2], alpha, beta, low, high)
        # Filled vertices: blocks i, j equal, block k at a bound.
        for bk in bounds:
            z[k] = bk
            z[i] = _root(alpha[i] + alpha[j], beta[i] + beta[j], 1.0 - _normalized_width(alpha[k], beta[k], bk))
            z[j] = z[i]
            count = _add(candidates, volumes, count, z[0], z[1], z[2], alpha, beta, low, high)
    # The uniform filled cell.
    u = _root(alpha[0] + alpha[1] + alpha[2], beta[0] + beta[1] + beta[2], 1.0)
    count = _add(candidates, volumes, count, u, u, u, alpha, beta, low, high)
    for k in range(3):
        i, j = (k + 1) % 3, (k + 2) % 3
        # Edges of the face: block k at a bound (case 5 at z_min; z_max), i and j fill.
        if loaded[i] and loaded[j]:
            for bk in bounds:
                rest = 1.0 - _normalized_width(alpha[k], beta[k], bk)
                start = max(low, _root(alpha[i], beta[i], rest - widest[j]))
                stop = min(high, _root(alpha[i], beta[i], rest - narrowest[j]))
                if rest - narrowest[j] >= 0.0 and start < stop:
                    _minimize_family(0, i, j, k, bk, start, stop, alpha, beta, z)
                    count = _add(candidates, volumes, count, z[0], z[1], z[2], alpha, beta, low, high)
        # Creases of the face: z_i = z_j (cases 3 and 4), block k fills.
        if loaded[i] and loaded[j] and loaded[k]:
            pair_alpha, pair_beta = alpha[i] + alpha[j], beta[i] + beta[j]
            start = max(low, _root(pair_alpha, pair_beta, 1.0 - widest[k]))
            stop = min(high, _root(pair_alpha, pair_beta, 1.0 - narrowest[k]))
            if 1.0 - narrowest[k] >= 0.0 and start < stop:
                _minimize_family(1, i, j, k, 0.0, start, stop, alpha, beta, z)
                count = _add(candidates, volumes, count, z[0], z[1], z[2], alpha, beta, low, high)
    # Interior of the face (case 2). With an unloaded block the face is a cylinder over
    # the edge family of the other two, already searched.
    if (loaded[0] and loaded[1] and loaded[2] and narrowest[0] + narrowest[1] + narrowest[2] < 1.0
            and widest[0] + widest[1] + widest[2] > 1.0):
        _minimize_face(alpha, beta, low, high, widest, z)
        count = _add(candidates, volumes, count, z[0], z[1], z[2], alpha, beta, low, high)
    return count


@njit(cache=True, parallel=True)
def _solve_cells(alpha, beta, low, high, keep):
    """Best ``keep`` distinct candidates per cell: z (c, keep, 3), V/A (c, keep), counts (c,),
    and per cell the width sum at z_min (> 1 marks an infeasible cell)."""
    cells = alpha.shape[0]
    best_z = np.empty((cells, keep, 3))
    best_v = np.empty((cells, keep))
    kept = np.zeros(cells, dtype=np.int64)
    overfill = np.empty(cells)
    unloaded_z = high if np.isfinite(high) else low
    for c in prange(cells):
        a, b = alpha[c], beta[c]
        narrow_sum = 0.0
        for i in range(3):
            narrow_sum += _normalized_width(a[i], b[i], low)
        overfill[c] = narrow_sum
        if narrow_sum > 1.0 + FEASIBILITY_SLACK:
            for i in range(3):
                best_z[c, :, i] = low
            best_v[c, :] = 1.0 / low
            kept[c] = 1
            continue
        candidates = np.empty((_MAX_CANDIDATES, 3))
        volumes = np.empty(_MAX_CANDIDATES)
        count = _cell_candidates(a, b, low, high, candidates, volumes)
        for m in range(count):
            for i in range(3):
                if a[i] + b[i] <= 0.0:
                    candidates[m, i] = unloaded_z
        order = np.argsort(volumes[:count])
        n = 0
        for m in order:
            repeated = False
            for r in range(n):
                scale = max(best_z[c, r, 0], best_z[c, r, 1], best_z[c, r, 2], candidates[m, 0], candidates[m, 1], candidates[m, 2])
                if (abs(best_z[c, r, 0] - candidates[m, 0]) <= REPEAT_TOLERANCE * scale
                        and abs(best_z[c, r, 1] - candidates[m, 1]) <= REPEAT_TOLERANCE * scale
                        and abs(best_z[c, r, 2] - candidates[m, 2]) <= REPEAT_TOLERANCE * scale):
                    repeated = True
                    break
            if repeated:
                continue
            best_z[c, n] = candidates[m]
            best_v[c, n] = volumes[m]
            n += 1
            if n == keep:
                break
        kept[c] = n
        for r in range(n, keep):
            best_z[c, r] = best_z[c, n - 1]
            best_v[c, r] = best_v[c, n - 1]
    return best_z, best_v, kept, overfill


# --------------------------------------------------------------------------- public API


@dataclass(frozen=True)
class LocalStep:
    """The local step's result for c cells and K kept candidates.

    Attributes
    ----------
    thickness : (c, 3) float, mm
        Block thicknesses h_i, one per cell side.
    width : (c, 3) float, mm
        Block widths w_i = a_i y_i, critical by (3.17) for feasible cells.
    volume : (c,) float, mm^3
        Cell volumes (3.1).
    feasible : (c,) bool
        False where the blocks overfill the cell even at ``max_thickness``:
        no point satisfies (3.16). Such a cell is returned filled at
        ``max_thickness``, its widths in proportion to their critical values.
    overload : (c,) float
        Largest block stress over ``sigma0``: 1 where feasible (every loaded
        block is critical), the common overstress factor ``sum_i y_i(h_max)``
        of the filled repair where not.
    candidate_thickness : (c, K, 3) float, mm
    candidate_width : (c, K, 3) float, mm
    candidate_volume : (c, K) float, mm^3
        The K lightest distinct candidate solutions of (3.16), by increasing
        volume; the first is the solution. Cells with fewer candidates repeat
        their last one (``candidate_count`` says how many are distinct).
    candidate_count : (c,) int
        Number of distinct candidates, 1 <= count <= K.
    """

    thickness: np.ndarray
    width: np.ndarray
    volume: np.ndarray
    feasible: np.ndarray
    overload: np.ndarray
    candidate_thickness: np.ndarray
    candidate_width: np.ndarray
    candidate_volume: np.ndarray
    candidate_count: np.ndarray


def _cell_array(value, name: str, columns: int | None) -> np.ndarray:
    array = np.asarray(value, dtype=float)
    wanted = "(c, 3)" if columns else "(c,)"
    if (columns and (array.ndim != 2 or array.shape[1] != columns)) or (not columns and array.ndim != 1):
        raise ValueError(f"{name} must have shape {wanted}, got {array.shape}")
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name} must be finite, got {array[~np.isfinite(array)][:3]} at cells {np.unique(np.argwhere(~np.isfinite(array))[:, 0])[:5]}")
    return array


def _check_at_least(array: np.ndarray, name: str, floor: float, strict: bool) -> None:
    bad = array <= floor if strict else array < floor
    if np.any(bad):
        rule = ">" if strict else ">="
        cells = np.unique(np.argwhere(bad)[:, 0])[:5]
        raise ValueError(f"{name} must be {rule} {floor}, got {array[bad][:3]} at cells {cells}")


def _check_cell_count(arrays: dict[str, np.ndarray]) -> None:
    counts = {name: array.shape[0] for name, array in arrays.items()}
    if len(set(counts.values())) > 1:
        raise ValueError(f"all inputs must describe the same cells, got counts {counts}")


def _positive_number(value, name: str, allow_zero: bool = False) -> float:
    number = float(value)
    if not np.isfinite(number) or number < 0 or (number == 0 and not allow_zero):
        rule = ">= 0" if allow_zero else "> 0"
        raise ValueError(f"{name} must be a finite number {rule}, got {value!r}")
    return number


def cell_volume(widths_normalized: np.ndarray, thickness: np.ndarray, area: np.ndarray) -> np.ndarray:
    """Volume (3.1) of the three extruded trapezoidal blocks of each triangular cell.

    Parameters
    ----------
    widths_normalized : (c, 3) float
        y_i = w_i / a_i, block width over the cell height on side i; must
        satisfy (3.2): y >= 0 and y_1 + y_2 + y_3 <= 1.
    thickness : (c, 3) float, mm
        Block thicknesses h_i >= 0.
    area : (c,) float, mm^2
        Cell areas A = a_i l_i / 2.

    Returns
    -------
    (c,) float, mm^3
        ``A ((2 - y_i) y_i h_i + (2 - 2 y_i - y_j) y_j h_j + (2 - 2 y_i - 2 y_j - y_k) y_k h_k)``
        with (i, j, k) sorting the thicknesses in decreasing order: the volume
        of the union of the blocks, where overlapping corners take the larger
        thickness. Equal to the largest of the six permuted expressions.

    Raises
    ------
    ValueError
        For wrong shapes, non-finite values, negative widths or thicknesses,
        nonpositive areas, or blocks that overlap (sum y > 1).
    """
    widths_normalized = _cell_array(widths_normalized, "widths_normalized", 3)
    thickness = _cell_array(thickness, "thickness", 3)
    area = _cell_array(area, "area", None)
    _check_cell_count({"widths_normalized": widths_normalized, "thickness": thickness, "area": area})
    _check_at_least(widths_normalized, "widths_normalized", 0.0, strict=False)
    _check_at_least(thickness, "thickness", 0.0, strict=False)
    _check_at_least(area, "area", 0.0, strict=True)
    total = widths_normalized.sum(axis=1)
    if np.any(total > 1.0 + FEASIBILITY_SLACK):
        cells = np.flatnonzero(total > 1.0 + FEASIBILITY_SLACK)[:5]
        raise ValueError(f"widths_normalized must sum to <= 1 per cell (3.2), got sums {total[cells]} at cells {cells}")
    order = np.argsort(-thickness, axis=1, kind="stable")
    y = np.take_along_axis(widths_normalized, order, axis=1)
    h = np.take_along_axis(thickness, order, axis=1)
    before = np.concatenate([np.zeros((len(y), 1)), np.cumsum(y, axis=1)[:, :-1]], axis=1)
    return area * np.sum((2.0 - 2.0 * before - y) * y * h, axis=1)


def critical_widths(block_tension: np.ndarray, block_bending: np.ndarray, thickness: np.ndarray, sigma0: float = 1.0) -> np.ndarray:
    """Block widths (3.17) that make every block's largest stress exactly ``sigma0``.

    Parameters
    ----------
    block_tension : (c, 3) float, N
        g^t = |f^t / l| of (3.15), >= 0.
    block_bending : (c, 3) float, N mm
        g^b = |f^b / l| of (3.15), >= 0.
    thickness : (c, 3) float, mm
        Block thicknesses h > 0.
    sigma0 : float, MPa (N/mm^2), default 1
        The stress bound.

    Returns
    -------
    (c, 3) float, mm
        ``w = (g^t / h + 6 g^b / h^2) / sigma0``, from sigma^t + h sigma^b =
        sigma0 with (3.15). (3.16) prints ``6 g^b / h^3``, a misprint: (3.17)
        and step 5 of §3.7.1 use this form.
    """
    tension = _cell_array(block_tension, "block_tension", 3)
    bending = _cell_array(block_bending, "block_bending", 3)
    thickness = _cell_array(thickness, "thickness", 3)
    _check_cell_count({"block_tension": tension, "block_bending": bending, "thickness": thickness})
    _check_at_least(tension, "block_tension", 0.0, strict=False)
    _check_at_least(bending, "block_bending", 0.0, strict=False)
    _check_at_least(thickness, "thickness", 0.0, strict=True)
    sigma0 = _positive_number(sigma0, "sigma0")
    inverse = 1.0 / thickness
    return (tension * inverse + 6.0 * bending * inverse**2) / sigma0


def solve_local_step(
    block_tension: np.ndarray,
    block_bending: np.ndarray,
    heights: np.ndarray,
    area: np.ndarray,
    max_thickness: float,
    min_thickness: float = 0.0,
    sigma0: float = 1.0,
    candidates: int = 8,
) -> LocalStep:
    """Lightest critically stressed blocks of every cell: the local problem (3.16).

    Enumerates the candidates of Proposition 1, extended to a minimum
    thickness (see the module docstring), and keeps the lightest feasible.

    Parameters
    ----------
    block_tension : (c, 3) float, N
        Tensile block forces g^t >= 0 of (3.15), one per cell side.
    block_bending : (c, 3) float, N mm
        Bending block forces g^b >= 0 of (3.15).
    heights : (c, 3) float, mm
        Cell heights a_i > 0 on the sides l_i.
    area : (c,) float, mm^2
        Cell areas A = a_i l_i / 2 > 0.
    max_thickness : float, mm
        h_max > 0.
    min_thickness : float, mm, default 0
        h_min, 0 <= h_min <= h_max; 0 leaves the thickness unbounded below.
    sigma0 : float, MPa (N/mm^2), default 1
        The stress bound; the forces are divided by it.
    candidates : int, default 8
        K, the number of lightest distinct candidates kept per cell.

    Returns
    -------
    LocalStep
        Thicknesses, widths, volumes, feasibility and the K best candidates.
        Blocks with g^t = g^b = 0 get width 0 and thickness ``min_thickness``
        (``max_thickness`` when that is 0).

    Raises
    ------
    ValueError
        For wrong shapes or cell counts, non-finite values, negative forces,
        nonpositive heights or areas, thickness bounds outside
        0 <= h_min <= h_max, sigma0 <= 0 or candidates < 1.
    """
    tension = _cell_array(block_tension, "block_tension", 3)
    bending = _cell_array(block_bending, "block_bending", 3)
    heights = _cell_array(heights, "heights", 3)
    area = _cell_array(area, "area", None)
    _check_cell_count({"block_tension": tension, "block_bending": bending, "heights": heights, "area": area})
    _check_at_least(tension, "block_tension", 0.0, strict=False)
    _check_at_least(bending, "block_bending", 0.0, strict=False)
    _check_at_least(heights, "heights", 0.0, strict=True)
    _check_at_least(area, "area", 0.0, strict=True)
    max_thickness = _positive_number(max_thickness, "max_thickness")
    min_thickness = _positive_number(min_thickness, "min_thickness", allow_zero=True)
    if min_thickness > max_thickness:
        raise ValueError(f"min_thickness must be <= max_thickness = {max_thickness!r}, got {min_thickness!r}")
    sigma0 = _positive_number(sigma0, "sigma0")
    if isinstance(candidates, bool) or not isinstance(candidates, (int, np.integer)) or candidates < 1:
        raise ValueError(f"candidates must be an integer >= 1, got {candidates!r}")

    alpha = np.ascontiguousarray(tension / (sigma0 * heights))
    beta = np.ascontiguousarray(6.0 * bending / (sigma0 * heights))
    low = 1.0 / max_thickness
    high = 1.0 / min_thickness if min_thickness > 0 else np.inf
    z, unit_volume, count, overfill = _solve_cells(alpha, beta, low, high, int(candidates))

    normalized = z * (alpha[:, None, :] + beta[:, None, :] * z)
    feasible = overfill <= 1.0 + FEASIBILITY_SLACK
    # The repair of an overfilled cell: filled at h_max, every block overstressed alike.
    normalized[~feasible] /= overfill[~feasible, None, None]
    candidate_thickness = 1.0 / z
    candidate_width = normalized * heights[:, None, :]
    candidate_volume = unit_volume * area[:, None]
    return LocalStep(
        thickness=candidate_thickness[:, 0].copy(),
        width=candidate_width[:, 0].copy(),
        volume=candidate_volume[:, 0].copy(),
        feasible=feasible,
        overload=np.where(feasible, 1.0, overfill),
        candidate_thickness=candidate_thickness,
        candidate_width=candidate_width,
        candidate_volume=candidate_volume,
        candidate_count=count,
    )
