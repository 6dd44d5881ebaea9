"""Fixtures of every generator-side test (tests/data/...)."""
import pytest
import torch


@pytest.fixture(autouse=True)
def _one_torch_thread():
    # The tests' batched kernels (IK, sphere checks, FK, refinement, the prior) are small: on a shared
    # 2-core CPU torch's intra-op pool spin-waits and runs them 5-15x slower than one thread does.
    # The caller's setting is restored afterwards.
    before = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(before)
