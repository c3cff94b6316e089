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
def _dsmc_cache(tmp_path_factory, monkeypatch):
    """No test writes into the user's cache or the shipped results: each test gets an empty writable
    cache (the results shipped in imm_ns/data/dsmc are still found, read-only)."""
    monkeypatch.setenv("IMM_NS_CACHE", str(tmp_path_factory.mktemp("dsmc-cache")))
