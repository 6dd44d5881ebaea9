"""Fixtures of the execution-layer tests."""
import pytest
import torch


@pytest.fixture(autouse=True)
def _one_torch_thread():
    # torch's thread pool spin-waits on this small shared CPU: small batched kernels (IK, sphere
    # checks, FK) run many times slower with 2 threads than with 1 (restore the caller's setting)
    before = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(before)
