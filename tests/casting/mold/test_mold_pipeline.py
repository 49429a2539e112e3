"""make_mold: the stages it runs, its progress bar, and its refusals."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from kernel.casting.analysis.castability import CastState
from kernel.casting.mold import pipeline
from kernel.casting.mold.demolding import RemovalProof
from kernel.casting.mold.pipeline import PROGRESS_TOTAL, DemoldingError, check_clear, make_mold
from kernel.casting.mold.settings import MoldBox
from kernel.core.errors import GeometryError

UP, DOWN = np.array([0.0, 0.0, 1.0]), np.array([0.0, 0.0, -1.0])
PLAIN = MoldBox(keys=0, slits=0, vents=0)


@pytest.fixture(scope="module")
def cube():
    mesh = trimesh.creation.box(extents=(20.0, 20.0, 20.0))
    return mesh.vertices, mesh.faces


def test_a_given_state_is_molded_as_it_is_without_a_search(cube, monkeypatch):
    monkeypatch.setattr(pipeline, "best_state", lambda *arguments, **options: pytest.fail("searched"))
    state = CastState(*cube, UP, 0.0, UP, DOWN)
    reports = []
    result = make_mold(None, None, PLAIN, state=state, progress=lambda *report: reports.append(report))
    assert result.search is None and result.snapped == 0
    assert np.array_equal(result.mold.state.plane_normal, UP)
    assert all(trace.clear for trace in result.traces.values())
    assert all(total == PROGRESS_TOTAL for _, total, _ in reports)
    proof = next(done for done, _, message in reports if message == "demolding proof")
    assert proof == round(PROGRESS_TOTAL * sum(pipeline.GIVEN_SHARES[:2]))  # no share for the search
    assert reports[-1] == (PROGRESS_TOTAL, PROGRESS_TOTAL, "done")


def test_a_given_plane_snaps_and_searches_the_directions_only(cube):
    vertices, faces = cube
    result = make_mold(vertices, faces, PLAIN, plane=(0.0, 0.0, 1.0, 10.0 - 1e-13))
    assert result.snapped == int((vertices[:, 2] > 0).sum())  # the top face, within rounding of the plane
    assert result.search is not None and result.search.energy == pytest.approx(0.0, abs=1e-12)
    assert result.mold.state.plane_offset == pytest.approx(10.0, abs=1e-12)


def test_state_and_plane_together_are_refused_first(cube):
    state = CastState(*cube, UP, 0.0, UP, DOWN)
    with pytest.raises(ValueError, match="state and plane both given"):
        make_mold(None, None, state=state, plane=(0.0, 0.0, 1.0, 0.0))


def test_a_locked_path_is_an_error_naming_it_and_its_interference():
    clear = RemovalProof(UP, 10.0, 0.0, 0.0)
    locked = RemovalProof(DOWN, 10.0, 2.5, 0.5)
    check_clear({"half_1_off_casting": clear})
    traces = {"half_1_off_casting": clear, "half_2_off_casting": locked}
    with pytest.raises(DemoldingError, match=r"demolding proof failed \(half_2_off_casting: up to 3 mm\^3 of interference\); no mold written") as raised:
        check_clear(traces)
    assert isinstance(raised.value, GeometryError) and raised.value.traces is traces
