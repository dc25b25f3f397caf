import pytest
import torch


@pytest.fixture(autouse=True)
def _one_thread():
    """Another process shares the cores; oversubscription is many times slower."""
    torch.set_num_threads(1)
    yield
