"""The Python client against a real loopmapd: streaming a keyframe log,
reading the map back, roles and rollback, bad input, and the README's
example run as written."""
import os
import re
import sqlite3

import grpc
import pytest

from loopmap import MapClient, read_keyframe_log
from loopmap.v1 import map_service_pb2 as pb


def count_rows(db, sql):
    with sqlite3.connect(f"file:{db}?mode=ro", uri=True) as connection:
        return connection.execute(sql).fetchone()[0]


def test_a_streamed_log_is_acked_in_order_and_reads_back(server, simulated_log):
    with MapClient(server.address, token_file=server.admin_token_file) as admin:
        admin.create_map("lab")
        rows = list(read_keyframe_log(simulated_log, "lab"))
        acks = admin.stream_log(simulated_log, "lab")
        assert [ack.acked_seq for ack in acks] == [row.seq for row in rows]
        version, nodes, edges = admin.graph("lab")
        assert len(nodes) == len(rows)
        assert version == admin.list_maps()[0].head_version
        assert len(edges) >= len(rows) - 1
        closures = admin.closures("lab")
        assert any(c.state == pb.CLOSURE_STATE_ACCEPTED for c in closures)
        detail = admin.closure("lab", closures[0].id)
        assert detail.closure.id == closures[0].id
        assert max(v.version for v in admin.versions("lab")) == version
        # Acked means durable: every node is in the file.
        assert count_rows(server.db, "SELECT COUNT(DISTINCT seq) FROM nodes") == len(rows)


def test_only_an_operator_rolls_back_and_the_audit_names_it(server, simulated_log):
    with MapClient(server.address, token_file=server.admin_token_file) as admin:
        admin.create_map("lab")
        _, robot_secret = admin.create_token("robot-py", "robot", map_name="lab")
        _, operator_secret = admin.create_token("ana-py", "operator")
    robot = MapClient(server.address, token=robot_secret)
    robot.stream_log(simulated_log, "lab", robot_id="py")
    accepted = [c.id for c in robot.closures("lab") if c.state == pb.CLOSURE_STATE_ACCEPTED]
    assert accepted
    transitions = "SELECT COUNT(*) FROM closure_transitions"
    before = count_rows(server.db, transitions)
    with pytest.raises(grpc.RpcError) as denied:
        robot.rollback("lab", accepted[0], dry_run=True)
    assert denied.value.code() == grpc.StatusCode.PERMISSION_DENIED
    assert "needs role operator" in denied.value.details()
    with pytest.raises(grpc.RpcError) as other_map:
        robot.graph("elsewhere")
    assert other_map.value.code() == grpc.StatusCode.PERMISSION_DENIED
    assert count_rows(server.db, transitions) == before

    operator = MapClient(server.address, token=operator_secret)
    dry = operator.rollback("lab", accepted[0], dry_run=True)
    assert dry.dry_run and accepted[0] in dry.revoked_closures
    assert count_rows(server.db, transitions) == before
    done = operator.rollback("lab", accepted[0], reason="from python")
    assert list(done.revoked_closures) == list(dry.revoked_closures)
    state = {c.id: c.state for c in operator.closures("lab")}
    assert state[accepted[0]] == pb.CLOSURE_STATE_REVOKED
    assert count_rows(server.db, f"SELECT COUNT(*) FROM closure_transitions WHERE closure_id = "
                                 f"{accepted[0]} AND actor = 'operator:ana-py'") == 1


def test_no_token_is_unauthenticated_and_a_bad_keyframe_names_its_field(server, monkeypatch):
    monkeypatch.delenv("LOOPMAP_TOKEN", raising=False)
    with pytest.raises(grpc.RpcError) as anonymous:
        MapClient(server.address).list_maps()
    assert anonymous.value.code() == grpc.StatusCode.UNAUTHENTICATED
    monkeypatch.setenv("LOOPMAP_TOKEN", open(server.admin_token_file).read().strip())
    client = MapClient(server.address)  # The token from the environment.
    client.create_map("lab")
    bad = pb.Keyframe(map="lab", robot_id="r", seq=-1)
    with pytest.raises(grpc.RpcError) as refused:
        list(client.stream([bad]))
    assert refused.value.code() == grpc.StatusCode.INVALID_ARGUMENT
    assert "seq" in refused.value.details()
    assert count_rows(server.db, "SELECT COUNT(*) FROM nodes") == 0


def test_the_readme_example_runs_as_written(server, simulated_log, monkeypatch):
    readme = open(os.path.join(os.environ["LOOPMAP_SOURCE_DIR"], "README.md"),
                  encoding="utf-8").read()
    section = readme[readme.index("\n## Python"):]
    example = re.search(r"```python\n(.*?)```", section, re.S).group(1)
    assert len(example.strip().splitlines()) <= 12
    monkeypatch.setenv("LOOPMAP_SERVER", server.address)
    monkeypatch.setenv("LOOPMAP_TOKEN", open(server.admin_token_file).read().strip())
    monkeypatch.chdir(os.path.dirname(simulated_log))
    exec(compile(example, "README.md", "exec"), {})
    with MapClient(server.address, token_file=server.admin_token_file) as client:
        assert client.list_maps()[0].node_count == len(list(read_keyframe_log(simulated_log, "x")))
