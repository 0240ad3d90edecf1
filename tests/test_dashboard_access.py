"""Who may use a dashboard served beyond this machine (``app.dashboard.access``), without a network.

The request checks are fed what websockets hands ``process_request`` (a
path and the headers); the real handshake over a non-loopback address is
``tests/e2e/test_token_access.py``.  The replay box's limit and the upload
limit run through the real dashboard and viser's own message dispatch.
"""

from __future__ import annotations

import os

import pytest
from viser import _messages as msg
from websockets.datastructures import Headers

from app.dashboard import Dashboard
from app.dashboard._viser_guard import UploadBudget, dispatch_client_message
from app.dashboard.access import (DEFAULT_UPLOAD_LIMIT, AccessPolicy, access_policy, check_request,
                                  is_loopback_host, replay_path)
from app.runtime.loop import ControlLoop
from controller.errors import InvalidParameter, RefusedCommand
from tests.test_dashboard import enter

TOKEN = "a-test-token-of-32-characters-xx"


def test_loopback_addresses_are_told_from_every_other_host():
    for host in ("127.0.0.1", "127.1.2.3", "::1", "[::1]", "localhost", "LOCALHOST"):
        assert is_loopback_host(host), host
    for host in ("0.0.0.0", "", "::", "192.0.2.2", "10.0.0.1", "myhost.example", "*"):
        assert not is_loopback_host(host), host


def test_on_loopback_nothing_is_required_and_beyond_it_a_random_token_and_the_limits_are():
    assert access_policy("127.0.0.1") == AccessPolicy()
    a, b = access_policy("0.0.0.0"), access_policy("192.0.2.2")
    assert a.token and b.token and a.token != b.token and len(a.token) >= 32
    assert a.recordings_dir == os.path.abspath("recordings")
    assert a.upload_limit == DEFAULT_UPLOAD_LIMIT
    assert access_policy("0.0.0.0", token=TOKEN).token == TOKEN
    # A token given for loopback is required there too (honoured, not ignored).
    assert access_policy("127.0.0.1", token=TOKEN) == AccessPolicy(token=TOKEN)
    for bad in ("short", "with space in it and long enough", "x" * 257, "tøken-with-non-ascii-xx"):
        with pytest.raises(InvalidParameter, match="16 to 256 characters"):
            access_policy("0.0.0.0", token=bad)


def test_an_open_policy_lets_every_request_through():
    assert check_request(AccessPolicy(), "/", Headers()) is None
    assert check_request(AccessPolicy(), "/", Headers(Upgrade="websocket")) is None


def test_the_token_in_the_page_address_sets_its_cookie_and_redirects_without_it():
    policy = AccessPolicy(token=TOKEN)
    decision = check_request(policy, f"/?token={TOKEN}&darkMode", Headers())
    headers = dict(decision.headers)
    assert decision.status == 303
    assert headers["Location"] == "/?darkMode="
    assert headers["Set-Cookie"].startswith(f"{policy.cookie_name}={TOKEN};")
    assert "HttpOnly" in headers["Set-Cookie"] and "SameSite=Strict" in headers["Set-Cookie"]
    # The redirected page and its websocket carry the cookie.
    cookie = Headers(Cookie=f"other=1; {policy.cookie_name}={TOKEN}", Host="192.0.2.2:8080")
    assert check_request(policy, "/", cookie) is None
    cookie["Upgrade"] = "websocket"
    cookie["Origin"] = "http://192.0.2.2:8080"
    assert check_request(policy, "/", cookie) is None


def test_a_websocket_with_the_token_in_its_address_is_let_through():
    policy = AccessPolicy(token=TOKEN)
    assert check_request(policy, f"/?token={TOKEN}", Headers(Upgrade="websocket")) is None


def test_no_token_a_wrong_one_or_another_sites_page_is_refused_with_403():
    policy = AccessPolicy(token=TOKEN)
    ws = {"Upgrade": "websocket", "Host": "192.0.2.2:8080"}
    refused = [
        check_request(policy, "/", Headers()),
        check_request(policy, "/", Headers(**ws)),
        check_request(policy, f"/?token={TOKEN[:-1]}", Headers(**ws)),
        check_request(policy, f"/?token={TOKEN}&token=other", Headers(**ws)),
        check_request(policy, "/?token=t%C3%B8ken", Headers(**ws)),
        check_request(policy, "/", Headers(**ws, Cookie=f"{policy.cookie_name}=wrong")),
        check_request(policy, "/", Headers(**ws, Cookie=f"vdc_lab_000000000000={TOKEN}")),
        check_request(policy, "/", Headers(**ws, Cookie='bad"cookie')),
        check_request(policy, "/", Headers(**ws, Cookie=f"{policy.cookie_name}={TOKEN}",
                                           Origin="http://evil.example")),
    ]
    for decision in refused:
        assert decision is not None and decision.status == 403 and decision.headers == ()
    assert "no token" in refused[0].body and "?token=" in refused[0].body
    assert "wrong token" in refused[2].body
    assert "another site" in refused[-1].body


def test_beyond_loopback_the_replay_box_opens_only_files_under_the_recordings_folder(tmp_path):
    recordings = tmp_path / "recordings"
    (recordings / "day1").mkdir(parents=True)
    inside = recordings / "day1" / "run.npz"
    inside.write_bytes(b"")
    outside = tmp_path / "secret.npz"
    outside.write_bytes(b"")
    (recordings / "link.npz").symlink_to(outside)
    policy = AccessPolicy(token=TOKEN, recordings_dir=str(recordings))
    assert replay_path(policy, str(inside)) == str(inside)
    assert replay_path(policy, "day1/run.npz") == str(inside)  # relative: inside the folder
    for path in (str(outside), "../secret.npz", "day1/../../secret.npz", "link.npz", "/etc/passwd",
                 str(tmp_path / "recordings-other" / "x.npz")):
        with pytest.raises(RefusedCommand, match="outside the recordings folder"):
            replay_path(policy, path)
    assert replay_path(AccessPolicy(), str(outside)) == str(outside)  # loopback: any path


def test_an_upload_over_the_limit_or_beyond_what_it_declared_is_refused():
    budget = UploadBudget(1000)

    def start(uuid, size):
        return budget.refusal_reason(msg.FileTransferStartUpload(
            source_component_uuid="u", transfer_uuid=uuid, filename="x.npz", mime_type="*/*",
            part_count=2, size_bytes=size))

    def part(uuid, index, n):
        return budget.refusal_reason(msg.FileTransferPart(
            source_component_uuid="u", transfer_uuid=uuid, part_index=index, content=b"x" * n))

    assert "over the" in start("big", 1001)
    assert part("big", 0, 10) is not None  # never started
    assert start("ok", 1000) is None
    assert part("ok", 0, 600) is None
    assert "beyond what the upload declared" in part("ok", 1, 401)
    assert part("ok", 1, 400) is None
    assert part("ok", 2, 1) is not None  # complete: nothing more


def test_the_dashboard_refuses_a_replay_path_outside_the_folder_and_shows_why(tmp_path):
    loop = ControlLoop()
    loop.run_ticks(300)
    recordings = tmp_path / "recordings"
    recordings.mkdir()
    (recordings / "run.npz").write_bytes(loop.record(0.1))
    (tmp_path / "outside.npz").write_bytes(loop.record(0.1))
    # Bound to loopback for the test, with the policy of a server beyond it.
    dash = Dashboard(loop, port=0, meshes=False,
                     access=AccessPolicy(token=TOKEN, recordings_dir=str(recordings),
                                         upload_limit=1000))
    dash.start()
    try:
        assert dash.url.endswith(f"/?token={TOKEN}")
        field = dash.fields["replay_path"]
        assert field.handle.label == f"Log file (.npz) in {recordings}"
        enter(dash, "replay_path", str(tmp_path / "outside.npz"))
        dash.replayer._open_path(None)
        assert not dash.replayer.active
        assert "outside the recordings folder" in (dash.widgets.recent_error() or "")
        dash.update_plots()
        assert "outside the recordings folder" in dash.status.content
        enter(dash, "replay_path", "run.npz")
        dash.replayer._open_path(None)
        assert dash.replayer.active and dash.replayer.run.name == "run.npz"
        # The upload limit is applied to what a browser sends.
        before = dash.widgets.recent_error()
        dispatch_client_message(dash.server, 3, msg.FileTransferStartUpload(
            source_component_uuid="upload", transfer_uuid="t", filename="x.npz",
            mime_type="*/*", part_count=1, size_bytes=5000))
        assert dash.widgets.recent_error() != before and "over the" in dash.widgets.recent_error()
    finally:
        dash.stop()
