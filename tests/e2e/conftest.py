"""The browser tests' Chromium: one headless Debian chromium per test module, shared.

Launching chromium took 9.5 s on the shared 2-core machine under load (a
probe: ``sync_playwright().start().chromium.launch(...)``, load average 16),
and every browser test launched its own. Here each test module launches one,
and every test of the module opens its pages in it: ``open_page``
gives each page a browser context of its own (its own cookies and storage,
so the token test's cookie never reaches another test's page), and the
``browser`` fixture closes every context the test opened when it ends, so no
page of a finished test keeps drawing or holds a websocket to a stopped
dashboard. A test that needs a browser process of its own (a second browser
that it closes) launches one with ``launch_browser``.

Playwright's sync API allows one running instance per thread ("using
Playwright Sync API inside the asyncio loop" otherwise), so every browser test
takes its browser from here; the scripts that refresh the docs' screenshots
start their own. The scope is the module, not the session: while a sync
playwright runs, its event loop counts as running in the main thread, and a
later test of the same worker that calls ``asyncio.run`` fails.

The tests' chromium draws WebGL without multisampling (``TEST_CHROMIUM_ARGS``):
SwiftShader draws on the CPU, and its 4x MSAA made every frame of the scene
2.5 times dearer (0.95 against 0.38 CPU seconds a frame at load 7), while
every playwright action (a click's "stable" check, a scroll) waits for
frames. The docs' screenshots and the browser bench keep ``CHROMIUM_ARGS``.
"""

from __future__ import annotations

import pytest

from benchmarks.browser_bench.page import CHROMIUM_ARGS, chromium_path

#: ``CHROMIUM_ARGS`` without WebGL multisampling (module docstring).
TEST_CHROMIUM_ARGS = [*CHROMIUM_ARGS, "--webgl-antialiasing-mode=none", "--webgl-msaa-sample-count=0"]


@pytest.fixture(scope="module")
def playwright_and_chromium():
    """(the running sync playwright, Debian's chromium path), or skip."""
    chromium = chromium_path()
    if chromium is None:
        pytest.skip("Chromium not found: apt-get install chromium (see .ci/run); "
                    "playwright's own browser download is not used")
    sync_playwright = pytest.importorskip("playwright.sync_api").sync_playwright
    with sync_playwright() as p:
        yield p, chromium


@pytest.fixture(scope="module")
def shared_chromium(playwright_and_chromium):
    p, chromium = playwright_and_chromium
    browser = p.chromium.launch(executable_path=chromium, args=TEST_CHROMIUM_ARGS)
    yield browser
    browser.close()


@pytest.fixture()
def browser(shared_chromium):
    """The shared chromium; the pages (contexts) the test opened are closed after it."""
    yield shared_chromium
    for context in list(shared_chromium.contexts):
        context.close()


@pytest.fixture()
def launch_browser(playwright_and_chromium):
    """A function that launches one more chromium process; each is closed after the test."""
    p, chromium = playwright_and_chromium
    launched = []

    def launch():
        launched.append(p.chromium.launch(executable_path=chromium, args=TEST_CHROMIUM_ARGS))
        return launched[-1]

    yield launch
    for b in launched:
        if b.is_connected():
            b.close()
