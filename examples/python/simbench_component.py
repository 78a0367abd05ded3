"""A simbench component in Python: the wire protocol of docs/PROTOCOL.md (version 3)
over iceoryx2's Python binding (the PyPI package `iceoryx2`, 0.10.x, the version of the
bench's Rust crate).

A component subclasses `Component` and calls `main(MyComponent())`:

    python3 my_component.py --describe      prints the model description (JSON)
    python3 my_component.py --launch FILE   joins the run the launch file describes

Everything here follows the document section by section: the launch file, the sample
layouts (`OutputHeader`, `Clock`, `StatusReport`) and their CRC-32 and alive counters, the
handshake, the per-step sequence, liveness and shutdown, and how failures are reported.
It needs Python 3.11 (tomllib) and nothing but `iceoryx2` besides the standard library.
"""

import binascii
import collections
import ctypes
import json
import math
import os
import stat
import struct
import sys
import time
import tomllib

import iceoryx2 as iox

PROTOCOL_VERSION = 3
MAX_MESSAGE_BYTES = 240

# Exit codes of a component process.
EXIT_TERMINATED = 0
EXIT_SETUP_FAILED = 3
EXIT_MASTER_GONE = 4
EXIT_IDLE_TIMEOUT = 5

# Stage of an output sample, op of a clock tick, kind of a status report.
STAGE_INIT, STAGE_STEP, STAGE_FAILED, STAGE_ENDED = 1, 2, 3, 4
OP_INITIALIZE, OP_STEP, OP_TERMINATE = 1, 2, 3
STATUS_READY, STATUS_FAILED, STATUS_TERMINATED, STATUS_END_REQUESTED = 1, 2, 3, 4

# How often a waiting component looks whether its master is still there.
LIVENESS_PERIOD_S = 0.1


class OutputHeader(ctypes.Structure):
    """The user header of a sample on `<name>/out`; the payload is `count` f64 values."""

    _fields_ = [
        ("instant", ctypes.c_uint64),
        ("time", ctypes.c_double),
        ("alive", ctypes.c_uint64),
        ("compute_ns", ctypes.c_uint64),
        ("stage", ctypes.c_uint32),
        ("count", ctypes.c_uint32),
        ("crc", ctypes.c_uint32),
        ("reserved", ctypes.c_uint32),
    ]

    @staticmethod
    def type_name():
        return "simbench.OutputHeader.v3"


class Clock(ctypes.Structure):
    """The master's tick on `master/clock`."""

    _fields_ = [
        ("alive", ctypes.c_uint64),
        ("step", ctypes.c_uint64),
        ("time", ctypes.c_double),
        ("step_size", ctypes.c_double),
        ("op", ctypes.c_uint32),
        ("continuous", ctypes.c_uint32),
        ("crc", ctypes.c_uint32),
        ("reserved", ctypes.c_uint32),
    ]

    @staticmethod
    def type_name():
        return "simbench.Clock.v3"


class StatusReport(ctypes.Structure):
    """A component's report on `<name>/status`."""

    _fields_ = [
        ("alive", ctypes.c_uint64),
        ("fingerprint", ctypes.c_uint64),
        ("step", ctypes.c_uint64),
        ("pid", ctypes.c_uint32),
        ("kind", ctypes.c_uint32),
        ("message_len", ctypes.c_uint32),
        ("crc", ctypes.c_uint32),
        ("message", ctypes.c_uint8 * MAX_MESSAGE_BYTES),
    ]

    @staticmethod
    def type_name():
        return "simbench.Status.v3"


assert ctypes.sizeof(OutputHeader) == 48 and ctypes.alignment(OutputHeader) == 8
assert ctypes.sizeof(Clock) == 48 and ctypes.alignment(Clock) == 8
assert ctypes.sizeof(StatusReport) == 280 and ctypes.alignment(StatusReport) == 8


def output_crc(h, payload):
    """CRC-32 (zlib's) over the header fields before `crc`, little-endian, then the values."""
    head = struct.pack("<QdQQII", h.instant, h.time, h.alive, h.compute_ns, h.stage, h.count)
    return binascii.crc32(payload, binascii.crc32(head)) & 0xFFFFFFFF


def clock_crc(c):
    return binascii.crc32(
        struct.pack("<QQddII", c.alive, c.step, c.time, c.step_size, c.op, c.continuous)
    ) & 0xFFFFFFFF


def status_crc(r):
    head = struct.pack(
        "<QQQIII", r.alive, r.fingerprint, r.step, r.pid, r.kind, r.message_len
    )
    used = bytes(r.message[: min(r.message_len, MAX_MESSAGE_BYTES)])
    return binascii.crc32(used, binascii.crc32(head)) & 0xFFFFFFFF


def fingerprint(printed):
    """FNV-1a 64 of the bytes `--describe` printed: what the handshake reports."""
    h = 0xCBF29CE484222325
    for byte in printed:
        h = ((h ^ byte) * 0x100000001B3) & 0xFFFFFFFFFFFFFFFF
    return h


class ComponentError(Exception):
    """A failure of the component's own code: reported, and the run stops."""


class EndSimulation:
    """What `do_step` returns instead of its outputs to ask to end the simulation after
    this step: the outputs, why, and (if it stopped within the step) where they are
    valid."""

    def __init__(self, outputs, reason, at=None):
        self.outputs = outputs
        self.reason = reason
        self.at = at


class ProtocolError(Exception):
    """A peer broke the protocol, or a sample failed its integrity check: fatal."""


class Component:
    """What a component implements. Inputs and outputs are lists of floats in the order of
    the description's inputs and outputs; parameters a dict of name -> value (SI)."""

    def describe(self):
        """The model description, a dict as docs/PROTOCOL.md gives it."""
        raise NotImplementedError

    def set_parameters(self, parameters):
        """Checks and takes the parameters; raise ComponentError to refuse them."""

    def initialize(self, t0, inputs):
        """Enters the run; returns the outputs at t0 (a continuous component must)."""
        return None

    def do_step(self, t, h, inputs):
        """One step over [t, t + h) with the inputs held; returns the outputs (or an
        EndSimulation holding them, to ask to end the simulation)."""
        raise NotImplementedError

    def set_tunable(self, name, value):
        """Takes a new value (SI) of a parameter its description marks `"tunable": true`,
        between two steps, keeping its state; raise ComponentError to refuse it (the run
        then ends naming the component and the parameter). Called just before the step
        the override applies from (docs/PROTOCOL.md, section 2.3)."""
        raise ComponentError(f"'{name}' is not a tunable parameter of this component")

    def terminate(self):
        pass


def describe_text(component):
    """The exact text `--describe` prints; its bytes are hashed into the fingerprint."""
    return json.dumps(component.describe(), indent=2, ensure_ascii=False) + "\n"


class AliveCounter:
    def __init__(self):
        self.last = 0

    def accept(self, alive):
        expected = (self.last + 1) & 0xFFFFFFFFFFFFFFFF
        if alive == expected:
            self.last = alive
            return
        if alive <= self.last:
            raise ProtocolError(f"alive counter {alive} repeats or goes back (last {self.last})")
        raise ProtocolError(
            f"alive counter jumped from {self.last} to {alive}: {alive - expected} sample(s) lost"
        )


def _service(name):
    return iox.ServiceName.new(name)


class OutputReader:
    """Reads one producer's samples on `<producer>/out`, checking each."""

    def __init__(self, node, producer, width):
        self.service = f"{producer}/out"
        self.width = width
        self.alive = AliveCounter()
        self.subscriber = (
            node.service_builder(_service(self.service))
            .publish_subscribe(iox.Slice[ctypes.c_double])
            .user_header(OutputHeader)
            .open()
            .subscriber_builder()
            .buffer_size(4)
            .create()
        )

    def take(self):
        """(stage, instant, values) of the next sample, or None."""
        sample = self.subscriber.receive()
        if sample is None:
            return None
        try:
            header = OutputHeader.from_buffer_copy(
                ctypes.string_at(sample.user_header_ptr, ctypes.sizeof(OutputHeader))
            )
            # iceoryx2's own count of the slice's elements. (The 0.10 binding's
            # `payload().len()` counts bytes, not elements: do not use it.)
            held = sample.header.number_of_elements
            if header.count > held:
                raise ProtocolError(
                    f"integrity check failed on '{self.service}': header counts "
                    f"{header.count} values, the sample holds {held}"
                )
            payload = ctypes.string_at(sample.payload_ptr, 8 * header.count)
        finally:
            sample.delete()
        crc = output_crc(header, payload)
        if crc != header.crc:
            raise ProtocolError(
                f"integrity check failed on '{self.service}': sample for instant "
                f"{header.instant}: CRC {header.crc:#010x} does not match the content ({crc:#010x})"
            )
        try:
            self.alive.accept(header.alive)
        except ProtocolError as e:
            raise ProtocolError(f"integrity check failed on '{self.service}': {e}") from None
        if header.stage not in (STAGE_INIT, STAGE_STEP, STAGE_FAILED, STAGE_ENDED):
            raise ProtocolError(f"protocol error on '{self.service}': unknown stage {header.stage}")
        values = None
        if header.stage != STAGE_FAILED:
            if header.count != self.width:
                raise ProtocolError(
                    f"protocol error on '{self.service}': {header.count} values where "
                    f"{self.width} outputs are declared"
                )
            values = struct.unpack(f"<{header.count}d", payload)
        return header.stage, header.instant, values


class Ports:
    """Every port of one component, on the services the orchestrator created."""

    def __init__(self, launch, fingerprint_value):
        wiring = launch["wiring"]
        self.name = wiring["name"]
        config = iox.config.default()
        config.global_cfg.prefix = iox.FileName.new(launch["prefix"])
        # The run's private root folder (iceoryx2 wants it to end with a separator).
        config.global_cfg.root_path = iox.Path.new(launch["root"].rstrip("/") + "/")
        self.node = (
            iox.NodeBuilder.new()
            .name(iox.NodeName.new(self.name))
            .config(config)
            .signal_handling_mode(iox.SignalHandlingMode.Disabled)
            .create(iox.ServiceType.Ipc)
        )
        node = self.node
        self.clock = (
            node.service_builder(_service("master/clock"))
            .publish_subscribe(Clock)
            .open()
            .subscriber_builder()
            .create()
        )
        self.clock_alive = AliveCounter()
        self.out = (
            node.service_builder(_service(f"{self.name}/out"))
            .publish_subscribe(iox.Slice[ctypes.c_double])
            .user_header(OutputHeader)
            .open()
            .publisher_builder()
            .initial_max_slice_len(max(wiring["outputs"], 1))
            .create()
        )
        self.out_alive = 0
        self.status = (
            node.service_builder(_service(f"{self.name}/status"))
            .publish_subscribe(StatusReport)
            .open()
            .publisher_builder()
            .create()
        )
        self.status_alive = 0
        self.fingerprint = fingerprint_value
        self.wakers = {}
        for target in ("master", wiring["wakes"], wiring["wakes_at_last_instant"]):
            if target not in self.wakers:
                self.wakers[target] = (
                    node.service_builder(_service(f"{target}/wake"))
                    .event()
                    .open()
                    .notifier_builder()
                    .create()
                )
        self.listener = (
            node.service_builder(_service(f"{self.name}/wake"))
            .event()
            .open()
            .listener_builder()
            .create()
        )

    def publish(self, stage, instant, t, compute_ns, values):
        self.out_alive += 1
        payload = struct.pack(f"<{len(values)}d", *values)
        header = OutputHeader(
            instant=instant,
            time=t,
            alive=self.out_alive,
            compute_ns=compute_ns,
            stage=stage,
            count=len(values),
            crc=0,
            reserved=0,
        )
        header.crc = output_crc(header, payload)
        sample = self.out.loan_slice_uninit(len(values))
        ctypes.memmove(sample.user_header_ptr, ctypes.byref(header), ctypes.sizeof(header))
        if values:
            ctypes.memmove(sample.payload_ptr, payload, len(payload))
        sample.assume_init().send()

    def report(self, kind, step, message=""):
        self.status_alive += 1
        text = message.encode("utf-8")[:MAX_MESSAGE_BYTES]
        # Cut at a character boundary.
        text = text.decode("utf-8", errors="ignore").encode("utf-8")
        report = StatusReport(
            alive=self.status_alive,
            fingerprint=self.fingerprint,
            step=step,
            pid=os.getpid(),
            kind=kind,
            message_len=len(text),
            crc=0,
        )
        ctypes.memmove(report.message, text, len(text))
        report.crc = status_crc(report)
        sample = self.status.loan_uninit()
        sample.write_payload(report).send()

    def take_tick(self):
        sample = self.clock.receive()
        if sample is None:
            return None
        try:
            clock = Clock.from_buffer_copy(ctypes.string_at(sample.payload_ptr, ctypes.sizeof(Clock)))
        finally:
            sample.delete()
        crc = clock_crc(clock)
        if crc != clock.crc:
            raise ProtocolError(
                f"integrity check failed on 'master/clock': tick for step {clock.step}: "
                f"CRC {clock.crc:#010x} does not match the content ({crc:#010x})"
            )
        try:
            self.clock_alive.accept(clock.alive)
        except ProtocolError as e:
            raise ProtocolError(f"integrity check failed on 'master/clock': {e}") from None
        if clock.op not in (OP_INITIALIZE, OP_STEP, OP_TERMINATE):
            raise ProtocolError(f"protocol error on 'master/clock': unknown op {clock.op}")
        return clock

    def wake(self, target):
        self.wakers[target].notify()

    def wait(self, seconds):
        """Sleeps until woken, or for at most `seconds`."""
        if seconds <= 0:
            os.sched_yield()
            return
        self.listener.timed_wait(iox.Duration.from_secs_f64(seconds))


class LiveOverrides:
    """The overrides of this component's tunable parameters, from the run's live file
    (the launch file's `overrides`, docs/PROTOCOL.md section 2.3): lines
    `step,component,p,index,value` appended by the master before it ticks `step`; read
    before each step, one read(2) at the end of the file when nothing is new (~1 us)."""

    def __init__(self, path, component, tunables):
        self.path = path
        self.fd = os.open(path, os.O_RDONLY | os.O_CLOEXEC)
        self.component = component
        # (name, value before any override: what a release sets back, or None, range).
        self.tunables = tunables
        self.partial = b""
        self.pending = []  # (step, index, value or None)

    def due(self, step):
        """The parameters to set before step `step`: [(name, value, range)], the last value of
        each, in the order they were last set (as the bench's own components take them)."""
        while True:
            more = os.read(self.fd, 65536)
            if not more:
                break
            self.partial += more
        if b"\n" in self.partial:
            *lines, self.partial = self.partial.split(b"\n")
            for raw in lines:
                self.pending.append(self.parse(raw.decode("utf-8", errors="replace")))
        if not self.pending:
            return []
        now = [o for o in self.pending if o[0] <= step]
        if not now:
            return []
        self.pending = [o for o in self.pending if o[0] > step]
        order = []
        for _, index, value in now:
            name, before, within = self.tunables[index]
            if value is None:
                if before is None:
                    raise ComponentError(
                        f"release of parameter {name}: it had no value before the override to return to"
                    )
                value = before
            order = [o for o in order if o[0] != name] + [(name, value, within)]
        return order

    def parse(self, line):
        fields = line.split(",")
        bad = ProtocolError(f"bad line in {self.path}: '{line}'")
        if len(fields) != 5:
            raise bad
        try:
            step, component, index = int(fields[0]), int(fields[1]), int(fields[3])
            value = None if fields[4] == "release" else float(fields[4])
        except ValueError:
            raise bad from None
        if component != self.component:
            return (math.inf, 0, None)  # another component's: never due
        if fields[2] != "p" or not 0 <= index < len(self.tunables):
            raise ProtocolError(
                f"{self.path}: '{line}': this component has no tunable parameter {fields[2]} {index}"
            )
        return (step, index, value)


def tunables_of(description, parameters):
    """The tunable parameters of a description, in order, each with its value before any
    override (the parameters file's, or the start value) and its range (or None)."""
    out = []
    for v in description["variables"]:
        if v.get("tunable") and v.get("causality") == "parameter":
            given = parameters.get(v["name"], v.get("start"))
            out.append((v["name"], None if given is None else float(given), v.get("range")))
    return out


class Producer:
    """A component this one reads: its samples not yet used, and how far it got."""

    def __init__(self, node, info, reads_values):
        self.name = info["name"]
        self.timing = info["timing"]
        self.reader = OutputReader(node, self.name, info["outputs"])
        self.reads_values = reads_values
        self.pending = collections.deque()  # (instant, values)
        self.stepped = None
        self.failed = False

    def drain(self):
        while True:
            got = self.reader.take()
            if got is None:
                return
            stage, instant, values = got
            if stage == STAGE_ENDED:
                # A producer that asks to end the simulation stepped all the same.
                stage = STAGE_STEP
            if stage == STAGE_STEP:
                step = instant if self.timing == "discrete" else max(instant - 1, 0)
                self.stepped = step if self.stepped is None else max(self.stepped, step)
            if stage == STAGE_FAILED:
                self.failed = True
            elif stage == STAGE_INIT and self.timing == "discrete":
                # A discrete producer's initial outputs are never read: its step-0
                # outputs are the ones at t_0.
                pass
            elif self.reads_values:
                self.pending.append((instant, values))

    def discard_before(self, step):
        while self.pending and self.pending[0][0] < step:
            self.pending.popleft()


class Session:
    """One component serving one run, from the launch file to Terminate."""

    def __init__(self, component, launch, fingerprint_value, tunables=()):
        self.component = component
        self.launch = launch
        self.wiring = launch["wiring"]
        self.timing = self.wiring["timing"]
        self.outputs = self.wiring["outputs"]
        self.ports = Ports(launch, fingerprint_value)
        reads = []
        for wire in self.wiring["inputs"]:
            if wire["source"] == "connected" and wire["from"] not in reads:
                reads.append(wire["from"])
        upstream = list(reads)
        after = self.wiring["after"]
        if after != "master" and after not in upstream:
            upstream.append(after)
        infos = {p["name"]: p for p in launch["producers"]}
        self.producers = []
        for name in upstream:
            if name not in infos:
                raise ProtocolError(f"the launch file does not describe producer '{name}'")
            self.producers.append(Producer(self.ports.node, infos[name], name in reads))
        self.by_name = {p.name: p for p in self.producers}
        self.ticks = collections.deque()
        self.last_step = None
        self.master_pid = launch["master_pid"]
        self.idle_timeout = min(max(launch["idle_timeout"], 0.1), 86400.0)
        self.polls = launch["wait"] == "yield"
        self.last_tick = time.monotonic()
        self.overrides = None
        if launch.get("overrides"):
            self.overrides = LiveOverrides(launch["overrides"], launch["index"], tunables)

    # -- liveness ------------------------------------------------------------------

    def check_liveness(self):
        if os.getppid() != self.master_pid:
            print(f"{self.ports.name}: the orchestrator is gone; exiting", file=sys.stderr)
            os._exit(EXIT_MASTER_GONE)
        silent = time.monotonic() - self.last_tick
        if silent > self.idle_timeout:
            print(
                f"{self.ports.name}: no tick from the orchestrator for {silent:.3f} s; exiting",
                file=sys.stderr,
            )
            os._exit(EXIT_IDLE_TIMEOUT)

    def wait(self, in_flight=False):
        """Sleeps until woken; polls when nobody will wake it (a sample in flight, or the
        run's `yield` strategy, which sends no notifications)."""
        if in_flight or self.polls:
            self.ports.wait(0)
        else:
            self.ports.wait(LIVENESS_PERIOD_S)
        self.check_liveness()

    # -- the loop ------------------------------------------------------------------

    def serve(self):
        self.ports.report(STATUS_READY, 0)
        while True:
            for p in self.producers:
                p.drain()
            while True:
                tick = self.ports.take_tick()
                if tick is None:
                    break
                self.ticks.append(tick)
            # Terminate wins over anything still queued.
            for tick in self.ticks:
                if tick.op == OP_TERMINATE:
                    message = ""
                    try:
                        self.component.terminate()
                    except Exception as e:  # the component's own failure
                        message = str(e) or type(e).__name__
                    self.ports.report(STATUS_TERMINATED, tick.step, message)
                    return
            if not self.ticks:
                self.wait()
                continue
            tick = self.ticks[0]
            if tick.op == OP_INITIALIZE:
                self.ticks.popleft()
                self.last_tick = time.monotonic()
                starts = list(self.wiring["input_starts"])
                self.finish(
                    STAGE_INIT,
                    tick,
                    0,
                    tick.time,
                    lambda: self.component.initialize(tick.time, starts),
                    True,
                )
                continue
            # A step.
            continuous_stage = tick.continuous != 0
            if self.timing == "continuous" and not continuous_stage:
                # The last instant: only the discrete components produce its row.
                self.ticks.popleft()
                self.last_step = tick.step
                self.last_tick = time.monotonic()
                continue
            readiness, inputs = self.gather(tick.step)
            if readiness == "ready":
                self.ticks.popleft()
                self.last_step = tick.step
                self.last_tick = time.monotonic()
                if self.timing == "discrete":
                    instant, at = tick.step, tick.time
                else:
                    instant, at = tick.step + 1, tick.time + tick.step_size
                for p in self.producers:
                    p.discard_before(tick.step + 1)
                self.finish(
                    STAGE_STEP,
                    tick,
                    instant,
                    at,
                    lambda: self.step(tick, inputs),
                    continuous_stage,
                )
            else:
                self.wait(in_flight=readiness == "in flight")

    def step(self, tick, inputs):
        """Step `tick.step`, after the tunable parameters overridden from it on are set."""
        if self.overrides is not None:
            for name, value, within in self.overrides.due(tick.step):
                try:
                    if within is not None and not within[0] <= value <= within[1]:
                        # As the bench's own kinds: outside the declared range is refused.
                        raise ComponentError(
                            f"parameter {name} = {value!r} is outside its plausible range "
                            f"{within[0]!r} to {within[1]!r}"
                        )
                    self.component.set_tunable(name, value)
                except Exception as e:
                    raise ComponentError(
                        f"setting parameter {name} = {value!r}: {str(e) or type(e).__name__}"
                    ) from None
        return self.component.do_step(tick.time, tick.step_size, inputs)

    def gather(self, step):
        """Whether everything step `step` needs is here, and its inputs if so."""
        waiting = in_flight = False
        for p in self.producers:
            if p.failed:
                # Only Terminate can come now.
                return "waiting", None
            if p.name == self.wiring["after"] and (p.stepped is None or p.stepped < step):
                waiting = True
            if not p.reads_values:
                continue
            p.discard_before(step)
            if p.pending:
                if p.pending[0][0] != step:
                    raise ProtocolError(
                        f"protocol error on '{p.name}/out': '{p.name}' sent instant "
                        f"{p.pending[0][0]} while {step} was still missing"
                    )
            elif p.timing == "continuous":
                in_flight = True
            else:
                waiting = True
        if waiting:
            return "waiting", None
        if in_flight:
            return "in flight", None
        inputs = list(self.wiring["input_starts"])
        for i, wire in enumerate(self.wiring["inputs"]):
            if wire["source"] == "connected":
                inputs[i] = self.by_name[wire["from"]].pending[0][1][wire["output"]]
        return "ready", inputs

    def finish(self, stage, tick, instant, at, call, continuous_stage):
        """Runs a lifecycle call, publishes what it produced (or its failure) and wakes
        who is next."""
        started = time.perf_counter_ns()
        failure = None
        values = None
        end = None
        try:
            values = call()
            if isinstance(values, EndSimulation):
                end, values = values, values.outputs
            if values is None:
                if stage == STAGE_STEP or self.timing == "continuous":
                    raise ComponentError(
                        f"returned no outputs where {self.outputs} are declared"
                    )
                values = [0.0] * self.outputs
            values = [float(v) for v in values]
            if len(values) != self.outputs:
                raise ComponentError(
                    f"returned {len(values)} outputs where {self.outputs} are declared"
                )
        except Exception as e:  # the component's own failure, whatever it raised
            failure = str(e) or type(e).__name__
        took = time.perf_counter_ns() - started
        if failure is None and end is not None and stage == STAGE_STEP:
            # The report first: when the master sees the ended sample, it is there.
            self.ports.report(STATUS_END_REQUESTED, tick.step, str(end.reason))
            reached = at if end.at is None else float(end.at)
            self.ports.publish(STAGE_ENDED, instant, reached, took, values)
        elif failure is None:
            self.ports.publish(stage, instant, at, took, values)
        else:
            # The report first: when the master sees the failed sample, it is there.
            self.ports.report(STATUS_FAILED, tick.step, failure)
            self.ports.publish(STAGE_FAILED, instant, at, took, [])
        if self.launch["wait"] == "yield":
            return
        if failure is not None or stage != STAGE_STEP:
            self.ports.wake("master")
        elif continuous_stage:
            self.ports.wake(self.wiring["wakes"])
        else:
            self.ports.wake(self.wiring["wakes_at_last_instant"])


def private_folder(path):
    """A folder (not a link) of this user's that no one else may enter: a run's root."""
    try:
        info = os.lstat(path) if os.path.isabs(path) else None
    except OSError:
        return False
    return (
        info is not None
        and stat.S_ISDIR(info.st_mode)
        and info.st_uid == os.getuid()
        and info.st_mode & 0o077 == 0
    )


def read_launch(path):
    with open(path, "rb") as f:
        launch = tomllib.load(f)
    if launch.get("protocol") != PROTOCOL_VERSION:
        raise ProtocolError(
            f"launch file {path}: protocol {launch.get('protocol')} where this component "
            f"speaks {PROTOCOL_VERSION}"
        )
    root = launch.get("root", "")
    if not private_folder(root):
        raise ProtocolError(
            f"launch file {path}: the run's root '{root}' is not a private folder of this user's"
        )
    if launch.get("events") != "datagram":
        raise ProtocolError(
            f"launch file {path}: events '{launch.get('events')}': iceoryx2's Python binding "
            "speaks datagram events only"
        )
    return launch


def main(component, argv=None):
    """The component's command line: `--describe`, or `--launch FILE` (or SIMBENCH_LAUNCH)."""
    argv = sys.argv[1:] if argv is None else argv
    text = describe_text(component)
    if "--describe" in argv:
        sys.stdout.write(text)
        sys.stdout.flush()
        return EXIT_TERMINATED
    launch_path = None
    if "--launch" in argv:
        i = argv.index("--launch")
        launch_path = argv[i + 1] if i + 1 < len(argv) else None
    launch_path = launch_path or os.environ.get("SIMBENCH_LAUNCH")
    name = "component"
    if not launch_path:
        print("usage: --describe | --launch FILE", file=sys.stderr)
        return EXIT_SETUP_FAILED
    try:
        iox.set_log_level(iox.LogLevel.Error)
        launch = read_launch(launch_path)
        name = launch["wiring"]["name"]
        with open(launch["parameters"], "rb") as f:
            parameters = tomllib.load(f)
        try:
            component.set_parameters(parameters)
        except Exception as e:
            print(f"{name}: refuses its parameters: {e}", file=sys.stderr)
            return EXIT_SETUP_FAILED
        session = Session(
            component,
            launch,
            fingerprint(text.encode("utf-8")),
            tunables_of(component.describe(), parameters),
        )
        session.serve()
        return EXIT_TERMINATED
    except (ProtocolError, OSError, KeyError, ValueError, tomllib.TOMLDecodeError) as e:
        print(f"{name}: {e}", file=sys.stderr)
        return EXIT_SETUP_FAILED
    except Exception as e:  # an iceoryx2 error (service missing, port refused…)
        print(f"{name}: {type(e).__name__}: {e}", file=sys.stderr)
        return EXIT_SETUP_FAILED
