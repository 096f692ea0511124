"""Test-wide isolation of process-global numeric state."""
import pytest
import torch


@pytest.fixture(autouse=True)
def _reset_flush_denormal():
    """``sewnb.setup()`` turns flush-to-zero on for the whole process; turn it off after each
    test so later tests (hypothesis needs subnormal floats) see IEEE arithmetic."""
    yield
    torch.set_flush_denormal(False)


@pytest.fixture(scope="module")
def module_cache(tmp_path_factory):
    """One fresh ``SEWNB_CACHE`` per test module (e.g. body SDF grids are baked once, not per test)."""
    mp = pytest.MonkeyPatch()
    mp.setenv("SEWNB_CACHE", str(tmp_path_factory.mktemp("cache")))
    yield
    mp.undo()


@pytest.fixture
def bench_dsr():
    """``benchmarks/bench_dsr.py`` as a module (benchmarks/ is not a package)."""
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parents[1] / "benchmarks" / "bench_dsr.py"
    spec = importlib.util.spec_from_file_location("bench_dsr", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod
