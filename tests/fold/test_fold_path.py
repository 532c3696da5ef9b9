"""The folding path M-bar -> M: exact end states, rigid faces, monotone folding, bad input."""
import numpy as np
import pytest

from kirigami_fab.errors import DesignError
from kirigami_fab.fold_path import FoldPath, kabsch, rotation_exp, rotation_log


def random_rotation(rng):
    q = rng.normal(size=4)
    q /= np.linalg.norm(q)
    w, x, y, z = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def hinge(theta, rng=None):
    """Two unit squares sharing the edge x = 1; the second folded up by theta about it."""
    flat = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [2, 0, 0], [2, 1, 0]], float)
    faces = np.array([[0, 1, 2, 3], [1, 4, 5, 2]])
    folded = flat.copy()
    folded[4] = [1 + np.cos(theta), 0, np.sin(theta)]
    folded[5] = [1 + np.cos(theta), 1, np.sin(theta)]
    if rng is not None:
        folded = folded @ random_rotation(rng).T + rng.normal(size=3) * 10
    return flat, folded, faces


def grid(n=3):
    i, j = np.meshgrid(np.arange(n + 1), np.arange(n + 1), indexing="xy")
    flat = np.column_stack([i.ravel(), j.ravel(), np.zeros(i.size)]).astype(float) * 10
    k = (np.arange(n)[None, :] + (n + 1) * np.arange(n)[:, None]).ravel()
    faces = np.column_stack([k, k + 1, k + n + 2, k + n + 1])
    return flat, faces


def dihedral(points):
    """Angle between the normals of the two faces of the hinge (0 when flat)."""
    def normal(p):
        n = np.cross(p[2] - p[0], p[3] - p[1])
        return n / np.linalg.norm(n)
    return np.arccos(np.clip(normal(points[0]) @ normal(points[1]), -1, 1))


def test_kabsch_recovers_a_rigid_motion():
    rng = np.random.default_rng(1)
    src = rng.normal(size=(7, 3))
    rot = random_rotation(rng)
    dst = src @ rot.T + [1, 2, 3]
    r, c0, c1 = kabsch(src, dst)
    np.testing.assert_allclose(r, rot, atol=1e-12)
    np.testing.assert_allclose((src - c0) @ r.T + c1, dst, atol=1e-12)
    assert np.linalg.det(r) == pytest.approx(1.0)


def test_kabsch_of_a_reflection_is_still_a_rotation():
    src = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], float)
    r, _, _ = kabsch(src, src * [1, 1, -1])
    assert np.linalg.det(r) == pytest.approx(1.0)


def test_rotation_exp_inverts_log():
    rng = np.random.default_rng(2)
    rots = np.stack([random_rotation(rng) for _ in range(20)])
    np.testing.assert_allclose(rotation_exp(rotation_log(rots)), rots, atol=1e-12)
    np.testing.assert_allclose(rotation_exp(np.zeros((2, 3))), np.stack([np.eye(3)] * 2))


@pytest.mark.parametrize("t", [0.0, 1.0])
def test_end_states_are_exact(t):
    flat, folded, faces = hinge(1.9, np.random.default_rng(3))
    path = FoldPath(flat, folded, faces)
    expect = flat if t == 0 else folded
    np.testing.assert_allclose(path.face_points(t), expect[faces], atol=1e-12)
    np.testing.assert_allclose(path.vertices(t), expect, atol=1e-12)
    assert path.fit_residual.max() < 1e-12


def test_faces_stay_rigid_all_along():
    flat, folded, faces = hinge(2.5, np.random.default_rng(4))
    path = FoldPath(flat, folded, faces)
    ref = flat[faces]
    d_ref = np.linalg.norm(ref[:, :, None] - ref[:, None, :], axis=-1)
    for t in np.linspace(0, 1, 11):
        p = path.face_points(t)
        np.testing.assert_allclose(np.linalg.norm(p[:, :, None] - p[:, None, :], axis=-1), d_ref, atol=1e-12)


def test_hinge_angle_grows_linearly_with_t():
    theta = 2.0
    flat, folded, faces = hinge(theta, np.random.default_rng(5))
    path = FoldPath(flat, folded, faces)
    for t in np.linspace(0, 1, 9):
        assert dihedral(path.face_points(t)) == pytest.approx(t * theta, abs=1e-9)


def test_the_hinge_edge_stays_shared_on_a_single_fold():
    # two faces folding about their common edge, whole sheet moved: faces never part
    flat, folded, faces = hinge(1.2, np.random.default_rng(6))
    path = FoldPath(flat, folded, faces)
    for t in np.linspace(0, 1, 7):
        p = path.face_points(t)
        np.testing.assert_allclose(p[0, 1], p[1, 0], atol=1e-9)
        np.testing.assert_allclose(p[0, 2], p[1, 3], atol=1e-9)


def test_a_rigid_motion_of_the_whole_sheet_keeps_it_whole():
    rng = np.random.default_rng(7)
    flat, faces = grid(3)
    rot = random_rotation(rng)
    folded = flat @ rot.T + [5, -3, 40]
    path = FoldPath(flat[:, :2], folded, faces)   # 2D flat input gets z = 0
    d_ref = np.linalg.norm(flat[:, None] - flat[None], axis=-1)
    for t in (0.25, 0.5, 0.75):
        v = path.vertices(t)
        np.testing.assert_allclose(np.linalg.norm(v[:, None] - v[None], axis=-1), d_ref, atol=1e-9)
        np.testing.assert_allclose(path.face_points(t), v[faces], atol=1e-9)


def test_connected_sheet_shares_vertices_and_stays_near_isometric():
    flat, folded, faces = hinge(1.5, np.random.default_rng(8))
    path = FoldPath(flat, folded, faces)
    lengths = lambda v: np.linalg.norm(v[faces] - v[np.roll(faces, -1, axis=1)], axis=-1)
    for t in np.linspace(0, 1, 5):
        np.testing.assert_allclose(lengths(path.vertices(t)), lengths(flat), rtol=1e-9)


def test_a_face_with_a_collapsed_corner_is_handled():
    flat = np.array([[0, 0, 0], [1, 0, 0], [0.5, 1, 0]], float)
    faces = np.array([[0, 1, 2, 2]])
    folded = flat @ random_rotation(np.random.default_rng(9)).T
    path = FoldPath(flat, folded, faces)
    np.testing.assert_allclose(path.vertices(1.0), folded, atol=1e-12)
    assert path.fit_residual[0] < 1e-12


@pytest.mark.parametrize("t", [-0.1, 1.01, float("nan")])
def test_t_outside_the_range_is_refused(t):
    flat, folded, faces = hinge(1.0)
    with pytest.raises(DesignError, match="outside 0..1"):
        FoldPath(flat, folded, faces).face_points(t)


@pytest.mark.parametrize("change, message", [
    (lambda f, m, x: (f[:, :1], m, x), "flat positions"),
    (lambda f, m, x: (f, m[:-1], x), "folded positions have shape"),
    (lambda f, m, x: (f, m, x[:, :3]), "faces must have shape"),
    (lambda f, m, x: (f, m, x + 10), "face indices"),
    (lambda f, m, x: (f, m, x.astype(float)), "face indices"),
    (lambda f, m, x: (f, m * np.nan, x), "finite"),
])
def test_bad_input_is_refused(change, message):
    flat, folded, faces = hinge(1.0)
    with pytest.raises(DesignError, match=message):
        FoldPath(*change(flat, folded, faces))


def test_a_rigidly_foldable_sheet_with_loops_never_parts():
    # 3 x 2 faces folded along the two vertical lines x = 10, x = 20 (a zig-zag): the face
    # graph has loops, and every fold stays joined all along the path
    flat, faces = grid(3)
    flat = flat[flat[:, 1] <= 20]
    faces = faces[:6]
    folded = flat.copy()
    a1, a2 = 1.1, -0.8
    x = flat[:, 0]
    folded[x >= 10, 0] = 10 + (x[x >= 10] - 10) * np.cos(a1)
    folded[x >= 10, 2] = (x[x >= 10] - 10) * np.sin(a1)
    far = x >= 20
    hinge_pt = np.array([10 + 10 * np.cos(a1), 10 * np.sin(a1)])
    folded[far, 0] = hinge_pt[0] + (x[far] - 20) * np.cos(a1 + a2)
    folded[far, 2] = hinge_pt[1] + (x[far] - 20) * np.sin(a1 + a2)
    path = FoldPath(flat, folded, faces)
    for t in np.linspace(0, 1, 6):
        p = path.face_points(t)
        copies = np.zeros((len(flat), 3))
        np.add.at(copies, faces.ravel(), p.reshape(-1, 3))
        mean = copies / np.bincount(faces.ravel())[:, None]
        np.testing.assert_allclose(p, mean[faces], atol=1e-9)   # all copies of a vertex agree
        np.testing.assert_allclose(path.vertices(t), mean, atol=1e-9)


@pytest.mark.parametrize("kind", ["B", "CB"])
def test_box_kirigami_on_a_flat_grid_folds_without_parting(kind):
    from kirigami_fab.fold_path import fold_path
    from kirigami_fab.testing import flat_box_kirigami

    result = flat_box_kirigami(3, 4, kind)
    path = fold_path(result)
    f = result.faces
    lengths = lambda v: np.linalg.norm(v[f] - v[np.roll(f, -1, axis=1)], axis=-1)
    np.testing.assert_allclose(path.vertices(0.0), result.Mbar3, atol=1e-12)
    np.testing.assert_allclose(path.vertices(1.0), result.M, atol=1e-12)
    for t in (0.3, 0.7):
        v = path.vertices(t)
        np.testing.assert_allclose(path.face_points(t), v[f], atol=1e-9)
        np.testing.assert_allclose(lengths(v), lengths(result.Mbar3), atol=1e-9)
    # the boxes rise monotonically out of the sheet: every box top goes up along the path
    tops = np.flatnonzero(result.topology.face_kind == 0)
    heights = [path.vertices(t)[f[tops]].mean(axis=1) @ [0, 0, 1] for t in (0.0, 0.5, 1.0)]
    assert (np.diff(np.stack(heights), axis=0) > 0).all()
