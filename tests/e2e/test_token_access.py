"""Beyond loopback the dashboard needs its token, over a real network address of this machine.

The real ``Dashboard`` and ``ControlLoop`` serve on a non-loopback IPv4
address of this machine (read from the kernel with ``SIOCGIFADDR``), with
the policy ``vdc-lab serve --host <that address>`` builds.  A raw websocket
client (``websockets``) without the token, or with a wrong one, is refused in
the opening handshake (HTTP 403: no websocket exists, so no message can
come); with the token in its address it receives the scene.  A real Chromium
opening the URL the dashboard prints connects and shows the sliders, and the
replay box refuses a path outside the recordings folder where the page can see it.
The test saves the two pages in its own temporary folder; run as a script, it
saves them as the docs' screenshots, so that a test run never rewrites a
tracked file: the refusal without the token (``static/dashboard_token_refused.png``)
and the page opened from the printed URL after the replay box refused
``/etc/passwd`` (``static/dashboard_token.png``)::

    uv run python tests/e2e/test_token_access.py
"""

from __future__ import annotations

import contextlib
import fcntl
import os
import socket
import struct
import sys
import tempfile
import urllib.error
import urllib.request

import pytest

viser = pytest.importorskip("viser")
from websockets.exceptions import InvalidStatus  # noqa: E402
from websockets.sync.client import connect  # noqa: E402

from tests.e2e.test_browser import (  # noqa: E402
    CHROMIUM_ARGS, ROOT, SLIDER_LABELS, TEST_SCALE, TEST_VIEWPORT, chromium_path,
    dismiss_notifications, open_dashboard, slider_number_input, wait_until)
from pathlib import Path  # noqa: E402
from tests.e2e.test_hostile_input import RawClient  # noqa: E402

SIOCGIFADDR = 0x8915
#: The docs' screenshots (docs/dashboard.md, "A token beyond loopback").
REFUSED_SCREENSHOT = os.path.join(ROOT, "static", "dashboard_token_refused.png")
SCREENSHOT = os.path.join(ROOT, "static", "dashboard_token.png")


def non_loopback_ipv4() -> str | None:
    """An IPv4 address of one of this machine's interfaces other than loopback."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        for _, name in socket.if_nameindex():
            try:
                request = struct.pack("256s", name[:15].encode())
                packed = fcntl.ioctl(s.fileno(), SIOCGIFADDR, request)
            except OSError:
                continue  # no IPv4 address on it
            address = socket.inet_ntoa(packed[20:24])
            if not address.startswith("127."):
                return address
    return None


@contextlib.contextmanager
def serving(address: str, recordings: str):
    """(loop, dashboard): served on ``address`` with ``vdc-lab serve --host``'s policy."""
    from app.dashboard import Dashboard
    from app.dashboard.access import access_policy
    from app.runtime.loop import ControlLoop

    loop = ControlLoop()
    loop.start()
    dash = Dashboard(loop, host=address, port=0,
                     access=access_policy(address, recordings=recordings))
    dash.start()
    try:
        yield loop, dash
    finally:
        dash.stop()
        loop.stop()


@pytest.fixture(scope="module")
def served(tmp_path_factory):
    """(loop, dashboard, address, recordings folder): served on a non-loopback address."""
    address = non_loopback_ipv4()
    if address is None:
        pytest.skip("this machine has no non-loopback IPv4 address")
    recordings = tmp_path_factory.mktemp("recordings")
    with serving(address, str(recordings)) as (loop, dash):
        yield loop, dash, address, recordings


def ws_url(dash, address: str, query: str = "") -> str:
    return f"ws://{address}:{dash.server.get_port()}/{query}"


def handshake_status(url: str) -> int:
    """The HTTP status a websocket handshake to ``url`` is refused with (fails if accepted)."""
    with pytest.raises(InvalidStatus) as refused:
        connect(url, subprotocols=[f"viser-v{viser.__version__}"], open_timeout=60)
    return refused.value.response.status_code


def test_the_printed_url_carries_a_random_token_for_the_non_loopback_address(served):
    _, dash, address, _ = served
    token = dash.access.token
    assert token and len(token) >= 32
    assert dash.url == f"http://{address}:{dash.server.get_port()}/?token={token}"


def test_without_the_token_a_websocket_is_refused_in_the_handshake_before_any_message(served):
    _, dash, address, _ = served
    assert handshake_status(ws_url(dash, address)) == 403
    assert handshake_status(ws_url(dash, address, "?token=" + "x" * 32)) == 403
    assert handshake_status(ws_url(dash, address, f"?token={dash.access.token}x")) == 403
    # A cookie with a wrong token is no better.
    with pytest.raises(InvalidStatus) as refused:
        connect(ws_url(dash, address), subprotocols=[f"viser-v{viser.__version__}"],
                additional_headers={"Cookie": f"{dash.access.cookie_name}=wrong"})
    assert refused.value.response.status_code == 403
    assert b"needs the token" in refused.value.response.body
    assert dash.server.get_clients() == {}
    # The page itself is refused too, with a line saying what to open.
    with pytest.raises(urllib.error.HTTPError) as page:
        urllib.request.urlopen(f"http://{address}:{dash.server.get_port()}/", timeout=60)
    assert page.value.code == 403 and b"?token=" in page.value.read()


def test_with_the_token_a_websocket_is_served_the_scene_and_the_sliders(served):
    _, dash, address, _ = served
    client = RawClient(ws_url(dash, address, f"?token={dash.access.token}"))
    try:
        client.uuid("D_d x [N s/m]")  # waits for the slider in the stream
        assert client.closed is None
    finally:
        client.close()


def exercise(browser, served, refused_screenshot: str, screenshot: str) -> None:
    """Open the dashboard without and with the token, refuse a path, open an upload."""
    loop, dash, address, recordings = served
    upload = recordings.parent / "upload.npz"  # uploads need not be in the folder
    upload.write_bytes(loop.record(0.2))
    loop.pause()  # while SwiftShader compiles its shaders (see test_browser.py)
    try:
        # Without the token: the refusal, never "Connected".
        bare = browser.new_page()
        response = bare.goto(f"http://{address}:{dash.server.get_port()}/")
        assert response.status == 403 and "needs the token" in bare.content()
        bare.set_viewport_size({"width": 900, "height": 70})
        bare.screenshot(path=refused_screenshot)
        bare.close()
        # The printed address as it is (no fixedDpr added: test_browser.open_page).
        page = open_dashboard(browser, dash.url, TEST_VIEWPORT, TEST_SCALE)
        assert "token=" not in page.url  # the cookie carries it from here on
        dismiss_notifications(page)  # the software-WebGL notice, over the picture's corner
        labels = page.evaluate(
            "() => Array.from(document.querySelectorAll('label')).map(l => l.textContent)")
        assert [label for label in SLIDER_LABELS if label not in labels] == []
        # The replay box: a file outside the recordings folder is refused on the page.
        page.get_by_text("Replay a recording").first.click()
        box = slider_number_input(page, f"Log file (.npz) in {recordings}")  # its row's box
        box.fill("/etc/passwd")
        box.press("Enter")
        wait_until(lambda: dash.fields["replay_path"].good == "/etc/passwd",
                   what="the typed path to reach the server")
        page.get_by_role("button", name="Open file").click()
        page.get_by_text("outside the recordings folder").first.wait_for()
        page.locator(".mantine-Notification-root",
                     has_text="outside the recordings folder").first.wait_for()
        page.screenshot(path=screenshot)  # after the refusal (its notice is not in view)
        assert not dash.replayer.active
        # An upload under the size limit goes through the limit's accounting and opens.
        page.locator("input[type=file]").first.set_input_files(str(upload))
        wait_until(lambda: dash.replayer.active, what="the uploaded recording to open")
        assert dash.replayer.run.name == "upload.npz"
    finally:
        loop.resume()


def test_chromium_opens_the_printed_url_connects_and_shows_the_sliders_and_the_replay_limit(
        served, browser, tmp_path):
    exercise(browser, served, str(tmp_path / "refused.png"), str(tmp_path / "token.png"))
    assert (tmp_path / "refused.png").stat().st_size > 1_000, "the refusal was saved"
    assert (tmp_path / "token.png").stat().st_size > 10_000, "the page was saved"


def test_the_real_command_on_every_interface_prints_a_token_url_and_refuses_others():
    """``vdc-lab serve --host 0.0.0.0`` in a subprocess, reached at a non-loopback address."""
    import os
    import subprocess
    import sys
    import threading
    import time
    from urllib.parse import urlsplit

    address = non_loopback_ipv4()
    if address is None:
        pytest.skip("this machine has no non-loopback IPv4 address")
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    proc = subprocess.Popen(
        [sys.executable, "-c", "import sys; from app.cli import main; sys.exit(main())",
         "--host", "0.0.0.0", "serve", "--port", str(port), "--no-realtime"],
        cwd=root, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    lines: list[str] = []
    threading.Thread(target=lambda: lines.extend(proc.stdout), daemon=True).start()
    try:
        end = time.monotonic() + 300
        while not any("from another machine:" in line for line in lines):
            assert proc.poll() is None and time.monotonic() < end, "".join(lines)
            time.sleep(0.1)
        url = next(line for line in lines if "vdc-lab dashboard:" in line).split(": ", 1)[1].strip()
        parts = urlsplit(url)
        assert parts.port == port and parts.query.startswith("token=")
        token = parts.query[len("token="):]
        assert len(token) >= 32
        assert any(f"?token={token}" in line for line in lines if "from another machine" in line)
        assert handshake_status(f"ws://{address}:{port}/") == 403
        assert handshake_status(f"ws://127.0.0.1:{port}/") == 403  # bound beyond: everywhere
        client = RawClient(f"ws://{address}:{port}/?token={token}")
        try:
            client.uuid("D_d x [N s/m]")
        finally:
            client.close()
    finally:
        proc.terminate()
        proc.wait(timeout=30)


def write_screenshots() -> tuple[str, str]:
    """The docs' two screenshots, from a dashboard on this machine's non-loopback address."""
    from playwright.sync_api import sync_playwright

    address = non_loopback_ipv4()
    if address is None:
        raise SystemExit("this machine has no non-loopback IPv4 address")
    with tempfile.TemporaryDirectory() as tmp:
        recordings = Path(tmp) / "recordings"
        recordings.mkdir()
        with serving(address, str(recordings)) as (loop, dash), sync_playwright() as p:
            browser = p.chromium.launch(executable_path=chromium_path(), args=CHROMIUM_ARGS)
            try:
                exercise(browser, (loop, dash, address, recordings), REFUSED_SCREENSHOT, SCREENSHOT)
            finally:
                browser.close()
    return REFUSED_SCREENSHOT, SCREENSHOT


if __name__ == "__main__":
    if ROOT not in sys.path:
        sys.path.insert(0, ROOT)
    print(*write_screenshots(), sep="\n")
