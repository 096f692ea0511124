"""Test-wide isolation of process-global numeric state."""
import pytest
import torch

from sewnb import config


@pytest.fixture(autouse=True)
def _reset_flush_denormal():
    """``sewnb.setup()`` turns flush-to-zero on for the whole process; turn it off after each
    test so later tests (hypothesis needs subnormal floats) see IEEE arithmetic."""
    yield
    torch.set_flush_denormal(False)
    config._FLUSH_DENORMAL["on"] = False
