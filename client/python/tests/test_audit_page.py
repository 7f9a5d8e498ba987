"""The audit page in a real headless Chromium against a real loopmapd with a
simulated map: log in, see every closure drawn, slide over versions, open a
revoked closure and see its image pair, run a dry run and read its numbers,
roll back as operator and check through gRPC and SQLite that it is revoked in
the operator's name; approve a pending closure after its dry run. Screenshots
go to $LOOPMAP_SCREENSHOT_DIR."""
import math
import os
import sqlite3

import pytest

from devtools import Browser
from loopmap import MapClient
from loopmap.v1 import map_service_pb2 as pb

SHOTS = os.environ.get("LOOPMAP_SCREENSHOT_DIR", "screenshots")


@pytest.fixture
def browser():
    running = Browser()
    yield running
    running.close()


def test_an_operator_audits_and_rolls_back_a_closure_in_the_page(http_server, simulated_log,
                                                                   browser):
    admin = MapClient(http_server.address, token_file=http_server.admin_token_file)
    admin.create_map("lab")
    _, robot = admin.create_token("robot-1", "robot", map_name="lab")
    _, ana = admin.create_token("ana", "operator")
    MapClient(http_server.address, token=robot).stream_log(simulated_log, "lab")
    closures = admin.closures("lab")
    accepted = [c.id for c in closures if c.state == pb.CLOSURE_STATE_ACCEPTED]
    assert len(accepted) >= 2
    # One revoked closure to look at (the run's validator may have made some).
    revoked = [c.id for c in closures if c.state == pb.CLOSURE_STATE_REVOKED]
    if not revoked:
        admin.rollback("lab", accepted[0], reason="set-up")
        revoked = [accepted[0]]
    closures = admin.closures("lab")
    target = [c.id for c in closures if c.state == pb.CLOSURE_STATE_ACCEPTED][-1]
    page = f"http://{http_server.http}/"

    # Not logged in: the login form, then the maps.
    browser.navigate(page)
    browser.wait_for("document.getElementById('token') !== null")
    browser.evaluate(f"document.getElementById('token').value = {ana!r};"
                     "document.getElementById('login').submit(); true")
    browser.wait_for("document.querySelector('#maps tr.row[data-map=\"lab\"]') !== null")

    # The map: every closure drawn, coloured by state.
    browser.evaluate("location.hash = '#/map/lab'; true")
    browser.wait_for(f"window.loopmapView.drawnClosures === {len(closures)}")
    assert browser.evaluate("document.querySelectorAll('#graph line.closure').length") == len(closures)
    drawn_revoked = browser.evaluate(
        "document.querySelectorAll('#graph line.closure.state-revoked').length")
    assert drawn_revoked == sum(c.state == pb.CLOSURE_STATE_REVOKED for c in closures)
    assert browser.evaluate("document.querySelectorAll('#graph line.odometry').length") > 10
    assert browser.evaluate("document.querySelectorAll('#closures tr.row').length") == len(closures)
    # The robot filter: the simulated robot's closures are all of them.
    robots = browser.evaluate(
        "[...document.querySelectorAll('#filter-robot option')].map(o => o.value)")
    assert robots == ["", "robot"], robots
    browser.evaluate("{ const r = document.getElementById('filter-robot'); r.value = 'robot';"
                     "r.dispatchEvent(new Event('input')); } true")
    assert browser.evaluate("document.querySelectorAll('#closures tr.row').length") == len(closures)
    browser.evaluate("{ const r = document.getElementById('filter-robot'); r.value = '';"
                     "r.dispatchEvent(new Event('input')); } true")
    browser.screenshot(os.path.join(SHOTS, "audit_map.png"))
    # The slider: at version 1 no closure exists yet.
    browser.evaluate("const s = document.getElementById('version'); s.value = 1;"
                     "s.dispatchEvent(new Event('input')); true")
    browser.wait_for("window.loopmapView.drawnClosures === 0")
    # The table's filter.
    browser.evaluate("const f = document.getElementById('filter-state'); f.value = 'revoked';"
                     "f.dispatchEvent(new Event('input')); true")
    assert browser.evaluate("document.querySelectorAll('#closures tr.row').length") == drawn_revoked

    # A revoked closure: both keyframes' images, decoded, and its audit.
    browser.evaluate(f"location.hash = '#/map/lab/closure/{revoked[0]}'; true")
    browser.wait_for("document.getElementById('closure-state') !== null")
    assert browser.evaluate("document.getElementById('closure-state').textContent") == "revoked"
    browser.wait_for("[...document.querySelectorAll('#pair img')].length === 2 && "
                     "[...document.querySelectorAll('#pair img')].every(i => i.naturalWidth > 0)")
    assert browser.evaluate("document.querySelectorAll('#audit tr').length") > 1
    # Its verified matches, drawn between the two images.
    browser.wait_for("document.getElementById('matches') !== null")
    inliers = int(browser.evaluate("document.getElementById('matches-inliers').textContent"))
    assert inliers > 0
    assert inliers == admin.closure("lab", revoked[0]).closure.inliers
    assert browser.evaluate("window.loopmapView.drawnMatches") == inliers
    browser.screenshot(os.path.join(SHOTS, "audit_closure.png"))

    # The dry run shows the server's numbers, and changes nothing.
    expected = admin.rollback("lab", target, dry_run=True)
    with sqlite3.connect(f"file:{http_server.db}?mode=ro", uri=True) as db:
        before = db.execute("SELECT COUNT(*) FROM closure_transitions").fetchone()[0]
    browser.evaluate(f"location.hash = '#/map/lab/closure/{target}'; true")
    browser.wait_for("document.getElementById('dry-run') !== null && "
                     "!document.getElementById('dry-run').disabled")
    browser.evaluate("document.getElementById('dry-run').click(); true")
    browser.wait_for("document.getElementById('dry-run-report') !== null")
    shown = browser.evaluate("document.getElementById('would-revoke').textContent")
    assert shown == ", ".join(str(i) for i in expected.revoked_closures)
    assert int(browser.evaluate("document.getElementById('nodes-moved').textContent")) == \
        expected.nodes_moved
    assert float(browser.evaluate("document.getElementById('max-correction').textContent")) == \
        pytest.approx(expected.max_correction_m, abs=0.0006)
    browser.screenshot(os.path.join(SHOTS, "audit_dry_run.png"))
    with sqlite3.connect(f"file:{http_server.db}?mode=ro", uri=True) as db:
        assert db.execute("SELECT COUNT(*) FROM closure_transitions").fetchone()[0] == before

    # The rollback, in the operator's name.
    browser.evaluate("document.getElementById('reason').value = 'wrong corridor';"
                     "document.getElementById('rollback').click(); true")
    browser.wait_for("document.getElementById('rollback-report') !== null")
    state = {c.id: c.state for c in admin.closures("lab")}
    assert state[target] == pb.CLOSURE_STATE_REVOKED
    # Reopened, its page lists the transition with the operator as actor.
    browser.evaluate(f"location.hash = '#/map/lab'; true")
    browser.wait_for("document.getElementById('graph') !== null")
    browser.evaluate(f"location.hash = '#/map/lab/closure/{target}'; true")
    browser.wait_for("document.getElementById('transitions') !== null")
    actors = browser.evaluate(
        "[...document.querySelectorAll('#transitions td.actor')].map(td => td.textContent)")
    assert actors[-1] == "operator:ana", actors
    with sqlite3.connect(f"file:{http_server.db}?mode=ro", uri=True) as db:
        actors = db.execute("SELECT actor, reason FROM closure_transitions WHERE closure_id = ? "
                            "AND to_state = 'revoked'", (target,)).fetchall()
    assert ("operator:ana", "wrong corridor") in [(a, r) for a, r in actors] or \
        any(a == "operator:ana" and "wrong corridor" in r for a, r in actors), actors


def proposal_drive():
    """Out along x and back; keyframe 5 stands where keyframe 1 stood and
    proposes that loop with a low score (0.1): the closure is pending."""
    for k in range(6):
        keyframe = pb.Keyframe(map="field", robot_id="r1", seq=k + 1, stamp=k)
        keyframe.odometry.x = k if k <= 3 else 6 - k
        keyframe.odometry.theta = 0.0 if k <= 3 else math.pi
        if k == 5:
            loop = keyframe.proposed_loops.add(matched_node=1, score=0.1, source="test")
            loop.relative_pose.theta = math.pi
            loop.covariance.extend([0.01, 0, 0, 0, 0.01, 0, 0, 0, 0.001])
        yield keyframe


def test_an_operator_approves_a_pending_closure_after_its_dry_run(http_server, browser):
    admin = MapClient(http_server.address, token_file=http_server.admin_token_file)
    admin.create_map("field")
    _, ana = admin.create_token("ana", "operator")
    acks = list(admin.stream(proposal_drive()))
    assert acks[-1].loop_outcome == pb.LOOP_OUTCOME_CLOSURE_PENDING
    pending = acks[-1].closure.closure_id
    expected = admin.approve("field", pending, dry_run=True)
    assert expected.released_robot == "r1"

    browser.navigate(f"http://{http_server.http}/")
    browser.wait_for("document.getElementById('token') !== null")
    browser.evaluate(f"document.getElementById('token').value = {ana!r};"
                     "document.getElementById('login').submit(); true")
    browser.wait_for("document.querySelector('#maps tr.row[data-map=\"field\"]') !== null")
    browser.evaluate(f"location.hash = '#/map/field/closure/{pending}'; true")
    browser.wait_for("document.getElementById('dry-run-approve') !== null")
    assert browser.evaluate("document.getElementById('approve').disabled") is True
    browser.evaluate("document.getElementById('dry-run-approve').click(); true")
    browser.wait_for("document.getElementById('approve-dry-run-report') !== null")
    report = browser.evaluate("document.getElementById('approve-dry-run-report').textContent")
    assert f"version {expected.version}" in report and "robot r1 stops validating" in report, report
    browser.screenshot(os.path.join(SHOTS, "audit_approve_dry_run.png"))
    assert {c.id: c.state for c in admin.closures("field")}[pending] == pb.CLOSURE_STATE_PENDING

    browser.evaluate("document.getElementById('reason').value = 'seen on camera';"
                     "document.getElementById('approve').click(); true")
    browser.wait_for("document.getElementById('approve-report') !== null")
    assert browser.evaluate("document.getElementById('closure-state').textContent") == "accepted"
    assert {c.id: c.state for c in admin.closures("field")}[pending] == pb.CLOSURE_STATE_ACCEPTED
    with sqlite3.connect(f"file:{http_server.db}?mode=ro", uri=True) as db:
        rows = db.execute("SELECT actor, reason FROM approvals WHERE closure_id = ?",
                          (pending,)).fetchall()
    assert rows == [("operator:ana", "seen on camera")], rows
