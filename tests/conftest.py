import pytest


def pytest_addoption(parser):
    parser.addoption("--slow", action="store_true", default=False, help="run the exhaustive sweeps")


def pytest_collection_modifyitems(config, items):
    if config.getoption("--slow"):
        return
    skip = pytest.mark.skip(reason="exhaustive sweep: run with --slow")
    for item in items:
        if "slow" in item.keywords:
            item.add_marker(skip)


@pytest.fixture(autouse=True)
def _dsmc_cache_copy(tmp_path_factory, monkeypatch):
    """No test writes into the committed dsmc-cache/: each test sees a fresh copy of it as its cache
    (tests that read the committed results in place set IMM_NS_CACHE themselves)."""
    import shutil
    from pathlib import Path
    src = Path(__file__).parents[1] / "dsmc-cache"
    dst = tmp_path_factory.mktemp("dsmc-cache")
    for f in src.glob("*.json"):
        shutil.copy2(f, dst / f.name)
    monkeypatch.setenv("IMM_NS_CACHE", str(dst))
