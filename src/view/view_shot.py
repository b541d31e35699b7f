#!/usr/bin/env python3
"""A screenshot of exc-view's guidance page in headless Chromium (Debian's chromium), once the page
shows what is asked: `bash .ci/demo` keeps one of the live session mid-grade (build/demo/view.png),
and test/view/browser_check.py drives the browser with the same class.

Chromium is driven over the DevTools protocol on a pipe (--remote-debugging-pipe: file descriptors
3 and 4, NUL-terminated JSON): no port, no npm, no websocket library.

usage: view_shot.py --url http://127.0.0.1:8080/ --out view.png [--phase grade] [--timeout S]
  --phase P   wait until the task's phase is P and the cut/fill is shown (default: any running task)
Exit 0 with the PNG written; 1 when the page did not show it within --timeout (the PNG is then
written anyway, of what the page showed, and the reason printed); 2 no chromium.
"""
import argparse
import base64
import fcntl
import json
import os
import shutil
import subprocess
import sys
import tempfile
import threading
import time


class Chrome:
    """One headless Chromium, one page, the DevTools protocol over a pipe."""

    def __init__(self, chromium, profile, width, height):
        to_chrome_r, self._to_chrome = os.pipe()
        self._from_chrome, from_chrome_w = os.pipe()

        def fds():  # Chromium reads commands on fd 3 and writes answers on fd 4
            # Out of the way first: a pipe may itself be fd 3 or 4, and dup2 onto the same number
            # would leave it close-on-exec (Chromium: "pipe file descriptors are not open").
            r = fcntl.fcntl(to_chrome_r, fcntl.F_DUPFD, 10)
            w = fcntl.fcntl(from_chrome_w, fcntl.F_DUPFD, 10)
            os.dup2(r, 3)
            os.dup2(w, 4)

        self.proc = subprocess.Popen(
            [chromium, "--headless", "--disable-gpu", "--no-sandbox", "--disable-dev-shm-usage",
             "--remote-debugging-pipe", "--user-data-dir=" + profile, "--no-first-run",
             "--no-default-browser-check", "--disable-extensions", "--hide-scrollbars",
             "--window-size=%d,%d" % (width, height), "about:blank"],
            preexec_fn=fds, close_fds=False, stdout=subprocess.DEVNULL,
            stderr=open(os.path.join(profile, "chromium.log"), "w"))
        os.close(to_chrome_r)
        os.close(from_chrome_w)
        self._next = 0
        self._answers = {}
        self._cv = threading.Condition()
        threading.Thread(target=self._read, daemon=True).start()
        self.session = None
        self.width, self.height = width, height

    def _read(self):
        buf = b""
        while True:
            chunk = os.read(self._from_chrome, 65536)
            if not chunk:
                return
            buf += chunk
            while b"\0" in buf:
                msg, buf = buf.split(b"\0", 1)
                m = json.loads(msg)
                if "id" in m:
                    with self._cv:
                        self._answers[m["id"]] = m
                        self._cv.notify_all()

    def call(self, method, params=None, session=True, timeout=20):
        self._next += 1
        mid = self._next
        m = {"id": mid, "method": method, "params": params or {}}
        if session and self.session:
            m["sessionId"] = self.session
        os.write(self._to_chrome, json.dumps(m).encode() + b"\0")
        deadline = time.monotonic() + timeout
        with self._cv:
            while mid not in self._answers:
                left = deadline - time.monotonic()
                if left <= 0:
                    raise RuntimeError("no answer from Chromium to " + method)
                self._cv.wait(left)
            a = self._answers.pop(mid)
        if "error" in a:
            raise RuntimeError("%s: %s" % (method, a["error"]))
        return a.get("result", {})

    def open(self, url):
        target = self.call("Target.createTarget", {"url": "about:blank"}, session=False)["targetId"]
        self.session = self.call("Target.attachToTarget", {"targetId": target, "flatten": True},
                                 session=False)["sessionId"]
        self.call("Emulation.setDeviceMetricsOverride",
                  {"width": self.width, "height": self.height, "deviceScaleFactor": 1, "mobile": False})
        self.call("Page.enable")
        self.call("Page.navigate", {"url": url})

    def eval(self, expression):
        r = self.call("Runtime.evaluate", {"expression": expression, "returnByValue": True})
        if "exceptionDetails" in r:
            e = r["exceptionDetails"]
            raise RuntimeError("page script: %s %s" % (e.get("text"), e.get("exception", {}).get("description")))
        return r["result"].get("value")

    def screenshot(self, path):
        data = self.call("Page.captureScreenshot", {"format": "png"})["data"]
        with open(path, "wb") as f:
            f.write(base64.b64decode(data))

    def close(self):
        try:
            self.call("Browser.close", session=False, timeout=5)
        except Exception:
            pass
        try:
            self.proc.wait(timeout=5)
        except subprocess.TimeoutExpired:
            self.proc.kill()



READ = """(() => { const r = document.getElementById('readout'); return r ? Object.assign({}, r.dataset) : {}; })()"""


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--url", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--phase", default="")
    ap.add_argument("--timeout", type=float, default=30)
    ap.add_argument("--chromium", default=shutil.which("chromium") or "")
    a = ap.parse_args()
    if not a.chromium:
        print("view_shot: no chromium (Debian package chromium)", file=sys.stderr)
        return 2
    profile = tempfile.mkdtemp(prefix="exc-view-shot.")
    chrome = Chrome(a.chromium, profile, 1280, 800)
    try:
        chrome.open(a.url)
        deadline = time.monotonic() + a.timeout
        d = {}
        while time.monotonic() < deadline:
            d = chrome.eval(READ) or {}
            running = d.get("taskState") == "RUNNING"
            if running and (not a.phase or (d.get("phase") == a.phase and "cutFillCm" in d)):
                break
            time.sleep(0.05)
        else:
            chrome.screenshot(a.out)
            print("view_shot: the page did not show %s within %.0f s (it showed task %s, phase %r); "
                  "wrote what it showed" % ("the " + a.phase + " phase" if a.phase else "a running task",
                                            a.timeout, d.get("taskState"), d.get("phase")), file=sys.stderr)
            return 1
        chrome.screenshot(a.out)
        print("view_shot: %s (task %s %s, phase %s, cut/fill %s cm)" % (a.out, d.get("taskKind"), d.get("taskState"),
                                                                        d.get("phase"), d.get("cutFillCm")))
        return 0
    finally:
        chrome.close()
        shutil.rmtree(profile, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
