#!/usr/bin/env python3
"""The guidance page in a real browser: headless Chromium driven over the DevTools protocol on a
pipe (--remote-debugging-pipe: file descriptors 3 and 4, NUL-terminated JSON; no port, no npm, no
websocket library), against exc-view while excavatord grades on the simulated machine.

It judges what the page shows against what the daemon published, read independently of exc-view
(view_probe's CSV of every EXC_STATE) and against the inputs the test chose itself (the grade's
design line, the e-fence it wrote into the machine file):
  1. cut/fill: the big figure (data-cut-fill-cm) within 1 cm of tip_z - design_z(tip_x) of the
     EXC_STATE of the same cycle (data-cut-fill-time-ns), read every 30 ms while the grade
     runs with the tip over the line's span (at least 3 readings);
     the tip marker drawn at that EXC_STATE's tip (within 1 cm, through the drawing's transform);
  2. the e-fence: each of its four lines drawn at the machine file's value (within 1 cm), shown,
     and inside the visible drawing;
  3. a screenshot mid-grade (the tip on the line: the grade phase);
  4. a fault: the plant process is stopped (SIGSTOP: the daemon's inclinometers go silent, it
     latches a sensor fault); the page shows it within 200 ms of the first EXC_STATE that carries
     it (the page's Date.now() when it drew it against the probe's CLOCK_REALTIME at receipt);
     a screenshot of it.
Prints the figures it measured; exit 0 when every check passed, 1 otherwise.
"""
import argparse
import csv
import json
import math
import os
import signal
import subprocess
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "src", "view"))
from view_shot import Chrome  # noqa: E402  the one DevTools-over-a-pipe driver


def states(path):
    """view_probe's CSV: {time_ns: row}, rows in order."""
    rows = list(csv.DictReader(open(path)))
    return {int(r["time_ns"]): r for r in rows}, rows


def design_z(x, x0, z0, slope, length):
    """The grade's design line (planning::grade_end: towards the cab, rising at +slope)."""
    x1 = x0 - length * math.cos(slope)
    if not (min(x0, x1) <= x <= max(x0, x1)):
        return None
    return z0 + (x0 - x) * math.tan(slope)


READ = """(() => { const r = document.getElementById('readout'); return r ? Object.assign({}, r.dataset) : {}; })()"""
# Screen position of a point in the drawing's frame (metres), and back: the page's own transform.
TO_METRES = """(() => {
  const w = document.getElementById('world').getScreenCTM().inverse();
  const at = (el, x, y) => new DOMPoint(+el.getAttribute(x), +el.getAttribute(y))
      .matrixTransform(el.getScreenCTM()).matrixTransform(w);
  const box = document.getElementById('view').getBoundingClientRect();
  const out = {};
  for (const id of ['efence-floor', 'efence-ceiling', 'efence-near', 'efence-far']) {
    const el = document.getElementById(id);
    const s1 = new DOMPoint(+el.getAttribute('x1'), +el.getAttribute('y1')).matrixTransform(el.getScreenCTM());
    const s2 = new DOMPoint(+el.getAttribute('x2'), +el.getAttribute('y2')).matrixTransform(el.getScreenCTM());
    const p1 = at(el, 'x1', 'y1'), p2 = at(el, 'x2', 'y2');
    const inside = (s) => s.x >= box.left - 1 && s.x <= box.right + 1 && s.y >= box.top - 1 && s.y <= box.bottom + 1;
    out[id] = {x1: p1.x, z1: p1.y, x2: p2.x, z2: p2.y, shown: getComputedStyle(el.parentNode).display !== 'none',
               visible: inside(s1) && inside(s2)};
  }
  const tip = at(document.getElementById('tip'), 'cx', 'cy');
  out.tip = {x: tip.x, z: tip.y, time_ns: document.getElementById('readout').dataset.stateTimeNs};
  return out;
})()"""


def wait_for(chrome, what, predicate, timeout):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        d = chrome.eval(READ)
        if predicate(d):
            return d
        time.sleep(0.05)
    raise RuntimeError("timed out waiting for " + what + "; the page had " + json.dumps(chrome.eval(READ)))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--chromium", required=True)
    ap.add_argument("--url", required=True)
    ap.add_argument("--states", required=True, help="view_probe CSV")
    ap.add_argument("--grade", nargs=4, type=float, required=True, metavar=("X", "Z", "SLOPE", "LENGTH"))
    ap.add_argument("--efence", nargs=4, type=float, required=True, metavar=("NEAR", "FAR", "FLOOR", "CEILING"))
    ap.add_argument("--sim-pid", type=int, required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--profile", required=True)
    ap.add_argument("--start", required=True, help="script to run once the page shows the daemon (the grade)")
    a = ap.parse_args()
    failures = []
    chrome = Chrome(a.chromium, a.profile, 1280, 800)
    try:
        chrome.open(a.url)
        wait_for(chrome, "the first frame", lambda d: "stateTimeNs" in d, 20)
        # The browser is up before the grade starts: its start-up is no load on the grade.
        subprocess.run(["bash", a.start, os.path.dirname(a.start)], check=True)
        wait_for(chrome, "the grade's design line under the tip",
                 lambda d: d.get("taskState") == "RUNNING" and d.get("taskKind") == "GRADE" and "cutFillCm" in d, 60)

        # 1. Cut/fill and the tip, read every 30 ms while the grade runs (the lower onto the line,
        #    the line, the lift-off: wherever the tip is over the line's span), then judged against
        #    the probe's record of those cycles. 3. The screenshot once the tip runs on the line.
        readings = []
        shot = None
        deadline = time.monotonic() + 30
        while time.monotonic() < deadline and len(readings) < 80:
            d, geo = chrome.eval("[%s, %s]" % (READ, TO_METRES))  # one moment of the page
            if d.get("taskState") != "RUNNING":
                break
            readings.append((d, geo))
            shown = sum(1 for r, _ in readings if "cutFillCm" in r)
            # The screenshot takes a while on a loaded host: once enough figures are read.
            if shot is None and d.get("phase") == "grade" and "cutFillCm" in d and shown >= 6:
                shot = os.path.join(a.out, "view_grade.png")
                chrome.screenshot(shot)
            time.sleep(0.03)
        print("  %d readings while the grade ran; then task %s, rule %r" % (len(readings), d.get("taskState"), d.get("rule")))
        if shot is None:
            print("  no screenshot on the line (the grade phase was short): one after it")
            chrome.screenshot(os.path.join(a.out, "view_grade.png"))
        time.sleep(0.3)  # the probe's CSV is written as the datagrams arrive
        by_time, _ = states(a.states)
        worst_cf, worst_tip, checked = 0.0, 0.0, 0
        for d, geo in readings:
            if "cutFillCm" not in d:
                print("  no cut/fill shown (phase %s)" % d.get("phase"))
                continue
            row = by_time.get(int(d["cutFillTimeNs"]))
            if row is None:
                failures.append("no EXC_STATE of the cycle the page's cut/fill is of (time_ns %s)" % d["cutFillTimeNs"])
                continue
            zd = design_z(float(row["tip_x"]), *a.grade)
            if zd is None:
                print("  the tip at x %s beyond the design line" % row["tip_x"])
                continue
            want_cm = (float(row["tip_z"]) - zd) * 100.0
            err = abs(float(d["cutFillCm"]) - want_cm)
            worst_cf = max(worst_cf, err)
            checked += 1
            if err > 1.0:
                failures.append("cut/fill shown %s cm, EXC_STATE says %.2f cm" % (d["cutFillCm"], want_cm))
            trow = by_time.get(int(geo["tip"]["time_ns"]))
            if trow is not None:
                e = math.hypot(geo["tip"]["x"] - float(trow["tip_x"]), geo["tip"]["z"] - float(trow["tip_z"]))
                worst_tip = max(worst_tip, e)
                if e > 0.01:
                    failures.append("tip drawn %.3f m from EXC_STATE's" % e)
        if checked < 3:
            failures.append("only %d cut/fill readings over the design line (want at least 3)" % checked)
        print("view_cut_fill_worst_error_cm %.3f over %d readings over the line; view_tip_drawn_worst_error_m %.4f"
              % (worst_cf, checked, worst_tip))

        # 2. The fence where the machine file puts it.
        near, far, floor, ceiling = a.efence
        want = {"efence-floor": (near, floor, far, floor), "efence-ceiling": (near, ceiling, far, ceiling),
                "efence-near": (near, floor, near, ceiling), "efence-far": (far, floor, far, ceiling)}
        geo = chrome.eval(TO_METRES)
        worst_fence = 0.0
        for k, (x1, z1, x2, z2) in want.items():
            g = geo[k]
            e = max(abs(g["x1"] - x1), abs(g["z1"] - z1), abs(g["x2"] - x2), abs(g["z2"] - z2))
            worst_fence = max(worst_fence, e)
            if e > 0.01 or not g["shown"] or not g["visible"]:
                failures.append("%s drawn at (%.3f, %.3f)-(%.3f, %.3f) shown=%s visible=%s, the file says "
                                "(%.3f, %.3f)-(%.3f, %.3f)" % (k, g["x1"], g["z1"], g["x2"], g["z2"], g["shown"],
                                                               g["visible"], x1, z1, x2, z2))
        print("view_fence_drawn_worst_error_m %.4f" % worst_fence)


        # 4. A fault: the plant stops talking.
        stopped_ms = time.time() * 1e3
        os.kill(a.sim_pid, signal.SIGSTOP)
        try:
            d = wait_for(chrome, "the latched fault on screen", lambda d: "faultShownMs" in d, 10)
            time.sleep(0.3)
            _, rows = states(a.states)
            first = next((r for r in rows if float(r["wall_ms"]) >= stopped_ms and int(r["mode"]) == 7), None)
            if first is None:
                failures.append("the page shows a fault no EXC_STATE carried")
            else:
                latency = float(d["faultShownMs"]) - float(first["wall_ms"])
                print("view_fault_shown_after_published_ms %.1f (%s)" % (latency, d.get("faultText")))
                if latency > 200:
                    failures.append("the fault showed %.0f ms after the daemon published it (limit 200 ms)" % latency)
            chrome.screenshot(os.path.join(a.out, "view_fault.png"))
        finally:
            os.kill(a.sim_pid, signal.SIGCONT)
    except RuntimeError as e:
        failures.append(str(e))
    finally:
        chrome.close()
    for f in failures:
        print("FAIL:", f)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
