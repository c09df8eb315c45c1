"""Headless Chromium driven over the DevTools protocol (its WebSocket, through wsclient), for the
monitor's browser tests and bench: open a page, evaluate JavaScript, take a screenshot."""

import base64
import json
import os
import shutil
import signal
import subprocess
import tempfile
import time

import wsclient


def chromium_program():
    for name in ("chromium", "chromium-browser", "google-chrome"):
        path = shutil.which(name)
        if path:
            return path
    return None


class Browser:
    def __init__(self, url, width=1400, height=900, timeout=60):
        self.profile = tempfile.mkdtemp(prefix="canopy-monitor-chromium-")
        self.proc = subprocess.Popen(
            [chromium_program(), "--headless", "--no-sandbox", "--disable-gpu", "--no-first-run",
             "--disable-extensions", "--disable-background-networking", "--hide-scrollbars",
             "--remote-debugging-port=0", f"--user-data-dir={self.profile}",
             f"--window-size={width},{height}", url],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
        port_file = os.path.join(self.profile, "DevToolsActivePort")
        wsclient.wait_until(lambda: os.path.exists(port_file) and open(port_file).read().count("\n") >= 1,
                            timeout, "Chromium's DevTools port")
        self.port = int(open(port_file).read().split()[0])

        def page():
            status, _, body = wsclient.get(self.port, "/json/list")
            if status != 200:
                return None
            pages = [t for t in json.loads(body) if t.get("type") == "page"]
            return pages[0] if pages else None
        target = wsclient.wait_until(page, timeout, "a page target")
        url = target["webSocketDebuggerUrl"]  # ws://127.0.0.1:PORT/devtools/page/ID
        path = "/" + url.split("://", 1)[1].split("/", 1)[1]
        self.ws = wsclient.WebSocket(self.port, path, timeout=timeout)
        self.next_id = 0

    def call(self, method, **params):
        self.next_id += 1
        self.ws.send(json.dumps({"id": self.next_id, "method": method, "params": params}))
        while True:
            m = self.ws.message()
            if m.get("id") == self.next_id:
                if "error" in m:
                    raise RuntimeError(f"{method}: {m['error']}")
                return m["result"]

    def eval(self, expression):
        r = self.call("Runtime.evaluate", expression=expression, returnByValue=True, awaitPromise=True)
        if "exceptionDetails" in r:
            raise RuntimeError(f"{expression}: {r['exceptionDetails']}")
        return r["result"].get("value")

    def navigate(self, url):
        self.call("Page.navigate", url=url)

    def screenshot(self, path):
        data = self.call("Page.captureScreenshot", format="png")["data"]
        with open(path, "wb") as f:
            f.write(base64.b64decode(data))

    def close(self):
        try:
            self.ws.close()
        except OSError:
            pass
        # Debian's chromium is a script that runs the browser as its child: end the whole group.
        try:
            os.killpg(self.proc.pid, signal.SIGTERM)
            self.proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            os.killpg(self.proc.pid, signal.SIGKILL)
            self.proc.wait()
        except ProcessLookupError:
            pass
        shutil.rmtree(self.profile, ignore_errors=True)


# What the page shows, as the tests read it: robots, hosts, and every host's node statuses in
# pre-order (the tree's own nodes; a ForEach instance's nodes are left out).
PAGE_STATE = """(() => {
  const m = window.canopyMonitor;
  const trees = {};
  for (const h of document.querySelectorAll('#trees .host')) {
    trees[h.dataset.host] = [...h.querySelectorAll('li.node > .label')]
        .filter(l => !l.closest('.instance')).map(l => l.dataset.status).join('');
  }
  return {
    ready: !!(m && m.fleet), frames: m ? m.frames : 0, flashes: m ? m.flashes : 0, errors: m ? m.errors : [], t: document.body ? document.body.dataset.t : undefined,
    robots: document.querySelectorAll('#robots tr.robot').length,
    visible_robots: document.querySelectorAll('#map .robot-glyph[visibility=visible]').length,
    hosts: document.querySelectorAll('#trees .host').length,
    channels_with_command: [...document.querySelectorAll('#channels td.command')].filter(td => td.textContent.includes('START')).length,
    events: document.querySelectorAll('#events li').length,
    transitions: Object.fromEntries([...document.querySelectorAll('#trees .host')].map(
        h => [h.dataset.host, Number(h.querySelector('.transitions').dataset.count || 0)])),
    trees };
})()"""


def page_state(browser):
    return browser.eval(PAGE_STATE)


def wait_page(browser, condition, timeout, what):
    last = {}

    def probe():
        nonlocal last
        try:
            last = page_state(browser)
        except RuntimeError:  # between two documents
            return None
        return last if condition(last) else None
    try:
        return wsclient.wait_until(probe, timeout, what, poll=0.2)
    except AssertionError as e:
        raise AssertionError(f"{e}; the page showed {json.dumps(last)[:600]}")


def settle(seconds):
    time.sleep(seconds)
