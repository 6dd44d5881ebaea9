"""Fixtures of every generator-side test (tests/data/...)."""
import numpy as np
import pytest
import torch
import trimesh

SPHERE_RADIUS = 0.04  # m, the sphere object of the refinement and seed-filter tests


@pytest.fixture(autouse=True, scope="package")
def _one_torch_thread():
    # The tests' batched kernels (IK, sphere checks, FK, refinement, the prior) are small: on a shared
    # 2-core CPU torch's intra-op pool spin-waits and runs them 5-15x slower than one thread does
    # (a module fixture that trained the toy prior with 2 threads at load 5 took 18 CPU-minutes).
    # Package scope, so module- and session-scoped fixtures below tests/data run under it too; the
    # caller's setting is restored after the last test of tests/data.
    before = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(before)


@pytest.fixture(scope="session")
def sphere_on_table():
    """A sphere of radius ``SPHERE_RADIUS`` resting on the table: (mesh, grid SDF, world-from-object rest pose).

    The SDF is built once per session; each test module makes its own ObjectGeometry sample count.
    """
    from synmandex_data.grasp.sdf import ObjectSDF

    mesh = trimesh.creation.icosphere(subdivisions=3, radius=SPHERE_RADIUS)
    sdf = ObjectSDF.from_mesh(mesh, resolution=24, tolerance=1.0, cache=False)
    rest = np.eye(4)
    rest[2, 3] = SPHERE_RADIUS  # lowest point at table height 0
    return mesh, sdf, rest
