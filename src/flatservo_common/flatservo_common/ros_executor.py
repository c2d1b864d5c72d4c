"""A lean single-threaded executor for flatservo's nodes (ROS edge).

Why: in the lockstep graph every node handles several messages per 5 ms control step, and
rclpy 7.1.6's SingleThreadedExecutor spends most of a node's CPU *around* the callbacks: every
spin_once rebuilds the entity lists, enters a context manager per handle, builds a new rcl wait
set and walks every QoS-event waitable (profiled in the graph: ~1-2 ms of Python per step per
node). Its experimental EventsExecutor would fix that, but hangs with our nodes (ros_run.run_node).

What this one does, per wake-up: one reusable rcl wait set filled with the nodes'
subscriptions, timers, services (every SERVICES_EVERY-th wake-up and after an idle one), QoS-event
waitables, the SIGINT guard condition; after the wait,
each ready subscription is *drained* (all queued messages taken in order), ready timers and
services are run, ready waitables executed. Between wake-ups, what the nodes of this process just
published is taken by their readers in this process without a wait (HOT_PASSES).
Callbacks are plain functions (no coroutines, no callback groups: everything in our nodes is
mutually exclusive anyway). Entities created after
spin() started are picked up (rclpy's Node calls wake() when it creates or destroys one).

Semantics kept: per-topic message order; context shutdown ends spin(); an exception in a
callback (e.g. SystemExit from a node deciding to stop) propagates out of spin(), as with rclpy's
executors.

Signals (see ros_run.run_node): the process's SIGINT/SIGTERM handlers only set a flag that
`stop()` reports; the wait wakes every 100 ms to look at it. So a signal never interrupts a
callback half-way (with rclpy's handlers a KeyboardInterrupt could land inside a bag write), and
on a stop request spin() first drains what is already queued (a recorder keeps every message it
had received), for at most `drain_s`, then returns.
"""
from __future__ import annotations

SERVICES_EVERY = 16
HOT_PASSES = 8
"""In-process hand-off: a publish by a node of this process (ros_publishing.count_publishes notes its topic
in the HandOff the executor attached to the node: LeanExecutor.published) has already been delivered to
this process's subscriptions of that topic when it returns
(Fast DDS delivers to readers in the same process inside the write, in the synchronous publication
mode rmw_fastrtps uses), so the next wake-up takes those subscriptions straight away instead of going
through the wait set (measured in the composed graph: ~60 us per wake-up, for one or two ready
subscriptions among the container's ~20 subscriptions, timers and events). At most HOT_PASSES such
passes in a row, then a full wait (timers, services, other processes' messages, a stop request) -- the
lockstep chain plant -> ibvs -> controller -> plant never runs dry, so without the bound nothing else
would be looked at. A hot pass that finds nothing (a delivery not yet made) costs a few failed takes;
the full wait after it catches the message."""

class LeanExecutor:
    """account=True: the thread CPU time of each node's callbacks is summed in cpu_s {node name: s} (a
    container reports CPU per node from it) and per message kind in cpu_by_kind {topic: s} (the
    callbacks that took that topic, including what they computed and published; 'timers')."""

    def __init__(self, context=None, account: bool = False):
        import rclpy
        from rclpy.signals import SignalHandlerGuardCondition

        self._context = context or rclpy.get_default_context()
        self._sigint_gc = SignalHandlerGuardCondition(self._context)
        self._nodes = []
        self._dirty = True
        self.account = account
        self.cpu_s, self.cpu_by_kind = {}, {}
        self.hot_takes = 0  # messages taken by the in-process hand-off (HOT_PASSES), not after a wait
        self.published = {}
        """Topics published by this executor's nodes since it last looked (HOT_PASSES), as dict keys: in the
        order first published (a set's order would change from run to run with the hash seed). Each node's
        publishers note into it through their HandOff (ros_publishing.count_publishes), attached in add_node."""

    def add_node(self, node) -> bool:
        if node in self._nodes:
            return False
        self._nodes.append(node)
        node.executor = self  # so the node calls wake() when it creates or destroys an entity
        handoff = getattr(getattr(node, "readiness", None), "handoff", None)
        if handoff is not None:  # its publishers note what they published here (HOT_PASSES)
            handoff.topics = self.published
        self._dirty = True
        return True

    def remove_node(self, node) -> None:
        if node in self._nodes:
            self._nodes.remove(node)
            self._dirty = True

    def wake(self) -> None:
        """Called by rclpy's Node when an entity is created or destroyed: rebuild the wait set."""
        self._dirty = True

    def shutdown(self, timeout_sec=None) -> bool:
        if self._sigint_gc is not None:
            self._sigint_gc.destroy()
            self._sigint_gc = None
        return True

    def _entities(self):
        n = self._nodes
        self._owner, self._by_topic = {}, {}
        for node in n:
            self.cpu_s.setdefault(node.get_name(), 0.0)
            for s in node.subscriptions:
                self._owner[id(s)] = (node.get_name(), s.topic_name)
                self._by_topic.setdefault(s.topic_name, []).append(s)
            for t in node.timers:
                self._owner[id(t)] = (node.get_name(), "timers")
        return ([s for node in n for s in node.subscriptions], [t for node in n for t in node.timers],
                [s for node in n for s in node.services], [w for node in n for w in node.waitables])

    def _charge(self, entity, dt: float) -> None:
        owner = self._owner.get(id(entity))
        if owner is not None:
            self.cpu_s[owner[0]] += dt
            self.cpu_by_kind[owner[1]] = self.cpu_by_kind.get(owner[1], 0.0) + dt

    def spin(self, stop=lambda: False, drain_s: float = 2.0) -> None:
        from rclpy.event_handler import EventHandler
        from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
        from rclpy.subscription import Subscription

        message_only = Subscription.CallbackType.MessageOnly

        import time

        account, clock = self.account, time.thread_time
        it = 0
        ctx = self._context
        ws = None
        self._dirty = True  # (a second spin() builds its own wait set)
        deadline = None
        published, hot = self.published, 0
        published.clear()

        def drain(s):
            t0 = clock() if account else 0.0
            take, mtype, raw, cb = s.handle.take_message, s.msg_type, s.raw, s.callback
            only_msg = s._callback_type is message_only
            n = 0
            while (got := take(mtype, raw)) is not None:  # drain: every queued message, in order
                cb(got[0]) if only_msg else cb(*got)
                n += 1
            if account:
                self._charge(s, clock() - t0)
            return n

        while ctx.ok():
            if deadline is None and stop():
                deadline = time.monotonic() + drain_s
            if published and hot < HOT_PASSES and not self._dirty:  # in-process hand-off (HOT_PASSES)
                hot += 1
                topics = list(published)
                published.clear()
                by_topic = self._by_topic
                for topic in topics:
                    for s in by_topic.get(topic, ()):
                        self.hot_takes += drain(s)
                continue
            hot = 0
            published.clear()  # the wait below sees whatever they delivered
            if self._dirty:  # entities added or removed (Node calls wake()): rebuild the wait set
                self._dirty = False
                subs, timers, srvs, waitables = self._entities()
                n_ev = sum(w.get_num_entities().num_events for w in waitables)
                n_gc = 1 + sum(w.get_num_entities().num_guard_conditions for w in waitables)
                n_tm = len(timers) + sum(w.get_num_entities().num_timers for w in waitables)
                n_sub = len(subs) + sum(w.get_num_entities().num_subscriptions for w in waitables)
                ws = _rclpy.WaitSet(n_sub, n_gc, n_tm, 0, len(srvs), n_ev, ctx.handle)
                # QoS event handlers straight to the wait set: their Python add_to_wait_set / is_ready (a context
                # manager each) cost ~3 us per handler per wake-up. (EventHandler's private handle: rclpy is pinned,
                # 7.1.6; single-threaded, so the in-use guard the context manager takes is not needed.)
                events = [(w, w._EventHandler__event) for w in waitables if isinstance(w, EventHandler)]
                others = [w for w in waitables if not isinstance(w, EventHandler)]
            # services (each node's ~7 parameter services: ~35 in a container) are looked at on every
            # SERVICES_EVERY-th wake-up and after every idle one: a `ros2 param` request waits at most about
            # one wait timeout (0.1 s) longer; the 200 Hz loop saves ~35 add_service calls per wake-up
            with_srvs = it % SERVICES_EVERY == 0
            it += 1
            ws.clear_entities()
            for s in subs:
                ws.add_subscription(s.handle)
            for t in timers:
                ws.add_timer(t.handle)
            if with_srvs:
                for s in srvs:
                    ws.add_service(s.handle)
            ws.add_guard_condition(self._sigint_gc.handle)
            ev_index = [ws.add_event(h) for _, h in events]
            for w in others:
                w.add_to_wait_set(ws)
            ws.wait(0 if deadline is not None else 100_000_000)
            if not ctx.ok():
                return
            ready_subs = ws.get_ready_entities("subscription")
            if deadline is not None and (not ready_subs or time.monotonic() > deadline):
                return  # stop requested and nothing (more) queued
            if ready_subs:
                for s in subs:
                    if s.handle.pointer in ready_subs:
                        drain(s)
            ready_timers = ws.get_ready_entities("timer")
            if ready_timers:
                for t in timers:
                    if t.handle.pointer in ready_timers and t.handle.is_timer_ready():
                        t0 = clock() if account else 0.0
                        t.handle.call_timer()
                        t.callback()
                        if account:
                            self._charge(t, clock() - t0)
            ready_srvs = ws.get_ready_entities("service") if with_srvs else ()
            if not (ready_subs or ready_timers or ready_srvs):
                it = 0  # idle: the services next time
            if ready_srvs:
                for s in srvs:
                    if s.handle.pointer in ready_srvs:
                        request, header = s.handle.service_take_request(s.srv_type.Request)
                        if header is not None:
                            s.send_response(s.callback(request, s.srv_type.Response()), header)
            is_ready = ws.is_ready
            for (w, _), i in zip(events, ev_index):
                if is_ready("event", i):
                    w._ready_to_take_data = True
                    coro = w.execute(w.take_data())
                    try:
                        coro.send(None)
                    except StopIteration:
                        pass
            for w in others:
                if w.is_ready(ws):
                    coro = w.execute(w.take_data())
                    try:
                        coro.send(None)
                    except StopIteration:
                        pass
