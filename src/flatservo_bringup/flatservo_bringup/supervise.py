"""Supervision of a running graph: the progress line, link faults (--link-outage), and the watch until the
plant is done, a node fails or a signal arrives."""
from __future__ import annotations

import signal
import sys
import time

from flatservo_common.ros_exits import EXIT_BAD_PARAMETER

from .params import UsageError


PROGRESS_PERIOD_S = 0.5


class Progress:
    """The progress line: rewritten in place on a terminal, a whole line every `every` sim seconds in a log."""

    def __init__(self, graph, duration: float, every: float, quiet: bool):
        self.graph, self.duration, self.every, self.quiet = graph, duration, every, quiet
        self.tty = sys.stdout.isatty()
        self.next_line, self.sim_start, self.wall0 = every, None, time.monotonic()

    def show(self):
        if self.quiet:
            return
        pr = self.graph.progress()
        if not self.tty:
            if pr is not None and pr[0] >= self.next_line:
                self.next_line = (pr[0] // self.every + 1) * self.every
                err = f"{pr[1]:.2f} px" if pr[1] is not None else "-"
                print(f"  sim t = {pr[0]:.1f} / {self.duration:g} s, {time.monotonic() - self.wall0:.0f} s wall, pixel error {err}, "
                      f"target {'visible' if pr[2] else 'NOT VISIBLE'}", flush=True)
            return
        if pr is None:
            line = "starting ..."
        else:
            self.sim_start = self.sim_start or (time.monotonic(), pr[0])
            el = time.monotonic() - self.sim_start[0]
            rtf = f"{(pr[0] - self.sim_start[1]) / el:5.2f}x" if el > 1 else "  -  "
            err = f"{pr[1]:6.2f} px" if pr[1] is not None else "   -   "
            line = (f"sim {pr[0]:6.1f} / {self.duration:g} s  {rtf} real time  pixel error {err}  "
                    f"target {'visible' if pr[2] else 'NOT VISIBLE'}")
        print(f"\r  {line:<90s}", end="", flush=True)

    def end(self):
        if not self.quiet and self.tty:
            print()


class LinkFaults:
    """--link-outage START:SECONDS: the link down from sim time START for SECONDS (the plant's progress), up
    again after; what happened, in wall and sim time, in `.log`."""

    def __init__(self, hosts, outages):
        self.hosts, self.log = hosts, []
        self.pending = sorted(outages)
        self.down_until = None
        self.bytes0 = hosts.counters() if hosts else None

    @property
    def active(self) -> bool:
        """An outage to start or to end: the main loop looks at the sim time every 0.1 s."""
        return self.hosts is not None and bool(self.pending or self.down_until is not None)

    def tick(self, sim_t):
        if self.hosts is None or sim_t is None:
            return
        if self.down_until is not None and sim_t >= self.down_until:
            self.hosts.set_link(True)
            self.log.append({"event": "up", "sim_t": sim_t, "wall": time.time()})
            self.down_until = None
        if self.down_until is None and self.pending and sim_t >= self.pending[0][0]:
            start, secs = self.pending.pop(0)
            self.hosts.set_link(False)
            self.log.append({"event": "down", "sim_t": sim_t, "wall": time.time(), "for_s": secs})
            self.down_until = start + secs

    def end(self):
        if self.hosts is not None and self.down_until is not None:
            self.hosts.set_link(True)
            self.down_until = None
        if self.hosts is not None:
            c = self.hosts.counters()
            self.bytes = {h: (c[h][0] - self.bytes0[h][0], c[h][1] - self.bytes0[h][1]) for h in c}


def outage_spec(text: str) -> tuple[float, float]:
    start, _, secs = text.partition(":")
    try:
        a, b = float(start), float(secs)
    except ValueError:
        raise UsageError(f"--link-outage {text!r}: expected START:SECONDS (sim time, seconds)") from None
    if not (a >= 0 and b > 0):
        raise UsageError(f"--link-outage {text!r}: START must be >= 0 and SECONDS > 0")
    return a, b


def supervise(graph, lease, args, duration: float, interrupted: list, wake_r: int, link=None) -> int:
    """Until the plant is done (or a node dies, or a signal): 0, 1 (a node failed) or 128 + signal."""
    progress = Progress(graph, duration, args.progress_every, args.quiet)
    kept_alive = False
    # the plant's own watchdog stops a run whose commands stop coming after step_timeout; this one, a run
    # whose plant process itself stopped (its status file, refreshed while it steps or waits on a blocked
    # publish, goes silent while the phase says running)
    silent_s = 2 * args.step_timeout + 5.0
    try:
        while True:
            graph.wait_any(0.1 if link is not None and link.active else PROGRESS_PERIOD_S, wake_r)
            states = graph.poll()
            if link is not None:
                pr = graph.progress()
                link.tick(pr[0] if pr else None)
            if interrupted:
                if kept_alive:  # the scenario had finished: a normal end
                    print(f"\n{signal.Signals(interrupted[0]).name}: stopping the graph", file=sys.stderr)
                    return 0
                print(f"\ninterrupted ({signal.Signals(interrupted[0]).name}): stopping the graph", file=sys.stderr)
                return 128 + interrupted[0]
            if args.keep_alive and not kept_alive and graph.status("plant").get("phase") == "idle":
                kept_alive = True
                print(f"\nscenario done; the graph stays up in domain {lease.domain_id} for inspection "
                      "(ros2 topic/node/param, scripts/topic.py). Ctrl-C to stop and evaluate.", flush=True)
            if kept_alive:
                continue
            refusing = [n for n, st in states.items() if st == EXIT_BAD_PARAMETER]  # ros_run.run_nodes: refused at start-up
            if refusing:
                n = refusing[0]
                refused = [ln for ln in graph.tail(n, 40).splitlines() if "[ERROR]" in ln and "parameter" in ln]
                print(f"\nrun_graph.py: error: {graph.describe(n)} refused its parameters: "
                      f"{refused[-1].replace('[ERROR] ', '') if refused else graph.tail(n)}", file=sys.stderr)
                return 2
            if states["plant"] is not None:
                if states["plant"] != 0:
                    print(f"\n{graph.describe('plant')} exited with status {states['plant']}:\n{graph.tail('plant')}", file=sys.stderr)
                    return 1
                return 0  # (the others deliver what they published, acknowledged, when they are stopped)
            dead = [n for n, s in states.items() if s is not None and n not in graph.died]
            if dead and args.realtime and all(d.split("/")[-1] == "controller" for d in dead):
                for d in dead:  # realtime: the vehicle flies on without it -- the plant's failsafe (flatservo_sim.failsafe)
                    graph.died[d] = f"exit status {states[d]}"
                    print(f"\n{graph.describe(d)} died (status {states[d]}) during the flight; the plant's failsafe takes "
                          "over (brake, hold, land)", file=sys.stderr, flush=True)
                continue
            if dead:
                n = dead[0]
                print(f"\n{graph.describe(n)} died (status {states[n]}); its last log lines:\n{graph.tail(n)}", file=sys.stderr)
                return 1
            st = graph.status("plant")  # a process that stopped (SIGSTOP, a deadlock) reports nothing, exits never
            if st.get("phase") == "running" and time.monotonic() - st.get("wall", time.monotonic()) > silent_s:
                print(f"\nstalled: {graph.describe('plant')} has not reported progress for {silent_s:g} s (its status file); "
                      f"last log lines:\n{graph.tail('plant')}", file=sys.stderr)
                return 1
            progress.show()
    finally:
        progress.end()
