"""Shared fixtures: small configs of the thesis scene, the app in-process with a client, a
worker draining the queue; the install replay started early."""

import install_replay
import pytest
from fastapi.testclient import TestClient

from snoflo.service.api.main import create_app
from snoflo.service.registry import Registry
from snoflo.service.settings import Settings
from snoflo.service.worker import Worker
from snoflo.solver import RunConfig


def pytest_collection_modifyitems(session, config, items):
    """The replay's test last, so that the replay has the whole session to run beside."""
    items.sort(key=lambda item: item.nodeid.endswith(install_replay.TEST_ID))


def pytest_collection_finish(session):
    """Start the replay of the image's install (ten minutes of one core) beside the other
    tests, if its test is selected."""
    if any(item.nodeid.endswith(install_replay.TEST_ID) for item in session.items):
        install_replay.start()


def pytest_sessionfinish(session):
    install_replay.stop()


def thesis(**sections) -> RunConfig:
    """The thesis scene with some sections overridden, e.g. thesis(drive={...})."""
    return RunConfig.model_validate(sections)


@pytest.fixture
def short_thesis():
    """40 kPa (dense, many multi-contacts), 20 ms in two intervals."""
    return thesis(drive={"overburden": 40000}, run={"duration": 0.02, "interval": 0.01})


@pytest.fixture
def settings(tmp_path):
    """The service's settings over a fresh data directory, heartbeats fast (a module with
    other limits defines its own)."""
    return Settings(data_dir=tmp_path, max_queued=20, heartbeat_seconds=0.05)


@pytest.fixture
def client(settings):
    """The app of `settings` in-process, addressed as localhost."""
    with TestClient(create_app(settings), base_url="http://localhost") as c:
        yield c


def drain(settings) -> None:
    """Run every queued run to its end in this process."""
    Worker(Registry(settings.data_dir), settings).run(burst=True)
