"""Ellipsoids and arrows drawn for a model's units (app.studio.geometry)."""

from __future__ import annotations

import numpy as np
import pytest
import viser.transforms as vtf
from numpy.testing import assert_allclose

from app.studio.geometry import arrow_heads, cone_mesh, ellipsoid_mesh, unit_geometry
from ngpca import NGPCA

RNG = np.random.default_rng(7)
M, D, Q = 5, 6, 2


def hand_made_model(m: int = M, d: int = D, q: int = Q) -> NGPCA:
    """A 'fitted' sequence model with random units, set attribute by attribute."""
    model = NGPCA(n_units=m, n_components=q)
    model.centers_ = RNG.normal(size=(m, d))
    model.components_ = np.stack([np.linalg.qr(RNG.normal(size=(d, q)))[0] for _ in range(m)])
    model.eigenvalues_ = np.sort(RNG.uniform(0.5, 3.0, size=(m, q)), axis=1)[:, ::-1]
    model.sigma2_ = RNG.uniform(0.01, 0.2, size=m)
    model.n_features_in_ = d
    model.variance_floor_ = 1e-9
    return model


def marginal_covariance(model: NGPCA, j: int) -> np.ndarray:
    """The current-state block of unit j's covariance, written out from the definition."""
    W, lam, s2 = model.components_[j], model.eigenvalues_[j], model.sigma2_[j]
    C = W @ np.diag(lam) @ W.T + s2 * (np.eye(W.shape[0]) - W @ W.T)
    return C[:3, :3]


def test_semi_axes_are_the_marginal_standard_deviations():
    model = hand_made_model()
    geometry = unit_geometry(model, n_std=2.0)
    for j in range(M):
        expected = np.sqrt(np.linalg.eigh(marginal_covariance(model, j))[0]) * 2.0
        assert_allclose(np.sort(geometry.scales[j]), np.sort(expected), rtol=1e-10)


def test_rotated_scaled_axes_rebuild_the_marginal_covariance():
    model = hand_made_model()
    geometry = unit_geometry(model, n_std=1.0)
    for j in range(M):
        R = vtf.SO3(geometry.wxyzs[j]).as_matrix()
        assert_allclose(np.linalg.det(R), 1.0, atol=1e-10)
        rebuilt = R @ np.diag(geometry.scales[j] ** 2) @ R.T
        assert_allclose(rebuilt, marginal_covariance(model, j), atol=1e-10)


def test_axes_match_numpy_eigenvectors_up_to_sign():
    model = hand_made_model()
    geometry = unit_geometry(model, n_std=1.0)
    for j in range(M):
        values, vectors = np.linalg.eigh(marginal_covariance(model, j))
        R = vtf.SO3(geometry.wxyzs[j]).as_matrix()
        assert_allclose(geometry.scales[j] ** 2, values, rtol=1e-10)
        assert_allclose(np.abs(np.sum(R * vectors, axis=0)), 1.0, atol=1e-8)


def test_arrow_runs_from_current_state_to_next_point_of_the_centre():
    model = hand_made_model()
    geometry = unit_geometry(model)
    assert_allclose(geometry.centers, model.centers_[:, :3])
    assert_allclose(geometry.heads, model.centers_[:, 3:6])
    assert geometry.arrows.shape == (M, 2, 3)


def test_cone_heads_point_along_the_arrows_and_end_at_the_tip():
    geometry = unit_geometry(hand_made_model())
    positions, wxyzs, scales = arrow_heads(geometry, fraction=0.3)
    for j in range(M):
        direction = geometry.heads[j] - geometry.centers[j]
        R = vtf.SO3(wxyzs[j]).as_matrix()
        assert_allclose(R[:, 2], direction / np.linalg.norm(direction), atol=1e-10)
        assert_allclose(positions[j] + R[:, 2] * scales[j, 2], geometry.heads[j], atol=1e-10)


def test_arrow_straight_down_gets_a_half_turn():
    geometry = unit_geometry(hand_made_model())
    geometry.heads[0] = geometry.centers[0] - np.array([0.0, 0.0, 1.0])
    _, wxyzs, _ = arrow_heads(geometry)
    assert_allclose(vtf.SO3(wxyzs[0]).as_matrix()[:, 2], [0.0, 0.0, -1.0], atol=1e-10)


def test_a_model_of_2d_points_is_refused():
    with pytest.raises(ValueError, match="3-D"):
        unit_geometry(hand_made_model(d=4), point=2)
    with pytest.raises(ValueError, match="windows of 3-D points"):
        unit_geometry(hand_made_model(d=4))


def test_meshes_are_closed_unit_shapes():
    vertices, faces = ellipsoid_mesh()
    assert_allclose(np.linalg.norm(vertices, axis=1), 1.0, rtol=1e-5)
    assert faces.max() < len(vertices)
    vertices, faces = cone_mesh()
    assert vertices[:, 2].min() == 0.0 and vertices[:, 2].max() == 1.0
