"""The store: jobs and saved scenarios survive a reopen; interrupted jobs come back failed."""

from __future__ import annotations

import pytest
from sqlalchemy import update

from app.store import SchemaVersion, Store, StoreError


@pytest.fixture
def url(tmp_path):
    return f"sqlite:///{tmp_path / 'store.sqlite3'}"


def test_job_items_page_in_order_and_survive_a_reopen(url):
    store = Store(url)
    job = store.create_job("sweep", total=5, request={"params": []})
    store.set_status(job["id"], "running")
    store.add_items(job["id"], {3: {"x": 3}, 0: {"x": 0}})
    store.add_items(job["id"], {1: {"x": 1}, 2: {"x": 2}, 4: {"x": 4}})
    store.finish_job(job["id"], "done", summary={"n": 5})
    store.close()

    again = Store(url)
    got = again.get_job(job["id"])
    assert (got["status"], got["done"], got["total"], got["summary"]) == ("done", 5, 5, {"n": 5})
    assert [i["data"]["x"] for i in again.job_items(job["id"])] == [0, 1, 2, 3, 4]
    assert [i["index"] for i in again.job_items(job["id"], offset=1, limit=2)] == [1, 2]
    assert again.get_job("nope") is None


def test_running_jobs_are_failed_on_reopen_and_finished_ones_kept(url):
    store = Store(url)
    running = store.create_job("sweep", 2, {})
    store.set_status(running["id"], "running")
    queued = store.create_job("sweep", 2, {})
    done = store.create_job("sweep", 2, {})
    store.finish_job(done["id"], "done")
    store.close()

    again = Store(url)
    for j in (running, queued):
        got = again.get_job(j["id"])
        assert got["status"] == "failed" and "server stopped" in got["error"]
    assert again.get_job(done["id"])["status"] == "done"
    assert [j["id"] for j in again.list_jobs()] == [done["id"], queued["id"], running["id"]]


def test_saved_scenarios_crud(url):
    store = Store(url)
    a = store.save_scenario("a", "", {"body": {"M4": 7.0}})
    b = store.save_scenario("b", "note", {})
    assert [r["id"] for r in store.list_scenarios()] == [b["id"], a["id"]]
    assert store.get_scenario(a["id"])["scenario"] == {"body": {"M4": 7.0}}
    assert store.update_scenario(a["id"], name="a2")["name"] == "a2"
    assert store.update_scenario("missing", name="x") is None
    with pytest.raises(ValueError, match="unknown fields"):
        store.update_scenario(a["id"], colour="red")
    assert store.delete_scenario(a["id"]) and not store.delete_scenario(a["id"])
    store.close()
    assert [r["name"] for r in Store(url).list_scenarios()] == ["b"]


def test_another_schema_version_is_refused(url):
    store = Store(url)
    with store.session() as s:
        s.execute(update(SchemaVersion).values(version=999))
    store.close()
    with pytest.raises(StoreError, match="schema version"):
        Store(url)
