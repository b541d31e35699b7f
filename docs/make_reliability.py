#!/usr/bin/env python3
"""Regenerates docs/RELIABILITY.md from measurements made now, in this tree:

  python3 docs/make_reliability.py [--build build] [--fuzz-seconds 20] [--soak-seconds S]

1. fault injection: `exc-bench safety_latency --json` (every fault at every 1 ms offset);
2. fuzzing: test/fuzz/run_fuzzers.sh SECONDS (clang, ASan + UBSan; executions per target);
3. soak: `exc-bench soak --json` (2 simulated hours by default; --soak-seconds S <= 3600 for less);
4. the attack table and the service lock-down: each row's tests run now with ctest
   (their verdicts go into the table), `systemd-analyze security` of the unit, and the system
   calls of the daemon (test/service/syscalls_test.sh);
5. the input cases of docs/RELIABILITY-inputs.md, included when that file exists.
The build dir must hold a configured build (the tests are built here if they are not). Exits 1
if any measurement failed (the page is still written, saying which)."""

import argparse
import json
import os
import re
import subprocess
import sys
import tempfile
import time

SRC = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

# The attacks and careless inputs, each with the outcome the tree claims and the tests
# that prove it (CTest names). The verdicts are filled in by running those tests.
ATTACKS = [
    ("Unsigned, wrong-key, tampered, oversized, garbled commands",
     "dropped (`unsigned`, `bad_mac`, `malformed`) before they touch any state",
     ["Gate.DropsUnsigned", "Gate.DropsBadMacWrongKeyAndWrongChannel", "Gate.UnsignedCommandsDoNotTouchState",
      "Receiver.GarbageAndUnsignedAreCountedAndNotDelivered", "Transport.HostileArrayLengthIsADecodeFailureNotACrash"]),
    ("1. Replay of a recorded session after a daemon restart",
     "dropped as `wrong_session` (a random session id per start, covered by the MAC); the replayed "
     "session moves the plant by < 0.01 rad",
     ["Gate.ReplayIntoAnotherSessionIsDropped", "Gate.ChangedSessionIdBreaksTheMac", "lcm_udpm_netns_test",
      "daemon.multiprocess_cannelloni_udpm"]),
    ("2. Signed commands held back and delivered late",
     "dropped as `stale`: the echoed daemon time is older than the teleop timeout (200 ms), or not yet "
     "published",
     ["Gate.CommandHeldBackLongerThanTheTeleopTimeoutIsStale", "Gate.EchoOfADaemonTimeNotYetPublishedIsStale",
      "Gate.NothingIsAcceptedBeforeTheDaemonPublishedState"]),
    ("3. Hand-over to a second client without centred sticks",
     "a change of controlling client disengages; motion needs an explicit enable and a centred-sticks sample",
     ["SupervisorHandOver.AChangeOfControllingClientDisengagesAndNeedsCentredSticks",
      "SupervisorHandOver.ControlReleasedDisengages", "Gate.ControlEpochChangesWithTheHolderOnly",
      "Teleop.AnEnableWithTheStickHeldOverDoesNotStartTheArm"]),
    ("4. Signing as another client id; one seq near INT64_MAX locking a client out",
     "per-station keys bind the client id (revocable by removing the key file, within 2 s); a seq more "
     "than 60 s ahead of the daemon time is `seq_jump` and changes nothing",
     ["GateKeys.PerClientKeysBindTheClientId", "KeyFile.KeyDirectoryGivesOneKeyPerClient",
      "ReceiverKeys.RemovingAStationsKeyFileRevokesIt",
      "Gate.SeqFarAheadOfTheDaemonTimeIsRefusedAndDoesNotLockTheClientOut"]),
    ("5. A 17th client id; control_client naming the sender; MAC over a re-encoding",
     "a full table evicts a client whose commands are all stale (never the controller); task status names "
     "the client in control; the MAC is checked over the bytes as received",
     ["Gate.FullClientTableEvictsAClientWhoseCommandsAreAllStale", "Gate.TheControllerIsNeverEvicted",
      "Gate.TaskCommandsNameTheClientInControlNotTheSender", "Receiver.MacIsCheckedOverTheBytesAsReceived",
      "Mac.ReceivedBytesAreWhatIsChecked"]),
    ("6. Drops as one total; invisible UDP buffer losses",
     "`EXC_STATE` carries drops by reason, lost seqs and the kernel's drop counter of the LCM socket; "
     "udpm gets a sized receive buffer",
     ["StateMessage.DropsByReasonSessionAndLossesGoOutByName", "GateDropReasons.EachReasonHasItsOwnName",
      "LcmTransport.UdpmGetsAReceiveBufferUnlessItNamesOne", "UdpReceiveDrops.CountsWhatTheKernelDroppedOnOurSocket",
      "Gate.GapsInTheControllersTeleopSeqAreCountedAsLost"]),
    ("Key file: a FIFO, a symlink, 32 raw bytes, another owner, group/other access",
     "refused at start with the reason, without blocking",
     ["KeyFile.FifoIsRefusedWithoutBlocking", "KeyFile.SymlinkIsRefused", "KeyFile.RefusesRaw32BytesAsAmbiguous",
      "KeyFile.FileOfAnotherUserIsRefused", "KeyFile.WorldWritableAndGroupWritableAreRefused",
      "KeyFile.GroupReadableIsRefused"]),
    ("Any LCM command bytes (fuzzed: decode -> gate, test keys so acceptance is reached)",
     "every message counted once; an accepted one re-verifies, is of this session, fresh, in order, well-formed; "
     "the same bytes again are a replay",
     ["fuzz:lcm_commands"]),
    ("Service: the process compromised",
     "no capabilities, a system call filter, read-only system, no devices, IP allow-list "
     "(`systemd-analyze security` below)",
     ["service.unit_security", "service.syscall_filter"]),
]


def run(cmd, timeout, **kw):
    t0 = time.monotonic()
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=timeout, **kw)
    return p.returncode, p.stdout, time.monotonic() - t0


def ctest_verdicts(build, names):
    """Runs the named CTest tests; returns {name: 'passed'|'FAILED'|'not run'|'skipped'}."""
    regex = "^(" + "|".join(re.escape(n) for n in names) + ")$"
    _, out, _ = run(["ctest", "--test-dir", build, "-R", regex, "--timeout", "600"], 3600)
    verdicts = {n: "not run" for n in names}
    for line in out.splitlines():
        m = re.search(r"Test +#\d+: (\S+) \.+\**\s*(\w[\w ]*?)\s+[\d.]+ sec", line)
        if m and m.group(1) in verdicts:
            word = m.group(2).strip()
            verdicts[m.group(1)] = "passed" if word == "Passed" else ("skipped" if "Skipped" in word or "Not Run" in word else "FAILED")
    return verdicts, out


def bench(build, experiment, extra, timeout):
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, experiment + ".json")
        cmd = [os.path.join(build, "src/bench/exc-bench"), experiment, "--json", path] + extra
        # In the temporary directory: MuJoCo writes its warning log (MUJOCO_LOG.TXT) into the
        # working directory, which would otherwise be the caller's (often the source root).
        rc, out, secs = run(cmd, timeout, cwd=tmp)
        data = json.load(open(path)) if rc == 0 and os.path.exists(path) else None
        return data, out, secs, " ".join(["exc-bench", experiment, "--json", "FILE"] + extra)


def fmt_ms(v):
    return "—" if v is None else f"{v * 1e3:.1f}"


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build", default=os.path.join(SRC, "build"))
    ap.add_argument("--fuzz-seconds", type=int, default=20)
    ap.add_argument("--soak-seconds", type=float, default=None, help="simulated seconds, <= 3600 (default 7200)")
    ap.add_argument("--out", default=os.path.join(SRC, "docs", "RELIABILITY.md"))
    a = ap.parse_args()
    build = os.path.abspath(a.build)
    failures = []

    rc, out, _ = run(["cmake", "--build", build, "-j2"], 7200)
    if rc != 0:
        sys.stderr.write(out[-4000:])
        sys.exit("make_reliability: the build failed")
    head = subprocess.run(["git", "-C", SRC, "rev-parse", "--short", "HEAD"], stdout=subprocess.PIPE, text=True).stdout.strip()
    dirty = subprocess.run(["git", "-C", SRC, "status", "--porcelain", "--untracked-files=no"], stdout=subprocess.PIPE,
                           text=True).stdout.strip()
    md = []
    md.append("# Reliability: fault injection, fuzzing, soak, attacks and the service lock-down\n")
    md.append("Generated by `python3 docs/make_reliability.py` (this page is its output: edit the script, not the "
              f"page) on {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}, tree {head}{' + local changes' if dirty else ''}, "
              f"{os.cpu_count()} CPUs shared with whatever else ran. Failure modes and their detection: "
              "[FMEA.md](FMEA.md).\n")

    # ---- 1. fault injection ------------------------------------------------------------------------
    data, out, secs, cmd = bench(build, "safety_latency", [], 3600)
    md.append("## Fault injection (`exc-bench safety_latency`)\n")
    if data is None:
        failures.append("safety_latency")
        md.append(f"**FAILED**: `{cmd}`\n\n```\n{out[-3000:]}\n```\n")
    else:
        m = data["metrics"]
        keys = [k[: -len("_daemon_neutral_mean_s")] for k in m if k.endswith("_daemon_neutral_mean_s")]
        md.append(f"`{cmd}` ({secs:.0f} s wall), plant {os.path.basename(data['plant'])}, seed {data['seed']}: each fault "
                  "injected while the arm moves in joint teleop, at every 1 ms offset within the control period. "
                  "Time from the injection to the daemon's first all-neutral command and to the plant's valves at "
                  "neutral (the PLC applying it), against the bound the rules allow.\n")
        md.append("| fault | daemon neutral mean / max [ms] | bound [ms] | PLC neutral mean / max [ms] | bound [ms] | within |")
        md.append("| --- | --- | --- | --- | --- | --- |")
        for k in keys:
            g = lambda s: m.get(f"{k}_{s}")
            ok = all(g(x) is not None for x in ("daemon_neutral_max_s", "daemon_bound_s", "plc_neutral_max_s", "plc_bound_s")) \
                and g("daemon_neutral_max_s") <= g("daemon_bound_s") + 1e-9 and g("plc_neutral_max_s") <= g("plc_bound_s") + 1e-9
            if not ok:
                failures.append(f"safety_latency {k}")
            md.append(f"| {k} | {fmt_ms(g('daemon_neutral_mean_s'))} / {fmt_ms(g('daemon_neutral_max_s'))} | "
                      f"{fmt_ms(g('daemon_bound_s'))} | {fmt_ms(g('plc_neutral_mean_s'))} / {fmt_ms(g('plc_neutral_max_s'))} | "
                      f"{fmt_ms(g('plc_bound_s'))} | {'yes' if ok else '**no**'} |")
        md.append("")

    # ---- 2. fuzzing -------------------------------------------------------------------------------
    md.append("## Fuzzing (`test/fuzz/run_fuzzers.sh`)\n")
    rc, out, secs = run(["sh", os.path.join(SRC, "test/fuzz/run_fuzzers.sh"), str(a.fuzz_seconds)], 7200,
                        env=dict(os.environ, EXC_FUZZ_JOBS=os.environ.get("EXC_FUZZ_JOBS", "2")))
    rows = re.findall(r"^fuzz_(\w+): executions (\d+), seconds (\d+), coverage (\d+)$", out, re.M)
    md.append(f"`sh test/fuzz/run_fuzzers.sh {a.fuzz_seconds}` ({secs:.0f} s wall including the clang build, two "
              "fuzzers at a time): libFuzzer with ASan + UBSan, each target from its committed seed corpus "
              "(`test/fuzz/corpus/<target>/`) and dictionary (`test/fuzz/dict/`). Each target traps on its invariant "
              "(the comment at the top of `test/fuzz/fuzz_<target>.cpp`).\n")
    md.append("| target | input | executions | seconds | coverage (edges) |")
    md.append("| --- | --- | --- | --- | --- |")
    what = {"ssi2": "SSI2 inclinometer frame", "ssi": "SSI frame", "ari": "angular rate frame", "plc": "PLC command / status frame",
            "cannelloni": "cannelloni datagram", "candump": "candump log line", "machine_yaml": "machine file",
            "plant_yaml": "plant file", "daemon_yaml": "daemon config file",
            "teleop_script": "exc-teleop script, task words, trajectory CSV",
            "lcm_commands": "EXC_TELEOP / EXC_TASK bytes through the receiver and gate",
            "calib_data": "calibration data files (arm data, joint sweeps)"}
    for name, execs, s, cov in rows:
        md.append(f"| fuzz_{name} | {what.get(name, '')} | {int(execs):,} | {s} | {cov} |")
    if rc != 0:
        failures.append("fuzzing")
        md.append("\n**FAILED** (a crash or invariant violation; the run's tail):\n\n```\n" + out[-3000:] + "\n```")
    md.append("\nFound by these targets and fixed (each input is in the target's corpus, so every run replays it):\n")
    md.extend([
        "- `fuzz_lcm_commands`: a signed command echoing daemon time INT64_MIN overflowed the gate's staleness "
        "check (`daemon_now - echo`, undefined behaviour; wrapped, it would never have been stale). "
        "src/lcm/command_gate.cpp compares without the subtraction; corpus `absurd_daemon_times`.",
        "- `fuzz_daemon_yaml`: a daemon config file without `machine:` was written back by `daemon_config_to_yaml` "
        "as `machine: \"\"`, which does not read back. The config engine's writer (src/core/config_schema.cpp, "
        "`Writer::text`) leaves an empty optional non-empty text out.",
        "- `fuzz_calib_data`: `to_csv` of joint sweeps wrote times with 9 digits, so two samples 10 ms apart "
        "after 1e7 s (CLOCK_MONOTONIC after 116 days) came out equal and the file did not read back; "
        "calib/src/joint_data.cpp writes the time exactly; corpus `sweeps_after_116_days_uptime.csv`.",
        "- `exc-bench soak` (section below): the plant's inclinometer output was not wrapped, so a bucket sensor "
        "whose range spans ±180° went past +252° and was sent as the SSI2 error code (1023 bucket faults in 120 "
        "simulated seconds before, 0 after; sim/src/inclinometer.cpp).",
        "- `fuzz_lcm_commands`: a `client_id` length of INT32_MIN overflowed inside lcm-gen's generated "
        "`teleop_cmd_t` decode (UBSan signed overflow). src/lcm/wire_check.cpp checks every length field of the "
        "received types on the raw bytes before the generated decode runs; corpus `ubsan_client_id_len_int32_min`.",
        "- `fuzz_daemon_yaml` (in the fresh-root check's 1 s run): yaml-cpp 0.7 reports documents for ever on "
        "`,&\\x18` without consuming input, so `excavatord --config` hung on such a file; the config prescan "
        "(src/core/config_schema.cpp) reads at most two documents; corpus `hang_yaml_cpp_anchor_after_comma`.",
        "- `exc-bench soak`: 250 false faults in 2 h (bucket \"inclinometer jump\", \"joint rate implausible\") "
        "were real motion: the soil stacked material pushed past its strip's end on the end cell as a 225 m "
        "column, which threw the bucket at 27 rad/s. The soil now lets it leave the strip (sim/src/soil.cpp, "
        "`off_strip_kg`), and the soak runs in air.",
        "- `fuzz_teleop_script`: a script time of 6.7e43 s was accepted, and one second after its end was the end "
        "itself (t + 1 == t). parse_script (src/teleop/teleop_input.cpp) refuses times beyond a day, naming the "
        "line; corpus `script_time_6e43_s`.",
    ])
    md.append("")

    # ---- 3. soak ----------------------------------------------------------------------------------
    extra = [] if a.soak_seconds is None else ["--duration", f"{a.soak_seconds:g}"]
    data, out, secs, cmd = bench(build, "soak", extra, 7200)
    md.append("## Soak (`exc-bench soak`)\n")
    if data is None:
        failures.append("soak")
        md.append(f"**FAILED**: `{cmd}`\n\n```\n{out[-3000:]}\n```\n")
    else:
        m = data["metrics"]
        md.append(f"`{cmd}`: {m['soak_simulated_s'] / 3600:.2f} simulated hours in {m['soak_wall_s']:.0f} s wall "
                  f"({m['soak_realtime_factor']:.0f}x), the daemon's ControlLoop on the plant in lock-step with joint "
                  f"teleop streaming slow sinusoids (arm moving in {100 * m['soak_moving_cycle_fraction']:.0f} % of the "
                  "cycles). Start = the first, end = the last simulated minute; compute time is CLOCK_MONOTONIC around "
                  "`loop.cycle()`; memory is the process's VmRSS (plant included).\n")
        md.append("| measure | start | end |")
        md.append("| --- | --- | --- |")
        for label, key, scale, unit in (("loop.cycle() mean", "soak_cycle_mean", 1e6, "us"),
                                        ("loop.cycle() p99", "soak_cycle_p99", 1e6, "us"),
                                        ("loop.cycle() max", "soak_cycle_max", 1e6, "us")):
            md.append(f"| {label} [{unit}] | {m[key + '_start_s'] * scale:.1f} | {m[key + '_end_s'] * scale:.1f} |")
        md.append(f"| resident memory [MiB] | {m['soak_rss_start_bytes'] / 2**20:.1f} | {m['soak_rss_end_bytes'] / 2**20:.1f} |")
        md.append(f"| faults latched (whole run) | | {int(m['soak_faults'])} |")
        md.append("\nLock-step shows growth (memory, compute) and false trips, not real-time behaviour: jitter and "
                  "overruns are the paced daemon's, on the machine.\n")

    # ---- 4. attacks -------------------------------------------------------------------------------
    names = sorted({t for _, _, ts in ATTACKS for t in ts if not t.startswith("fuzz:")})
    verdicts, ctest_out = ctest_verdicts(build, names)
    fuzz_ok = {name: "passed" for name, *_ in rows}
    md.append("## Attacks and careless inputs (the commands, the key file, the service)\n")
    md.append("Each outcome is what the tree does now; each test was run by this script (`ctest -R`), its verdict "
              "beside it.\n")
    md.append("| attack | outcome | proof (verdict now) |")
    md.append("| --- | --- | --- |")
    for attack, outcome, tests in ATTACKS:
        cells = []
        for t in tests:
            if t.startswith("fuzz:"):
                v = fuzz_ok.get(t[5:], "not run")
                cells.append(f"`fuzz_{t[5:]}` ({v})")
            else:
                v = verdicts[t]
                cells.append(f"`{t}` ({v})")
            if v not in ("passed", "skipped"):
                failures.append(f"{attack}: {t} {v}")
        md.append(f"| {attack} | {outcome} | {', '.join(cells)} |")
    md.append("")

    # ---- service ------------------------------------------------------------------------------------
    md.append("## The service unit (config/systemd/excavatord.service)\n")
    unit = os.path.join(SRC, "config/systemd/excavatord.service")
    rc, out, _ = run(["systemd-analyze", "security", "--offline=true", unit], 120)
    score = re.search(r"Overall exposure level for \S+: ([\d.]+ \w+)", out)
    md.append(f"`systemd-analyze security --offline=true config/systemd/excavatord.service`: "
              f"**{score.group(1) if score else 'no score'}** (8.0 EXPOSED before the lock-down; bound in "
              "`service.unit_security`: 2.0). What stays open, and why (each is explained in the unit):\n")
    md.append("```")
    md.extend(l.rstrip() for l in out.splitlines() if "✗" in l)
    md.append("```\n")
    with tempfile.TemporaryDirectory() as tmp:  # the daemon's simulated plant: MUJOCO_LOG.TXT lands there
        rc, out, _ = run(["sh", os.path.join(SRC, "test/service/syscalls_test.sh"), unit,
                          os.path.join(build, "src/daemon/excavatord"), "3"], 300, cwd=tmp)
    md.append("System calls the daemon really makes (`strace -f -c` of `excavatord --bus sim` for 3 s, paced, "
              "real-time asked for, a key file, LCM udpm in a private network namespace), all allowed by the "
              f"unit's `SystemCallFilter` ({'PASS' if rc == 0 else ('skipped' if rc == 77 else 'FAIL')}):\n")
    md.append("```\n" + out.strip() + "\n```\n")
    if rc not in (0, 77):
        failures.append("syscall filter")

    # ---- 5. inputs ----------------------------------------------------------------------------------
    md.append("## Outside inputs that crashed, hung or were misread\n")
    inputs = os.path.join(SRC, "docs", "RELIABILITY-inputs.md")
    if os.path.exists(inputs):
        text = open(inputs).read()
        text = re.sub(r"^# ", "### ", text, flags=re.M)
        md.append(text.strip() + "\n")
    else:
        md.append("**To be filled by the lead:** docs/RELIABILITY-inputs.md (the CLI and file-input cases, "
                  "wip/inputs) is not in this tree; once it is, rerunning this script includes it here.\n")

    if failures:
        md.append("## Failures of this run\n")
        md.extend(f"- {f}" for f in failures)
        md.append("")
    with open(a.out, "w") as f:
        f.write("\n".join(md))
    print(f"wrote {a.out}" + (f"; FAILURES: {failures}" if failures else ""))
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
